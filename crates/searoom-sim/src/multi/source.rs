//! Where a multi-agent environment's scenarios come from: a multi-agent family with its
//! number of agents (a new scenario per episode seed), or anything a single-agent source
//! takes (a family, a scenario document or file) whose learning ships match.

use std::borrow::Cow;

use crate::scenario::families::{FamilyParams, generate_multi, is_multi_family};
use crate::scenario::source::ScenarioSource;
use crate::scenario::{Scenario, ScenarioError};

/// A multi-agent scenario source.
#[derive(Debug, Clone, PartialEq)]
pub enum MultiSource {
    /// A multi-agent family ([`crate::MULTI_FAMILIES`]) with `n_agents` learning ships.
    Family {
        /// The family's name.
        name: String,
        /// Its number of agents.
        n_agents: usize,
    },
    /// A single-agent source: a family (one agent) or a fixed scenario.
    Single(ScenarioSource),
}

impl MultiSource {
    /// A family name (multi-agent, or single-agent for one agent), JSON text or a file path;
    /// a multi-agent family checks `n_agents` at once.
    pub fn parse(source: &str, n_agents: usize) -> Result<Self, ScenarioError> {
        if is_multi_family(source) {
            // Checked here so that a bad count is an error of the constructor.
            generate_multi(source, 0, n_agents)?;
            return Ok(Self::Family {
                name: source.to_owned(),
                n_agents,
            });
        }
        Ok(Self::Single(ScenarioSource::parse(
            source,
            &FamilyParams::default(),
        )?))
    }

    /// The scenario of the episode seeded `seed`.
    pub fn scenario(&self, seed: u64) -> Result<Cow<'_, Scenario>, ScenarioError> {
        match self {
            Self::Family { name, n_agents } => {
                Ok(Cow::Owned(generate_multi(name, seed, *n_agents)?))
            }
            Self::Single(s) => s.scenario(seed),
        }
    }
}
