//! The environment core: action mapping, observation layout and ranking, every reward term in
//! a scene that should trigger it (and not otherwise), cost, episode end, determinism, the
//! state export, and random rollouts over every scenario family.

#[path = "../common/mod.rs"]
mod common;

use common::*;
use searoom_sim::env::observation::{OWN_FEATURES, SLOT_FEATURE_NAMES, SLOT_FEATURES};
use searoom_sim::env::{ContactDisc, FilterInput, FilterReport, Manoeuvre, min_ttc_unshielded};
use searoom_sim::scenario::{Behaviour, Bounds, Scenario, StaticObstacle};
use searoom_sim::{
    Action, ActionKind, CurrentConfig, DISCRETE_ACTIONS, Encounter, Env, EnvConfig, EnvError,
    FAMILIES, FamilyParams, RewardTerms, SimError, StepOutcome, Unshielded, Vec2, VelocityFilter,
    feature_names, generate_by_name, observation_len,
};

mod actions;
mod at_rest;
mod encounter_term;
mod episodes;
mod observation;
mod rewards;

fn cv() -> Behaviour {
    Behaviour::ConstantVelocity
}

fn config(action: ActionKind) -> EnvConfig {
    EnvConfig {
        action,
        ..EnvConfig::default()
    }
}

fn make<F: VelocityFilter>(sc: &Scenario, config: EnvConfig, filter: F) -> (Env<F>, Vec<f32>) {
    let mut env = Env::new(config, filter).unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    env.reset(sc, 7, &mut obs).unwrap();
    (env, obs)
}

fn continuous(sc: &Scenario) -> (Env, Vec<f32>) {
    make(sc, config(ActionKind::Continuous), Unshielded)
}

fn discrete(sc: &Scenario) -> (Env, Vec<f32>) {
    make(sc, config(ActionKind::Discrete), Unshielded)
}

fn index_of(name: &str) -> usize {
    DISCRETE_ACTIONS
        .iter()
        .position(|m: &Manoeuvre| m.name == name)
        .unwrap()
}

fn slot(obs: &[f32], i: usize) -> &[f32] {
    &obs[OWN_FEATURES + i * SLOT_FEATURES..OWN_FEATURES + (i + 1) * SLOT_FEATURES]
}

fn feature(name: &str) -> usize {
    SLOT_FEATURE_NAMES.iter().position(|n| *n == name).unwrap()
}

/// A small deterministic generator for random policies.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}
