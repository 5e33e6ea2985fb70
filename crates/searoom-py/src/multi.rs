//! `MultiEnv` (K learning ships in one world, `searoom_sim::MultiEnv`) and `MultiBatch` (W of
//! them as `W x K` slots, `searoom_sim::multi::MultiBatch`), with the GIL released while they
//! step. Actions come as one array for all agents (or slots); the PettingZoo and
//! stable-baselines3 layers are `searoom.multiagent` and `searoom.sb3`.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString};
use searoom_sim::batch::MAX_THREADS;
use searoom_sim::multi::{MAX_SLOTS, MultiBatch};
use searoom_sim::scenario::MAX_AGENTS;
use searoom_sim::{
    Action, ActionKind, EnvConfig, MultiEnv, MultiSource, ShieldConfig, StepOutcome,
    next_episode_seed,
};

use crate::config::from_py;
use crate::convert::IntArg;
use crate::env::info_dict;
use crate::error::{Error, Result, guard};

/// A multi-agent scenario source from Python: a family name, JSON text or a file path (a
/// str), or a scenario document (a dict).
fn multi_source(scenario: &Bound<'_, PyAny>, n_agents: usize) -> Result<MultiSource> {
    if let Ok(text) = scenario.cast::<PyString>() {
        return Ok(MultiSource::parse(&text.to_cow()?, n_agents)?);
    }
    if scenario.is_none() {
        return Err(Error::argument(
            "scenario must be a family name, a scenario dict or a file path, got None",
        ));
    }
    let document = crate::config::to_value("scenario", scenario)?.to_string();
    Ok(MultiSource::parse(&document, n_agents)?)
}

/// Reads one action per agent from a `(n, 2)` float64 array or an `(n,)` int64 array.
fn read_actions(
    kind: ActionKind,
    continuous: Option<PyReadonlyArray2<'_, f64>>,
    discrete: Option<PyReadonlyArray1<'_, i64>>,
    n: usize,
    out: &mut Vec<Action>,
) -> Result<()> {
    out.clear();
    match (kind, continuous, discrete) {
        (ActionKind::Continuous, Some(a), None) => {
            let a = a.as_array();
            if a.shape() != [n, 2] {
                return Err(Error::argument(format!(
                    "actions: expected shape ({n}, 2), got {:?}",
                    a.shape()
                )));
            }
            out.extend(
                a.rows()
                    .into_iter()
                    .map(|r| Action::Continuous([r[0], r[1]])),
            );
        }
        (ActionKind::Discrete, None, Some(d)) => {
            let d = d.as_array();
            if d.len() != n {
                return Err(Error::argument(format!(
                    "actions: expected shape ({n},), got ({},)",
                    d.len()
                )));
            }
            for (i, &x) in d.iter().enumerate() {
                let x = usize::try_from(x).map_err(|_| {
                    Error::argument(format!("agent_{i}: discrete action {x} is negative"))
                })?;
                out.push(Action::Discrete(x));
            }
        }
        (kind, ..) => {
            return Err(Error::argument(format!(
                "actions: this environment takes {kind:?} actions"
            )));
        }
    }
    Ok(())
}

/// K learning ships in one world, each behind its own shield (configuration dicts as for
/// `Env`; `scenario` a multi-agent family, a scenario dict or JSON text, or a file path).
#[pyclass(name = "MultiEnv", module = "searoom._native")]
pub(crate) struct PyMultiEnv {
    env: MultiEnv,
    source: MultiSource,
    last_seed: Option<u64>,
    actions: Vec<Action>,
    outcomes: Vec<Option<StepOutcome>>,
}

#[pymethods]
impl PyMultiEnv {
    #[new]
    #[pyo3(signature = (scenario, n_agents, config = None, shield = None))]
    fn new(
        scenario: &Bound<'_, PyAny>,
        n_agents: IntArg,
        config: Option<&Bound<'_, PyAny>>,
        shield: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self> {
        guard(|| {
            let n_agents = n_agents.within("n_agents", 1, MAX_AGENTS)?;
            let config: EnvConfig = from_py("config", config)?;
            let shield: ShieldConfig = from_py("shield", shield)?;
            let env = MultiEnv::new(config, shield, n_agents)?;
            Ok(Self {
                source: multi_source(scenario, n_agents)?,
                env,
                last_seed: None,
                actions: Vec::with_capacity(n_agents),
                outcomes: vec![None; n_agents],
            })
        })
    }

    /// Starts an episode with `seed` (`None` continues the chain of the last one); returns the
    /// `(n_agents, obs_len)` first observations.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<IntArg>,
    ) -> Result<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let seed = seed.map(|s| s.seed("seed")).transpose()?;
            let seed = match (seed, self.last_seed) {
                (Some(s), _) => s,
                (None, Some(last)) => next_episode_seed(last),
                (None, None) => 0,
            };
            let scenario = self.source.scenario(seed)?;
            let (k, len) = (self.env.n_agents(), self.env.observation_len());
            let mut obs = vec![0.0f32; k * len];
            let env = &mut self.env;
            py.detach(|| guard(|| Ok(env.reset(&scenario, seed, &mut obs)?)))?;
            self.last_seed = Some(seed);
            Ok(obs.into_pyarray(py).reshape([k, len])?)
        })
    }

    /// Seed of the present episode (None before the first reset).
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.last_seed
    }

    /// Steps every present agent: `continuous` a `(n_agents, 2)` float64 array or `discrete`
    /// an `(n_agents,)` int64 array (rows of absent agents are ignored). Returns (obs,
    /// rewards, terminated, truncated, infos) with one row, value or info per agent; the info
    /// of an agent that was not present is None.
    #[allow(clippy::type_complexity)] // the step tuple
    #[pyo3(signature = (continuous = None, discrete = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        continuous: Option<PyReadonlyArray2<'py, f64>>,
        discrete: Option<PyReadonlyArray1<'py, i64>>,
    ) -> Result<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyList>,
    )> {
        guard(|| {
            let (k, len) = (self.env.n_agents(), self.env.observation_len());
            read_actions(
                self.env.config().action,
                continuous,
                discrete,
                k,
                &mut self.actions,
            )?;
            let mut obs = vec![0.0f32; k * len];
            let Self {
                env,
                actions,
                outcomes,
                ..
            } = self;
            py.detach(|| guard(|| Ok(env.step(actions, &mut obs, outcomes)?)))?;
            let rewards: Vec<f64> = outcomes
                .iter()
                .map(|o| o.map_or(0.0, |o| o.reward))
                .collect();
            let terminated: Vec<bool> = outcomes
                .iter()
                .map(|o| o.is_some_and(|o| o.terminated))
                .collect();
            let truncated: Vec<bool> = outcomes
                .iter()
                .map(|o| o.is_some_and(|o| o.truncated))
                .collect();
            let infos = PyList::empty(py);
            for o in outcomes.iter() {
                match o {
                    Some(o) => infos.append(info_dict(py, o)?)?,
                    None => infos.append(py.None())?,
                }
            }
            Ok((
                obs.into_pyarray(py).reshape([k, len])?,
                rewards.into_pyarray(py),
                terminated.into_pyarray(py),
                truncated.into_pyarray(py),
                infos,
            ))
        })
    }

    /// Per agent: still in the world.
    fn present<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let p: Vec<bool> = (0..self.env.n_agents())
            .map(|i| self.env.is_present(i))
            .collect();
        p.into_pyarray(py)
    }

    /// Whether the episode has ended for all (or none has begun).
    fn is_over(&self) -> bool {
        self.env.is_over()
    }

    #[getter]
    fn n_agents(&self) -> usize {
        self.env.n_agents()
    }

    #[getter]
    fn observation_len(&self) -> usize {
        self.env.observation_len()
    }

    #[getter]
    fn discrete(&self) -> bool {
        self.env.config().action == ActionKind::Discrete
    }
}

/// W multi-agent worlds of K agents as `W x K` slots (slot `w K + i` is agent `i` of world
/// `w`), with PettingZoo's black-death convention as SuperSuit chains it (see
/// `searoom_sim::multi::MultiBatch`).
#[pyclass(name = "MultiBatch", module = "searoom._native")]
pub(crate) struct PyMultiBatch {
    batch: MultiBatch,
    continuous: Vec<f64>,
    discrete: Vec<i64>,
}

#[pymethods]
impl PyMultiBatch {
    #[new]
    #[pyo3(
        signature = (scenario, n_worlds, n_agents, config = None, shield = None, threads = IntArg::new(2)),
        text_signature = "(scenario, n_worlds, n_agents, config=None, shield=None, threads=2)"
    )]
    fn new(
        scenario: &Bound<'_, PyAny>,
        n_worlds: IntArg,
        n_agents: IntArg,
        config: Option<&Bound<'_, PyAny>>,
        shield: Option<&Bound<'_, PyAny>>,
        threads: IntArg,
    ) -> Result<Self> {
        guard(|| {
            let n_agents = n_agents.within("n_agents", 1, MAX_AGENTS)?;
            let n_worlds = n_worlds.within("n_worlds", 1, MAX_SLOTS)?;
            let threads = threads.within("threads", 1, MAX_THREADS)?;
            let config: EnvConfig = from_py("config", config)?;
            let shield: ShieldConfig = from_py("shield", shield)?;
            // The agent count is checked before the source, which only checks it for families.
            MultiEnv::new(config.clone(), shield, n_agents)?;
            let source = multi_source(scenario, n_agents)?;
            Ok(Self {
                batch: MultiBatch::new(config, shield, source, n_worlds, n_agents, threads)?,
                continuous: Vec::new(),
                discrete: Vec::new(),
            })
        })
    }

    /// Resets every world (world `w` with `seed + w`; `None` continues each world's chain);
    /// returns the `(n_slots, obs_len)` first observations.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<IntArg>,
    ) -> Result<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let seed = seed.map(|s| s.seed("seed")).transpose()?;
            let (n, len) = (self.batch.n_slots(), self.batch.observation_len());
            let mut obs = vec![0.0f32; n * len];
            let batch = &mut self.batch;
            py.detach(|| guard(|| Ok(batch.reset(seed, &mut obs)?)))?;
            Ok(obs.into_pyarray(py).reshape([n, len])?)
        })
    }

    /// Steps every world: `actions` a `(n_slots, 2)` float64 array (continuous) or an
    /// `(n_slots,)` int64 array (discrete). Returns new arrays (obs, rewards float32, dones,
    /// closed): `closed[w]` says world `w` had its closing step and reset (its slots' terminal
    /// observations are zeros).
    #[allow(clippy::type_complexity)] // the step tuple
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> Result<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        guard(|| {
            let (n, len) = (self.batch.n_slots(), self.batch.observation_len());
            let continuous = self.batch.world(0).config().action == ActionKind::Continuous;
            if continuous {
                let a: PyReadonlyArray2<'py, f64> = actions.extract().map_err(|_| {
                    Error::argument(format!(
                        "actions: expected a float64 array of shape ({n}, 2)"
                    ))
                })?;
                let a = a.as_array();
                if a.shape() != [n, 2] {
                    return Err(Error::argument(format!(
                        "actions: expected shape ({n}, 2), got {:?}",
                        a.shape()
                    )));
                }
                self.continuous.clear();
                self.continuous.extend(a.iter());
            } else {
                let a: PyReadonlyArray1<'py, i64> = actions.extract().map_err(|_| {
                    Error::argument(format!("actions: expected an int64 array of shape ({n},)"))
                })?;
                let a = a.as_array();
                if a.len() != n {
                    return Err(Error::argument(format!(
                        "actions: expected shape ({n},), got ({},)",
                        a.len()
                    )));
                }
                self.discrete.clear();
                self.discrete.extend(a.iter());
            }
            let mut obs = vec![0.0f32; n * len];
            let Self {
                batch,
                continuous: c,
                discrete: d,
            } = self;
            py.detach(|| {
                guard(|| {
                    let (c, d) = if continuous {
                        (Some(&c[..]), None)
                    } else {
                        (None, Some(&d[..]))
                    };
                    Ok(batch.step_flat(c, d, &mut obs)?)
                })
            })?;
            Ok((
                obs.into_pyarray(py).reshape([n, len])?,
                batch.rewards().to_vec().into_pyarray(py),
                batch.dones().to_vec().into_pyarray(py),
                batch.closed().to_vec().into_pyarray(py),
            ))
        })
    }

    /// Seed of world `w`'s present episode.
    fn seed(&self, w: usize) -> Result<u64> {
        if w >= self.batch.n_worlds() {
            return Err(Error::argument(format!(
                "world {w} is not in 0..{}",
                self.batch.n_worlds()
            )));
        }
        Ok(self.batch.seed(w))
    }

    #[getter]
    fn n_slots(&self) -> usize {
        self.batch.n_slots()
    }

    #[getter]
    fn n_worlds(&self) -> usize {
        self.batch.n_worlds()
    }

    #[getter]
    fn n_agents(&self) -> usize {
        self.batch.n_agents()
    }

    #[getter]
    fn observation_len(&self) -> usize {
        self.batch.observation_len()
    }

    #[getter]
    fn discrete(&self) -> bool {
        self.batch.world(0).config().action == ActionKind::Discrete
    }
}
