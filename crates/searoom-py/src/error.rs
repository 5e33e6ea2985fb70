//! The exception hierarchy of `searoom._native` and the one place where Rust errors and panics
//! become Python exceptions.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyFileNotFoundError};
use pyo3::intern;
use pyo3::prelude::*;
use searoom_geometry::GeometryError;
use searoom_sim::{BatchError, EnvError, MultiError, ScenarioError, SimError};

create_exception!(
    searoom._native,
    SearoomError,
    PyException,
    "Base class of every exception searoom raises."
);
// `create_exception!` takes one base; module init adds `ValueError` / `RuntimeError` as the
// second base so that callers can catch these the usual Python way.
create_exception!(
    searoom._native,
    InvalidArgumentError,
    SearoomError,
    "An argument was rejected: non-finite, negative, out of range, or of the wrong shape or dtype. Also a ValueError."
);
// Its base is FileNotFoundError (an OSError's layout); module init puts InvalidArgumentError
// before it, so that the `except` clauses of either kind catch it.
create_exception!(
    searoom._native,
    MissingFileError,
    PyFileNotFoundError,
    "A file named as an argument (a scenario or model file) does not exist. Also an InvalidArgumentError and a FileNotFoundError."
);
create_exception!(
    searoom._native,
    InternalError,
    SearoomError,
    "A bug inside searoom (a Rust panic was caught at the boundary). Also a RuntimeError."
);

create_exception!(
    searoom._native,
    ResetNeededError,
    SearoomError,
    "The environment must be reset: step was called before reset or after the episode ended. Also a RuntimeError."
);

/// Everything an entry point can fail with, before it reaches Python.
#[derive(Debug)]
pub(crate) enum Error {
    /// The geometry crate rejected an input.
    Geometry(GeometryError),
    /// The geometry crate rejected row `row` of a batch.
    Row { row: usize, source: GeometryError },
    /// The binding rejected an argument (shape, dtype, kind name, ...).
    Argument(String),
    /// An argument's field was rejected: `path` names it (`shield.rule17.tcpa`), `msg` says
    /// why (naming it too).
    Field { path: String, msg: String },
    /// A Rust panic, caught.
    Panic(String),
    /// A Python exception raised while converting (passed through unchanged).
    Py(PyErr),
    /// The environment core rejected a call.
    Env(EnvError),
    /// A batch of environments rejected a call.
    Batch(BatchError),
    /// A multi-agent environment or batch rejected a call.
    Multi(MultiError),
}

impl Error {
    pub(crate) fn argument(msg: impl Into<String>) -> Self {
        Error::Argument(msg.into())
    }

    pub(crate) fn field(path: String, msg: impl Into<String>) -> Self {
        Error::Field {
            path,
            msg: msg.into(),
        }
    }

    /// A failed downcast of an argument already checked, as an argument error.
    pub(crate) fn from_cast(e: impl std::fmt::Display) -> Self {
        Error::Argument(e.to_string())
    }

    /// Tags a batch row onto a geometry error.
    pub(crate) fn at_row(row: usize) -> impl FnOnce(GeometryError) -> Error {
        move |source| Error::Row { row, source }
    }
}

impl From<GeometryError> for Error {
    fn from(e: GeometryError) -> Self {
        Error::Geometry(e)
    }
}

impl From<EnvError> for Error {
    fn from(e: EnvError) -> Self {
        Error::Env(e)
    }
}

impl From<BatchError> for Error {
    fn from(e: BatchError) -> Self {
        Error::Batch(e)
    }
}

impl From<MultiError> for Error {
    fn from(e: MultiError) -> Self {
        Error::Multi(e)
    }
}

impl From<ScenarioError> for Error {
    fn from(e: ScenarioError) -> Self {
        if e.not_found {
            Error::Py(with_path(
                MissingFileError::new_err(e.reason),
                "scenario".to_owned(),
            ))
        } else {
            Error::field(scenario_path(&e), format!("scenario: {e}"))
        }
    }
}

impl From<SimError> for Error {
    fn from(e: SimError) -> Self {
        match sim_path(&e) {
            Some(path) => Error::field(path, e.to_string()),
            None => Error::Argument(e.to_string()),
        }
    }
}

/// The field path of a scenario error: `scenario`, then the error's path in the document.
fn scenario_path(e: &ScenarioError) -> String {
    match e.path.as_str() {
        "" => "scenario".to_owned(),
        p if p.starts_with('[') => format!("scenario{p}"),
        p => format!("scenario.{p}"),
    }
}

fn sim_path(e: &SimError) -> Option<String> {
    match e {
        SimError::Invalid { field, .. } => Some((*field).to_owned()),
        SimError::Geometry(_) => None,
    }
}

/// The field path of an environment's error, when it names a field.
fn env_path(e: &EnvError) -> Option<String> {
    match e {
        // The environment's own fields are the `config` argument's; a batch reports its
        // shield's as a config error too, with their `shield.` path.
        EnvError::Config(e) => sim_path(e).map(|p| {
            if p.starts_with("shield.") {
                p
            } else {
                format!("config.{p}")
            }
        }),
        EnvError::Scenario(e) => Some(scenario_path(e)),
        _ => None,
    }
}

/// InvalidArgumentError with `path` as its `path` attribute (the class's is None).
fn invalid_argument(msg: String, path: Option<String>) -> PyErr {
    let err = InvalidArgumentError::new_err(msg);
    match path {
        Some(path) => with_path(err, path),
        None => err,
    }
}

/// `err` with its `path` attribute set.
fn with_path(err: PyErr, path: String) -> PyErr {
    Python::attach(|py| {
        // Setting an attribute of a fresh exception does not fail; if it did, the exception
        // would still be raised, without its path.
        let _ = err.value(py).setattr(intern!(py, "path"), path);
    });
    err
}

/// A fresh array that is not contiguous: never, unless numpy changes.
impl From<numpy::AsSliceError> for Error {
    fn from(e: numpy::AsSliceError) -> Self {
        Error::Py(e.into())
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Py(e)
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        match e {
            Error::Geometry(e) => InvalidArgumentError::new_err(e.to_string()),
            Error::Row { row, source } => {
                InvalidArgumentError::new_err(format!("row {row}: {source}"))
            }
            Error::Argument(msg) => InvalidArgumentError::new_err(msg),
            Error::Field { path, msg } => invalid_argument(msg, Some(path)),
            Error::Panic(msg) => InternalError::new_err(format!(
                "internal error in searoom (please report it): {msg}"
            )),
            Error::Py(e) => e,
            Error::Env(e @ (EnvError::NotReset | EnvError::EpisodeOver)) => {
                ResetNeededError::new_err(e.to_string())
            }
            // A derived value the simulation rejected mid-episode is searoom's fault.
            Error::Env(e @ EnvError::Sim(_)) => {
                InternalError::new_err(format!("internal error in searoom (please report it): {e}"))
            }
            Error::Env(e) => invalid_argument(e.to_string(), env_path(&e)),
            Error::Batch(e) => batch_error(e),
            Error::Multi(e) => multi_error(e),
        }
    }
}

/// A batch error raises what the same error of one environment raises, its message naming
/// the environment.
fn batch_error(e: BatchError) -> PyErr {
    let msg = e.to_string();
    match e {
        BatchError::Poisoned
        | BatchError::Env {
            error: EnvError::NotReset | EnvError::EpisodeOver,
            ..
        } => ResetNeededError::new_err(msg),
        BatchError::Env {
            error: EnvError::Sim(_),
            ..
        } => InternalError::new_err(format!(
            "internal error in searoom (please report it): {msg}"
        )),
        BatchError::Argument { field, .. } => invalid_argument(msg, Some(field.to_owned())),
        BatchError::Env { error, .. } => invalid_argument(msg, env_path(&error)),
        BatchError::Scenario { error, .. } => invalid_argument(msg, Some(scenario_path(&error))),
    }
}

/// A multi-agent error raises what the same error of one environment raises, its message
/// naming the agent (`agent_3: ...`); its `path` is the field's, else `actions.agent_3`.
fn multi_error(e: MultiError) -> PyErr {
    let msg = e.to_string();
    match e {
        MultiError::Agent {
            error: EnvError::NotReset | EnvError::EpisodeOver,
            ..
        } => ResetNeededError::new_err(msg),
        MultiError::Agent {
            error: EnvError::Sim(_),
            ..
        } => InternalError::new_err(format!(
            "internal error in searoom (please report it): {msg}"
        )),
        MultiError::Agent { agent, error } => invalid_argument(
            msg,
            Some(env_path(&error).unwrap_or_else(|| format!("actions.agent_{agent}"))),
        ),
        MultiError::Argument { field, .. } => invalid_argument(msg, Some(field.to_owned())),
        MultiError::Scenario(error) => {
            if error.not_found {
                with_path(
                    MissingFileError::new_err(error.reason),
                    "scenario".to_owned(),
                )
            } else {
                invalid_argument(msg, Some(scenario_path(&error)))
            }
        }
    }
}

pub(crate) type Result<T> = std::result::Result<T, Error>;

/// Runs `f`, turning a panic into [`Error::Panic`] so that it never unwinds into Python.
/// Safe to call without the GIL.
pub(crate) fn guard<T>(f: impl FnOnce() -> Result<T>) -> Result<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic with a non-string payload".to_owned());
        Err(Error::Panic(msg))
    })
}

/// Gives the exceptions their second base (see above) and InvalidArgumentError its `path`
/// attribute (None unless the error names a field). Called once from module init.
pub(crate) fn add_builtin_bases(py: Python<'_>) -> PyResult<()> {
    use pyo3::exceptions::{PyRuntimeError, PyValueError};
    use pyo3::types::PyTuple;
    let base = py.get_type::<SearoomError>();
    let invalid = py.get_type::<InvalidArgumentError>();
    invalid.setattr(intern!(py, "path"), py.None())?;
    for (ty, builtin) in [
        (
            py.get_type::<InvalidArgumentError>(),
            py.get_type::<PyValueError>(),
        ),
        (
            py.get_type::<InternalError>(),
            py.get_type::<PyRuntimeError>(),
        ),
        (
            py.get_type::<ResetNeededError>(),
            py.get_type::<PyRuntimeError>(),
        ),
    ] {
        if !ty.is_subclass(&builtin)? {
            ty.setattr("__bases__", PyTuple::new(py, [&base, &builtin])?)?;
        }
    }
    let missing = py.get_type::<MissingFileError>();
    if !missing.is_subclass(&invalid)? {
        let builtin = py.get_type::<PyFileNotFoundError>();
        missing.setattr("__bases__", PyTuple::new(py, [&invalid, &builtin])?)?;
    }
    Ok(())
}
