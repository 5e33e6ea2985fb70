//! A small soak through the native batch: a seeded random policy behind the `vo` shield on
//! the exact-sensing families never collides (the guarantee's setting), and behind the
//! default shield rogue traffic collides far less than without it. The full soak is the
//! `soak` example (docs/safety.md).

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::{
    Action, Autoreset, Batch, EnvConfig, FamilyParams, ScenarioSource, ShieldConfig, ShieldMode,
    TargetBehaviour,
};

/// (episodes, collision episodes, infeasible steps, steps) of `episodes` episodes over 32
/// environments.
fn soak(family: &str, params: &FamilyParams, mode: ShieldMode, episodes: u64) -> [u64; 4] {
    let n = 32;
    let shield = ShieldConfig {
        mode,
        ..ShieldConfig::default()
    };
    let source = ScenarioSource::parse(family, params).unwrap();
    let mut batch = Batch::new(
        n,
        EnvConfig::default(),
        shield,
        source,
        Autoreset::NextStep,
        1,
    )
    .unwrap();
    let mut obs = vec![0.0f32; n * batch.observation_len()];
    let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
    batch.reset(&seeds, &mut obs).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
    let mut collided = vec![false; n];
    let mut out = [0u64; 4];
    while out[0] < episodes {
        let actions: Vec<Action> = (0..n)
            .map(|_| {
                Action::Continuous([rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)])
            })
            .collect();
        batch.step(&actions, &mut obs).unwrap();
        for (i, o) in batch.outcomes().iter().enumerate() {
            let Some(o) = o else { continue };
            out[3] += 1;
            out[2] += u64::from(o.filter.infeasible);
            collided[i] |= o.events.collision;
            if o.terminated || o.truncated {
                out[0] += 1;
                out[1] += u64::from(std::mem::take(&mut collided[i]));
            }
        }
    }
    out
}

#[test]
fn exact_families_never_collide_behind_the_vo_shield() {
    let plain = FamilyParams::default();
    for family in [
        "head_on",
        "crossing_stand_on",
        "overtaken",
        "multi_ship",
        "imazu",
    ] {
        let [episodes, collisions, infeasible, steps] = soak(family, &plain, ShieldMode::Vo, 200);
        assert_eq!(collisions, 0, "{family}: {collisions} of {episodes}");
        assert!(
            (infeasible as f64) < 1e-3 * steps as f64,
            "{family}: {infeasible} infeasible of {steps} steps"
        );
    }
}

#[test]
fn the_shield_cuts_collisions_with_rogue_traffic() {
    let rogue = FamilyParams {
        behaviour: TargetBehaviour::Rogue,
        ..FamilyParams::default()
    };
    let off = soak("multi_ship", &rogue, ShieldMode::Off, 200)[1];
    let on = soak("multi_ship", &rogue, ShieldMode::Hivo, 200)[1];
    assert!(off >= 20, "rogue traffic is a threat: {off} of 200");
    assert!(10 * on <= off, "shielded {on} vs unshielded {off}");
}
