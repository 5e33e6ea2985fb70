//! Test and benchmark hooks, compiled only with the cargo feature `fault-injection` (`make
//! build` turns it on; a published wheel has none of them): a deliberate panic at the boundary,
//! and the random action sets of `Batch._bench_steps` (the batch's own hooks are in
//! `batch.rs`).

use pyo3::prelude::*;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::{Action, ActionKind, DISCRETE_ACTIONS};

use crate::error::{Result, guard};

/// Panics on purpose, so tests can check that a Rust panic surfaces as InternalError; with
/// detached=True the panic happens while the GIL is released.
#[pyfunction]
#[pyo3(signature = (detached = false))]
pub(crate) fn _panic_for_tests(py: Python<'_>, detached: bool) -> Result<()> {
    guard(|| {
        if detached {
            py.detach(|| panic!("deliberate panic for tests (detached)"))
        } else {
            panic!("deliberate panic for tests")
        }
    })
}

/// `sets` sets of `n` uniform random actions of `kind`, drawn from `seed`.
pub(crate) fn random_action_sets(
    kind: ActionKind,
    n: usize,
    sets: usize,
    seed: u64,
) -> Vec<Vec<Action>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..sets)
        .map(|_| {
            (0..n)
                .map(|_| match kind {
                    ActionKind::Continuous => Action::Continuous([
                        rng.random_range(-1.0..=1.0),
                        rng.random_range(-1.0..=1.0),
                    ]),
                    ActionKind::Discrete => {
                        Action::Discrete(rng.random_range(0..DISCRETE_ACTIONS.len()))
                    }
                })
                .collect()
        })
        .collect()
}
