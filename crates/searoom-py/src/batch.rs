//! `Batch`: N environments stepped together in Rust (`searoom_sim::Batch`), with the GIL
//! released while they step. Observations come back as one `(N, obs_len)` float32 array, the
//! per-environment results as flat arrays (`info()`), which `searoom.vector` arranges into
//! Gymnasium's and stable-baselines3's info layouts.

use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyReadonlyArray1,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use searoom_sim::{
    Action, ActionKind, Autoreset, Batch, DISCRETE_ACTIONS, EnvConfig, EnvState, FamilyParams,
    RewardTerms, ScenarioSource, ShieldConfig, StepOutcome,
};

use crate::convert::describe;
use crate::env::{from_json, state_dict};
use crate::error::{Error, Result, guard};

fn autoreset_from_name(name: &str) -> Result<Autoreset> {
    match name {
        "next_step" => Ok(Autoreset::NextStep),
        "same_step" => Ok(Autoreset::SameStep),
        "disabled" => Ok(Autoreset::Disabled),
        other => Err(Error::argument(format!(
            "autoreset={other:?}: expected \"next_step\", \"same_step\" or \"disabled\""
        ))),
    }
}

fn autoreset_name(mode: Autoreset) -> &'static str {
    match mode {
        Autoreset::NextStep => "next_step",
        Autoreset::SameStep => "same_step",
        Autoreset::Disabled => "disabled",
    }
}

/// N shielded environments of one configuration and scenario source, stepped together
/// (configuration as for `Env`; `scenario` a family name, a scenario JSON object as text, or a
/// file path; `autoreset` "next_step", "same_step" or "disabled"; `threads=0` one per core).
#[pyclass(name = "Batch", module = "searoom._native")]
pub(crate) struct PyBatch {
    batch: Batch,
    params: FamilyParams,
    obs: Vec<f32>,
    actions: Vec<Action>,
    state: EnvState,
}

#[pymethods]
impl PyBatch {
    #[new]
    #[pyo3(signature = (num_envs, config = "{}", shield = "{}", params = "{}", scenario = "head_on", autoreset = "next_step", threads = 0))]
    fn new(
        num_envs: i64,
        config: &str,
        shield: &str,
        params: &str,
        scenario: &str,
        autoreset: &str,
        threads: i64,
    ) -> Result<Self> {
        guard(|| {
            let num_envs = usize::try_from(num_envs)
                .map_err(|_| Error::argument(format!("num_envs must be >= 1, got {num_envs}")))?;
            let threads = usize::try_from(threads)
                .map_err(|_| Error::argument(format!("threads must be >= 0, got {threads}")))?;
            let config: EnvConfig = from_json("config", config)?;
            let shield: ShieldConfig = from_json("shield", shield)?;
            let params: FamilyParams = from_json("params", params)?;
            params.validate()?;
            let source = ScenarioSource::parse(scenario, &params)?;
            let mode = autoreset_from_name(autoreset)?;
            let batch = Batch::new(num_envs, config, shield, source, mode, threads)?;
            let obs = vec![0.0; num_envs * batch.observation_len()];
            let hold = match batch.action_kind() {
                ActionKind::Continuous => Action::Continuous([0.0; 2]),
                ActionKind::Discrete => Action::Discrete(0),
            };
            Ok(Self {
                actions: vec![hold; num_envs],
                batch,
                params,
                obs,
                state: EnvState::default(),
            })
        })
    }

    /// Resets every environment: `seeds[i]` (an int, or None to continue environment i's seed
    /// chain) is its episode seed. Returns the observations, a new (N, obs_len) float32 array.
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
    ) -> Result<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let Self { batch, obs, .. } = self;
            py.detach(|| guard(|| Ok(batch.reset(&seeds, obs)?)))?;
            self.observations(py)
        })
    }

    /// Resets the environments where `mask` (a bool array of shape (N,)) is true; returns
    /// every observation.
    fn reset_masked<'py>(
        &mut self,
        py: Python<'py>,
        mask: &Bound<'py, PyAny>,
        seeds: Vec<Option<u64>>,
    ) -> Result<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let n = self.batch.num_envs();
            let mask = bool_mask(mask, n)?;
            let Self { batch, obs, .. } = self;
            py.detach(|| guard(|| Ok(batch.reset_masked(&mask, &seeds, obs)?)))?;
            self.observations(py)
        })
    }

    /// Replaces the scenario source (a family name, JSON text or a path) from the next reset.
    fn set_scenario(&mut self, scenario: &str) -> Result<()> {
        guard(|| {
            let source = ScenarioSource::parse(scenario, &self.params)?;
            self.batch.set_source(source);
            Ok(())
        })
    }

    /// Steps every environment; `actions` is a float32/float64 array of shape (N, 2) in
    /// [-1, 1] (continuous) or an integer array of shape (N,) (discrete). Returns (obs,
    /// rewards float64, terminated, truncated), each a new array; `info()` has the rest.
    #[allow(clippy::type_complexity)] // the Gymnasium step tuple
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> Result<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        guard(|| {
            let kind = self.batch.action_kind();
            read_actions(actions, kind, &mut self.actions)?;
            let Self {
                batch,
                obs,
                actions,
                ..
            } = self;
            py.detach(|| guard(|| Ok(batch.step(actions, obs)?)))?;
            let outs = self.batch.outcomes();
            let reward = column(outs, |o| o.reward, 0.0);
            let terminated = column(outs, |o| o.terminated, false);
            let truncated = column(outs, |o| o.truncated, false);
            Ok((
                self.observations(py)?,
                reward.into_pyarray(py),
                terminated.into_pyarray(py),
                truncated.into_pyarray(py),
            ))
        })
    }

    /// The last step's per-environment results as flat arrays: `stepped` (which environments
    /// stepped; false for a next-step autoreset), `ended`, and every key of the single
    /// environment's info (`reward_terms` and `reward_terms_raw` of shape (N, terms),
    /// `violations` (N, 4) in rule order 14-17, `commanded`/`executed` (N, 2), scalars (N,));
    /// rows that did not step are zero.
    fn info<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyDict>> {
        guard(|| info_arrays(py, self.batch.outcomes(), self.batch.ended()))
    }

    /// The last observation of every environment that ended in the last step (same_step
    /// autoreset; other rows are stale), a new (N, obs_len) array.
    fn final_obs<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let d = self.batch.observation_len();
            let rows = PyArray1::from_slice(py, self.batch.final_obs());
            Ok(rows.reshape([self.batch.num_envs(), d])?)
        })
    }

    /// stable-baselines3's per-environment info list of the last step: an empty dict for an
    /// environment still running; for one that ended, `terminal_observation` (its last
    /// observation, a new array), `TimeLimit.truncated` (truncated and not terminated) and
    /// `is_success` (goal reached). Built here so no Python loop runs over the batch.
    fn sb3_infos<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyList>> {
        guard(|| {
            let d = self.batch.observation_len();
            let list = PyList::empty(py);
            let fin = self.batch.final_obs();
            for (i, (o, &ended)) in self
                .batch
                .outcomes()
                .iter()
                .zip(self.batch.ended())
                .enumerate()
            {
                let info = PyDict::new(py);
                if let (true, Some(o)) = (ended, o) {
                    let last = PyArray1::from_slice(py, &fin[i * d..(i + 1) * d]);
                    info.set_item(intern!(py, "terminal_observation"), last)?;
                    info.set_item(
                        intern!(py, "TimeLimit.truncated"),
                        o.truncated && !o.terminated,
                    )?;
                    info.set_item(intern!(py, "is_success"), o.events.goal_reached)?;
                }
                list.append(info)?;
            }
            Ok(list)
        })
    }

    /// The true state of environment `index` (as `Env.state()`).
    fn state<'py>(&mut self, py: Python<'py>, index: usize) -> Result<Bound<'py, PyDict>> {
        guard(|| {
            let n = self.batch.num_envs();
            let env = self
                .batch
                .env(index)
                .ok_or_else(|| Error::argument(format!("index {index} is not in 0..{n}")))?;
            env.state_into(&mut self.state)?;
            state_dict(py, &self.state)
        })
    }

    /// Episode seed of each environment's present (or last) episode.
    fn seeds(&self) -> Result<Vec<u64>> {
        guard(|| Ok(self.batch.seeds().collect()))
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.batch.num_envs()
    }

    /// Length of one observation.
    #[getter]
    fn observation_len(&self) -> usize {
        self.batch.observation_len()
    }

    /// Whether actions are discrete.
    #[getter]
    fn discrete(&self) -> bool {
        self.batch.action_kind() == ActionKind::Discrete
    }

    /// The autoreset mode's name.
    #[getter]
    fn autoreset(&self) -> &'static str {
        autoreset_name(self.batch.autoreset())
    }

    /// Worker threads used above the work threshold.
    #[getter]
    fn threads(&self) -> usize {
        self.batch.threads()
    }

    /// The sensing range of environment `index`'s episode (m).
    fn sensing_range(&self, index: usize) -> Result<f64> {
        guard(|| {
            let env = self.batch.env(index).ok_or_else(|| {
                Error::argument(format!(
                    "index {index} is not in 0..{}",
                    self.batch.num_envs()
                ))
            })?;
            Ok(env.sensing_range())
        })
    }

    /// Tests only: the next step of environment `index` panics inside the (detached) step.
    fn _inject_panic(&mut self, index: usize) {
        self.batch.inject_panic(index);
    }

    fn __repr__(&self) -> String {
        format!(
            "Batch(num_envs={}, autoreset={:?}, threads={})",
            self.batch.num_envs(),
            autoreset_name(self.batch.autoreset()),
            self.batch.threads()
        )
    }
}

impl PyBatch {
    fn observations<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f32>>> {
        let d = self.batch.observation_len();
        let flat = PyArray1::from_slice(py, &self.obs);
        Ok(flat.reshape([self.batch.num_envs(), d])?)
    }
}

fn bool_mask(obj: &Bound<'_, PyAny>, n: usize) -> Result<Vec<bool>> {
    let arr = obj.cast::<PyArray1<bool>>().map_err(|_| {
        Error::argument(format!(
            "reset_mask must be a numpy bool array of shape ({n},), got {}",
            describe(obj)
        ))
    })?;
    let arr = arr.readonly();
    if arr.len() != n {
        return Err(Error::argument(format!(
            "reset_mask must have shape ({n},), got {}",
            describe(obj)
        )));
    }
    Ok(arr.as_array().to_vec())
}

/// Reads a batch of actions into `out` (one per environment), checking shape and dtype here
/// and values in the batch before anything steps.
fn read_actions(obj: &Bound<'_, PyAny>, kind: ActionKind, out: &mut [Action]) -> Result<()> {
    let n = out.len();
    let expect = match kind {
        ActionKind::Continuous => format!("a float32 or float64 array of shape ({n}, 2)"),
        ActionKind::Discrete => format!("an integer array of shape ({n},)"),
    };
    let arr = obj
        .cast::<PyUntypedArray>()
        .map_err(|_| Error::argument(format!("actions must be {expect}, got {}", describe(obj))))?;
    let bad = || Error::argument(format!("actions must be {expect}, got {}", describe(obj)));
    let py = obj.py();
    let dt = arr.dtype();
    match kind {
        ActionKind::Continuous => {
            if arr.shape() != [n, 2] {
                return Err(bad());
            }
            if dt.is_equiv_to(&numpy::dtype::<f64>(py)) {
                let a = obj
                    .cast::<PyArray2<f64>>()
                    .map_err(Error::from_cast)?
                    .readonly();
                for (slot, row) in out.iter_mut().zip(a.as_array().rows()) {
                    *slot = Action::Continuous([row[0], row[1]]);
                }
            } else if dt.is_equiv_to(&numpy::dtype::<f32>(py)) {
                let a = obj
                    .cast::<PyArray2<f32>>()
                    .map_err(Error::from_cast)?
                    .readonly();
                for (slot, row) in out.iter_mut().zip(a.as_array().rows()) {
                    *slot = Action::Continuous([f64::from(row[0]), f64::from(row[1])]);
                }
            } else {
                return Err(bad());
            }
        }
        ActionKind::Discrete => {
            if arr.shape() != [n] || !b"iu".contains(&dt.kind()) {
                return Err(bad());
            }
            // Any integer dtype, read as int64 (values beyond it cannot be valid indices).
            let as_i64 = obj.call_method1(intern!(py, "astype"), ("int64",))?;
            let a: PyReadonlyArray1<i64> = as_i64.extract()?;
            for (i, (slot, &v)) in out.iter_mut().zip(a.as_array().iter()).enumerate() {
                let index = usize::try_from(v)
                    .ok()
                    .filter(|&k| k < DISCRETE_ACTIONS.len());
                *slot = Action::Discrete(index.ok_or_else(|| {
                    Error::argument(format!(
                        "actions[{i}] = {v}: a discrete action must be in 0..{}",
                        DISCRETE_ACTIONS.len()
                    ))
                })?);
            }
        }
    }
    Ok(())
}

/// One value per environment, `zero` where it did not step.
fn column<T: Copy>(outs: &[Option<StepOutcome>], f: impl Fn(&StepOutcome) -> T, zero: T) -> Vec<T> {
    outs.iter().map(|o| o.as_ref().map_or(zero, &f)).collect()
}

fn info_arrays<'py>(
    py: Python<'py>,
    outs: &[Option<StepOutcome>],
    ended: &[bool],
) -> Result<Bound<'py, PyDict>> {
    let n = outs.len();
    let d = PyDict::new(py);
    let stepped: Vec<bool> = outs.iter().map(Option::is_some).collect();
    d.set_item(intern!(py, "stepped"), stepped.into_pyarray(py))?;
    d.set_item(intern!(py, "ended"), ended.to_vec().into_pyarray(py))?;
    let terms = |f: fn(&StepOutcome) -> &RewardTerms| -> Result<Bound<'py, PyArray2<f64>>> {
        let mut v = Vec::with_capacity(n * RewardTerms::COUNT);
        for o in outs {
            match o {
                Some(o) => v.extend_from_slice(&f(o).as_array()),
                None => v.extend_from_slice(&[0.0; RewardTerms::COUNT]),
            }
        }
        Ok(v.into_pyarray(py).reshape([n, RewardTerms::COUNT])?)
    };
    d.set_item(intern!(py, "reward_terms"), terms(|o| &o.terms)?)?;
    d.set_item(intern!(py, "reward_terms_raw"), terms(|o| &o.raw_terms)?)?;
    let mut v = Vec::with_capacity(n * 4);
    for o in outs {
        let r = o.map(|o| o.violations).unwrap_or_default();
        v.extend_from_slice(&[r.rule14, r.rule15, r.rule16, r.rule17]);
    }
    d.set_item(
        intern!(py, "violations"),
        v.into_pyarray(py).reshape([n, 4])?,
    )?;
    let pairs = |f: fn(&StepOutcome) -> [f64; 2]| -> Result<Bound<'py, PyArray2<f64>>> {
        let mut v = Vec::with_capacity(n * 2);
        for o in outs {
            v.extend_from_slice(&o.as_ref().map_or([0.0; 2], f));
        }
        Ok(v.into_pyarray(py).reshape([n, 2])?)
    };
    d.set_item(
        intern!(py, "commanded"),
        pairs(|o| [o.filter.commanded.x, o.filter.commanded.y])?,
    )?;
    d.set_item(
        intern!(py, "executed"),
        pairs(|o| [o.filter.executed.x, o.filter.executed.y])?,
    )?;
    macro_rules! put {
        ($($key:literal => |$o:ident| $e:expr, $zero:expr);* $(;)?) => {
            $(d.set_item(intern!(py, $key), column(outs, |$o| $e, $zero).into_pyarray(py))?;)*
        };
    }
    put!(
        "cost" => |o| o.cost, 0.0;
        "intervened" => |o| o.filter.intervened, false;
        "correction" => |o| o.filter.correction, 0.0;
        "infeasible" => |o| o.filter.infeasible, false;
        "rules_relaxed" => |o| o.filter.rules_relaxed, false;
        "stand_on_held" => |o| o.filter.stand_on_held, false;
        "min_ttc_before" => |o| o.filter.min_ttc_before, 0.0;
        "min_ttc_after" => |o| o.filter.min_ttc_after, 0.0;
        "n_cones" => |o| o.filter.cones as i64, 0;
        "n_rules" => |o| o.filter.rules as i64, 0;
        "collision" => |o| o.events.collision, false;
        "collisions" => |o| o.events.collisions as i64, 0;
        "near_miss" => |o| o.events.near_miss, false;
        "near_misses" => |o| o.events.near_misses as i64, 0;
        "goal_reached" => |o| o.events.goal_reached, false;
        "out_of_bounds" => |o| o.events.out_of_bounds, false;
        "time_limit" => |o| o.events.time_limit, false;
        "goal_distance" => |o| o.events.goal_distance, 0.0;
        "step" => |o| o.events.step as i64, 0;
        "time" => |o| o.events.time, 0.0;
    );
    Ok(d)
}
