//! `Batch`: N environments stepped together in Rust (`searoom_sim::Batch`), with the GIL
//! released while they step. Observations come back as one `(N, obs_len)` float32 array, the
//! infos already in Gymnasium's vector layout or stable-baselines3's list, built here so that
//! no Python loop runs over the batch. `step_gym` and `step_sb3` make those objects while the
//! crew's helpers step (see `infos.rs`); `step`, `gym_infos` and `sb3_infos` are the same
//! results one call at a time.

use numpy::{
    PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyReadonlyArray1, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::{
    Action, ActionKind, Autoreset, Batch, DISCRETE_ACTIONS, EnvConfig, EnvState, FamilyParams,
    ScenarioSource, ShieldConfig,
    batch::{MAX_ENVS, MAX_THREADS},
};

use crate::convert::{IntArg, describe};
use crate::env::{from_json, state_dict};
use crate::error::{Error, Result, guard};
use crate::infos::{
    GymInfoSet, ObsArray, Sb3Set, Sb3Tuple, StepSet, StepTuple, fill_sb3, gym_infos, prepare_sb3,
};
use crate::kept::{Keepable, Pool};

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
    /// Scratch of the infos: the environments an info covers.
    mask: Vec<bool>,
    kept: KeptSets,
}

/// The step results a batch keeps to hand out again (see `kept.rs`).
#[derive(Default)]
struct KeptSets {
    step: Pool<StepSet>,
    sb3: Pool<Sb3Set>,
    info: Pool<GymInfoSet>,
}

#[pymethods]
impl PyBatch {
    #[new]
    #[pyo3(
        signature = (num_envs, config = "{}", shield = "{}", params = "{}", scenario = "head_on", autoreset = "next_step", threads = IntArg::new(0)),
        text_signature = "(num_envs, config='{}', shield='{}', params='{}', scenario='head_on', autoreset='next_step', threads=0)"
    )]
    fn new(
        num_envs: IntArg,
        config: &str,
        shield: &str,
        params: &str,
        scenario: &str,
        autoreset: &str,
        threads: IntArg,
    ) -> Result<Self> {
        guard(|| {
            let num_envs = num_envs.within("num_envs", 1, MAX_ENVS)?;
            let threads = threads.within("threads", 0, MAX_THREADS)?;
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
                mask: Vec::new(),
                kept: KeptSets::default(),
            })
        })
    }

    /// Resets every environment: `seeds[i]` (an int, or None to continue environment i's seed
    /// chain) is its episode seed. Returns the observations, a new (N, obs_len) float32 array.
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Option<IntArg>>,
    ) -> Result<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let seeds = seed_list(&seeds)?;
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
        seeds: Vec<Option<IntArg>>,
    ) -> Result<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let seeds = seed_list(&seeds)?;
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
    /// rewards float64, terminated, truncated), arrays no one else holds (a kept set filled
    /// again, or new ones; see `kept.rs`); `gym_infos()` and
    /// `sb3_infos()` have the rest.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> Result<StepTuple<'py>> {
        guard(|| {
            let (n, d) = (self.batch.num_envs(), self.batch.observation_len());
            let (arrays, ()) = self.step_into(
                py,
                actions,
                |kept| &mut kept.step,
                || Ok(StepSet::make(py, n, d)),
                |set| set.hand_out(py),
                |_, _| Ok(()),
            )?;
            arrays.fill(&self.batch)
        })
    }

    /// One step for Gymnasium's `VectorEnv.step`: `(obs, rewards, terminated, truncated,
    /// infos, final_info)` as `step()` and `gym_infos()` give them, the info dicts copied (and
    /// new arrays made, when no kept set is free) while the crew's helpers step.
    #[allow(clippy::type_complexity)]
    fn step_gym<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> Result<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
        Option<Bound<'py, PyDict>>,
    )> {
        guard(|| {
            let (n, d) = (self.batch.num_envs(), self.batch.observation_len());
            let (arrays, info) = self.step_into(
                py,
                actions,
                |kept| &mut kept.step,
                || Ok(StepSet::make(py, n, d)),
                |set| set.hand_out(py),
                |py, kept| {
                    GymInfoSet::hand_out(kept.info.take(py, || GymInfoSet::make(py, n))?, py)
                },
            )?;
            let (obs, rewards, terminated, truncated) = arrays.fill(&self.batch)?;
            let (infos, final_info) = gym_infos(py, &self.batch, info, &mut self.mask)?;
            Ok((obs, rewards, terminated, truncated, infos, final_info))
        })
    }

    /// One step for stable-baselines3's `VecEnv.step_wait`: `(obs, rewards float32, dones,
    /// infos)`, `infos` as `sb3_infos()` gives it; made while the helpers step.
    fn step_sb3<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> Result<Sb3Tuple<'py>> {
        guard(|| {
            let (n, d) = (self.batch.num_envs(), self.batch.observation_len());
            let (arrays, infos) = self.step_into(
                py,
                actions,
                |kept| &mut kept.sb3,
                || Ok(Sb3Set::make(py, n, d)),
                |set| set.hand_out(py),
                |py, _| prepare_sb3(py, n),
            )?;
            arrays.fill(&self.batch, infos)
        })
    }

    /// The last step's infos in Gymnasium's vector layout: `(infos, final_info)`. `infos` has
    /// the single environment's keys for every environment that stepped and whose episode goes
    /// on (all that stepped, except under same-step autoreset), each an array over the batch
    /// with a `_key` mask, nested dicts likewise; `final_info` the same for the environments
    /// that ended in a same-step autoreset (None when none did). Rows outside a mask are zero.
    /// The masks of one dict are one shared read-only array.
    fn gym_infos<'py>(
        &mut self,
        py: Python<'py>,
    ) -> Result<(Bound<'py, PyDict>, Option<Bound<'py, PyDict>>)> {
        guard(|| {
            let n = self.batch.num_envs();
            let info = self.kept.info.take(py, || GymInfoSet::make(py, n))?;
            gym_infos(
                py,
                &self.batch,
                GymInfoSet::hand_out(info, py)?,
                &mut self.mask,
            )
        })
    }

    /// Which environments ended an episode in the last step, a new bool array.
    fn ended<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, self.batch.ended())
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
            let list = prepare_sb3(py, self.batch.num_envs())?;
            fill_sb3(&list, &self.batch)?;
            Ok(list)
        })
    }

    /// The true state of environment `index` (as `Env.state()`).
    fn state<'py>(&mut self, py: Python<'py>, index: IntArg) -> Result<Bound<'py, PyDict>> {
        guard(|| {
            let index = self.index(index)?;
            let env = self
                .batch
                .env(index)
                .ok_or_else(|| Error::argument("index out of range"))?;
            env.state_into(&mut self.state)?;
            state_dict(py, &self.state, env)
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

    /// Whether steps run on the pool (the work threshold is met with two threads or more).
    #[getter]
    fn parallel(&self) -> bool {
        self.batch.parallel()
    }

    /// The sensing range of environment `index`'s episode (m).
    fn sensing_range(&self, index: IntArg) -> Result<f64> {
        guard(|| {
            let index = self.index(index)?;
            let env = self
                .batch
                .env(index)
                .ok_or_else(|| Error::argument("index out of range"))?;
            Ok(env.sensing_range())
        })
    }

    /// Benchmarks: `steps` batch steps with uniform random actions drawn in Rust (a pool of 64
    /// action sets from `seed`), the GIL released, nothing returned to Python; the seconds it
    /// took. The pure-Rust reference for the cost of the Python boundary.
    fn _bench_steps(&mut self, py: Python<'_>, steps: IntArg, seed: u64) -> Result<f64> {
        guard(|| {
            let steps = steps.within("steps", 0, i64::MAX as usize)?;
            let n = self.batch.num_envs();
            let kind = self.batch.action_kind();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let pool: Vec<Vec<Action>> = (0..64)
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
                .collect();
            let Self { batch, obs, .. } = self;
            py.detach(|| {
                guard(|| {
                    let start = std::time::Instant::now();
                    for k in 0..steps {
                        batch.step(&pool[k % pool.len()], obs)?;
                    }
                    Ok(start.elapsed().as_secs_f64())
                })
            })
        })
    }

    /// Tests only: the next step of environment `index` panics inside the (detached) step.
    #[cfg(feature = "fault-injection")]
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
    /// An environment index argument, checked against the batch's size.
    fn index(&self, index: IntArg) -> Result<usize> {
        index.within("index", 0, self.batch.num_envs() - 1)
    }

    /// A step whose observations go straight into the array it returns when a kept set of
    /// `pool` is free (`hand_out` gives its arrays); otherwise into the batch's buffer, while
    /// a new set is made during the step (`make`, its cost overlapping the helpers' work) and
    /// the rows copied in after. `prepare` makes the step's other objects during the step.
    #[allow(clippy::too_many_arguments)]
    fn step_into<'py, S: Keepable, A: ObsArray<'py>, T>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        pool: impl Fn(&mut KeptSets) -> &mut Pool<S>,
        make: impl FnOnce() -> Result<S>,
        hand_out: impl Fn(&S) -> A,
        prepare: impl FnOnce(Python<'py>, &mut KeptSets) -> Result<T>,
    ) -> Result<(A, T)> {
        if let Some(i) = pool(&mut self.kept).free(py) {
            let arrays = hand_out(pool(&mut self.kept).kept(i));
            let prepared = self.run_step(py, actions, Some(arrays.obs()), prepare)?;
            return Ok((arrays, prepared));
        }
        let (arrays, prepared) = self.run_step(py, actions, None, |py, kept| {
            let arrays = hand_out(pool(kept).make(py, make)?.get());
            Ok((arrays, prepare(py, kept)?))
        })?;
        arrays
            .obs()
            .readwrite()
            .as_slice_mut()?
            .copy_from_slice(&self.obs);
        Ok((arrays, prepared))
    }

    /// Reads `actions`, starts a step that writes its observations into `obs` (an
    /// `(N, obs_len)` array no one else holds) or, given none, into the batch's buffer, runs
    /// `prepare` with the GIL while the crew's helpers step (the other objects the step
    /// returns), then joins the step with the GIL released. The step's error comes first, then
    /// `prepare`'s (a step that ran but whose objects could not be made: the batch has moved
    /// on).
    fn run_step<'py, T>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        obs: Option<&Bound<'py, PyArray2<f32>>>,
        prepare: impl FnOnce(Python<'py>, &mut KeptSets) -> Result<T>,
    ) -> Result<T> {
        read_actions(actions, self.batch.action_kind(), &mut self.actions)?;
        let mut rows = obs.map(|o| o.readwrite());
        let Self {
            batch,
            obs: buffer,
            actions,
            kept,
            ..
        } = self;
        let out = match rows.as_mut() {
            Some(rows) => rows.as_slice_mut()?,
            None => buffer,
        };
        let (prepared, joined) = batch.step_overlapped(
            actions,
            out,
            || prepare(py, kept),
            |join| py.detach(|| guard(|| Ok(join()?))),
        )?;
        joined?;
        prepared
    }

    fn observations<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f32>>> {
        let d = self.batch.observation_len();
        let flat = PyArray1::from_slice(py, &self.obs);
        Ok(flat.reshape([self.batch.num_envs(), d])?)
    }
}

/// Episode seeds, each an int in `[0, 2**64)` or None.
fn seed_list(seeds: &[Option<IntArg>]) -> Result<Vec<Option<u64>>> {
    seeds
        .iter()
        .enumerate()
        .map(|(i, s)| {
            s.as_ref()
                .map(|s| s.seed(&format!("seeds[{i}]")))
                .transpose()
        })
        .collect()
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

/// Discrete actions of integer `values` into `out`, each checked as an index of
/// `DISCRETE_ACTIONS`.
fn discrete_actions<T>(values: impl Iterator<Item = T>, out: &mut [Action]) -> Result<()>
where
    T: Copy + std::fmt::Display,
    usize: TryFrom<T>,
{
    for (i, (slot, v)) in out.iter_mut().zip(values).enumerate() {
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
    Ok(())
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
            // Any integer dtype, read as int64 or uint64 by its sign, so that the message
            // shows the value given (uint64 2**63 read as int64 would print negative).
            if dt.kind() == b'u' {
                let wide = obj.call_method1(intern!(py, "astype"), ("uint64",))?;
                let a: PyReadonlyArray1<u64> = wide.extract()?;
                discrete_actions(a.as_array().iter().copied(), out)?;
            } else {
                let wide = obj.call_method1(intern!(py, "astype"), ("int64",))?;
                let a: PyReadonlyArray1<i64> = wide.extract()?;
                discrete_actions(a.as_array().iter().copied(), out)?;
            }
        }
    }
    Ok(())
}
