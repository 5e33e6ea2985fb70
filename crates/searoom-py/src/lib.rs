//! `searoom._native`: thin pyo3 bindings of the searoom crates. Every entry point converts its
//! arguments, calls the geometry or simulation crate and converts the result; errors become
//! `InvalidArgumentError`, panics `InternalError` (see `error.rs`). The Python API is
//! `searoom.geometry` and `searoom.env`; pictures are `Renderer`'s (`render.rs`).

use pyo3::prelude::*;

mod batch;
mod colregs;
mod cone;
mod config;
mod convert;
mod disc;
mod env;
mod error;
#[cfg(feature = "fault-injection")]
mod hooks;
mod infos;
mod multi;
mod render;
mod reuse;
mod safety;
mod select;
mod vcs;

/// Native core of searoom (private; use searoom.geometry).
#[pymodule]
mod _native {
    #[pymodule_export]
    use crate::batch::PyBatch;
    #[pymodule_export]
    use crate::colregs::{audit_encounters, default_audit_config};
    #[pymodule_export]
    use crate::cone::{PyCone, PyVelocityObstacle, contains_batch};
    #[pymodule_export]
    use crate::disc::{
        cpa, cpa_batch, min_distance, relative, time_to_collision, time_to_collision_batch,
    };
    #[pymodule_export]
    use crate::env::{
        PyEnv, default_reward_weights, discrete_action_names, encounter_names, family_names,
        feature_table, generate_scenario, reward_term_names, reward_term_table, shield_mode_names,
        ship_role_names,
    };
    #[pymodule_export]
    use crate::error::{
        InternalError, InvalidArgumentError, MissingFileError, ResetNeededError, SearoomError,
    };
    #[cfg(feature = "fault-injection")]
    #[pymodule_export]
    use crate::hooks::_panic_for_tests;
    #[pymodule_export]
    use crate::multi::{PyMultiBatch, PyMultiEnv};
    #[pymodule_export]
    use crate::render::PyRenderer;
    #[pymodule_export]
    use crate::safety::{PyAdaptiveRadius, collision_distance, d_safe};
    #[pymodule_export]
    use crate::select::{min_time_to_collision, safe_velocity};
    #[pymodule_export]
    use crate::vcs::PyVcs;

    /// Version of the searoom crates this module was built from.
    #[pymodule_export]
    #[allow(non_upper_case_globals)] // Python's name for it
    const __version__: &str = env!("CARGO_PKG_VERSION");

    #[pymodule_init]
    fn init(py: pyo3::Python<'_>) -> pyo3::PyResult<()> {
        crate::error::add_builtin_bases(py)
    }
}
