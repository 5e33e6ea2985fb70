//! The encounter audit (`searoom_sim::colreg::audit`) for Python: ship samples as arrays in,
//! the verdicts out as a list of dicts (`searoom.colregs` adds the ship ids).

use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use searoom_sim::{AuditConfig, Track, audit};

use crate::config::{from_py, to_py};
use crate::error::{Error, Result, guard};

/// Audits ship 0's encounters with every other ship. `t` (T,) are the sample times; `x`, `y`,
/// `heading`, `speed` are (ships, T) float64 arrays (NaN marks a sample where a ship is absent);
/// `lengths` and `radii` (ships,) the hull lengths and collision radii; `config` an
/// AuditConfig as a dict (None: the defaults). Returns the verdicts, a list of dicts.
#[pyfunction]
#[pyo3(signature = (t, x, y, heading, speed, lengths, radii, config = None))]
#[allow(clippy::too_many_arguments)] // one array per recorded quantity
pub(crate) fn audit_encounters<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'_, f64>,
    x: PyReadonlyArray2<'_, f64>,
    y: PyReadonlyArray2<'_, f64>,
    heading: PyReadonlyArray2<'_, f64>,
    speed: PyReadonlyArray2<'_, f64>,
    lengths: PyReadonlyArray1<'_, f64>,
    radii: PyReadonlyArray1<'_, f64>,
    config: Option<&Bound<'py, PyAny>>,
) -> Result<Bound<'py, PyAny>> {
    guard(|| {
        let config: AuditConfig = from_py("config", config)?;
        let t = t.as_slice()?;
        let (lengths, radii) = (lengths.as_slice()?, radii.as_slice()?);
        let n_ships = lengths.len();
        let arrays = [
            ("x", &x),
            ("y", &y),
            ("heading", &heading),
            ("speed", &speed),
        ];
        for (name, a) in arrays {
            if a.shape() != [n_ships, t.len()] {
                return Err(Error::argument(format!(
                    "{name}: expected shape ({n_ships}, {}) (ships, samples), got {:?}",
                    t.len(),
                    a.shape()
                )));
            }
        }
        if radii.len() != n_ships || n_ships == 0 {
            return Err(Error::argument(
                "lengths and radii: one entry per ship, own ship first",
            ));
        }
        let (x, y) = (x.as_slice()?, y.as_slice()?);
        let (heading, speed) = (heading.as_slice()?, speed.as_slice()?);
        let n = t.len();
        let tracks: Vec<Track<'_>> = (0..n_ships)
            .map(|i| Track {
                length: lengths[i],
                radius: radii[i],
                x: &x[i * n..(i + 1) * n],
                y: &y[i * n..(i + 1) * n],
                heading: &heading[i * n..(i + 1) * n],
                speed: &speed[i * n..(i + 1) * n],
            })
            .collect();
        let verdicts = py.detach(|| audit(t, &tracks[0], &tracks[1..], &config))?;
        to_py(py, &verdicts)
    })
}

/// The audit's default thresholds, as a dict.
#[pyfunction]
pub(crate) fn default_audit_config(py: Python<'_>) -> Result<Bound<'_, PyAny>> {
    guard(|| to_py(py, &AuditConfig::default()))
}
