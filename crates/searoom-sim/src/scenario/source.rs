//! Where an episode's scenario comes from: a family generator (a new scenario per seed) or one
//! fixed scenario (a JSON document or a file, read once). Shared by the single environment's
//! bindings and the batch, whose autoresets draw scenarios without Python.

use std::borrow::Cow;
use std::path::Path;

use crate::scenario::families::{FAMILIES, Family, FamilyParams, ROUGH_SUFFIX, generate_by_name};
use crate::scenario::{Scenario, ScenarioError, load_scenario_file};

/// A scenario family with its generator parameters, or one fixed scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioSource {
    /// [`generate_by_name`] with the episode's seed.
    Family {
        /// A name of [`FAMILIES`], optionally with [`ROUGH_SUFFIX`].
        name: String,
        /// Generator parameters.
        params: FamilyParams,
    },
    /// The same scenario every episode (the seed still drives disturbances and sensor noise).
    Fixed(Box<Scenario>),
}

/// Whether a source that is neither JSON nor a family is meant as a file: it has a directory
/// part or a scenario file's extension. Anything else is reported as an unknown name.
fn looks_like_path(source: &str) -> bool {
    let path = Path::new(source);
    source.contains(std::path::MAIN_SEPARATOR)
        || source.contains('/')
        || path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| ["json", "toml"].contains(&e.to_ascii_lowercase().as_str()))
}

/// Whether `name` selects a scenario family (optionally with the rough suffix).
pub fn is_family(name: &str) -> bool {
    let base = name.strip_suffix(ROUGH_SUFFIX).unwrap_or(name);
    Family::from_name(base).is_some()
}

impl ScenarioSource {
    /// Reads `source`: a JSON object (text starting with `{`), a family name (generated with
    /// `params`), or a path to a JSON/TOML scenario or trafficgen situation file.
    pub fn parse(source: &str, params: &FamilyParams) -> Result<Self, ScenarioError> {
        let trimmed = source.trim_start();
        if trimmed.starts_with('{') {
            return Ok(Self::Fixed(Box::new(Scenario::from_json_str(trimmed)?)));
        }
        if is_family(source) {
            params.validate()?;
            return Ok(Self::Family {
                name: source.to_owned(),
                params: params.clone(),
            });
        }
        let path = Path::new(source);
        // `exists` follows links and asks nothing of the file's kind (a FIFO exists too).
        if std::fs::symlink_metadata(path).is_err() {
            if looks_like_path(source) {
                return Err(ScenarioError::not_found(format!(
                    "no such scenario file: {source:?}"
                )));
            }
            return Err(ScenarioError::new(
                "scenario",
                format!(
                    "unknown scenario {source:?}: not a family name (one of {FAMILIES:?}, \
                     optionally with the suffix {ROUGH_SUFFIX:?}), not a JSON object and no \
                     such file"
                ),
            ));
        }
        Ok(Self::Fixed(Box::new(load_scenario_file(path)?)))
    }

    /// The scenario of the episode with `seed`.
    pub fn scenario(&self, seed: u64) -> Result<Cow<'_, Scenario>, ScenarioError> {
        match self {
            Self::Family { name, params } => Ok(Cow::Owned(generate_by_name(name, seed, params)?)),
            Self::Fixed(s) => Ok(Cow::Borrowed(s)),
        }
    }
}

/// The seed of the episode after one with `seed`, when the next reset names none: a
/// splitmix64 step, so a chain of episodes is fixed by its first seed and neighbouring first
/// seeds (`seed + i` for the i-th environment of a batch) give unrelated chains.
pub fn next_episode_seed(seed: u64) -> u64 {
    splitmix64(seed)
}

/// SplitMix64: a seed hashed into an unrelated one (seeds of sub-generators, episode chains).
pub(crate) fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn family_names_and_rough_variants_are_families() {
        for name in FAMILIES {
            assert!(is_family(name));
            assert!(is_family(&format!("{name}{ROUGH_SUFFIX}")));
        }
        assert!(!is_family("no_such_family"));
        assert!(!is_family(ROUGH_SUFFIX));
    }

    #[test]
    fn a_family_source_generates_per_seed_and_a_fixed_one_does_not() {
        let params = FamilyParams::default();
        let src = ScenarioSource::parse("head_on", &params).unwrap();
        let (a, b) = (src.scenario(1).unwrap(), src.scenario(2).unwrap());
        assert_eq!(*a, generate_by_name("head_on", 1, &params).unwrap());
        assert_ne!(a, b);
        let json = serde_json::to_string(&*a).unwrap();
        let fixed = ScenarioSource::parse(&json, &params).unwrap();
        assert_eq!(fixed.scenario(1).unwrap(), fixed.scenario(99).unwrap());
        assert_eq!(*fixed.scenario(5).unwrap(), *a);
    }

    #[test]
    fn an_unknown_name_says_what_was_expected() {
        let e = ScenarioSource::parse("nowhere", &FamilyParams::default()).unwrap_err();
        assert_eq!(e.path, "scenario");
        assert!(e.reason.contains("not a family name"), "{}", e.reason);
    }

    #[test]
    fn episode_seeds_chain_without_short_cycles() {
        let mut s = 0u64;
        let mut seen = std::collections::HashSet::new();
        for _ in 0..10_000 {
            assert!(seen.insert(s));
            s = next_episode_seed(s);
        }
        assert_ne!(next_episode_seed(1), next_episode_seed(2));
    }
}
