//! The environment core (`Env<Shield>`) as a Python class: configuration from dicts, reset
//! from a family name, a scenario dict, JSON text or a file, step with a continuous or discrete
//! action, the info dict and the true-state export. The Gymnasium layer is `searoom.env`.

use numpy::{
    IntoPyArray, PyArray1, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyList, PyString};
use searoom_sim::env::observation::{
    OWN_FEATURE_MEANINGS, OWN_FEATURE_NAMES, OWN_FEATURE_SCALES, SLOT_FEATURE_MEANINGS,
    SLOT_FEATURE_NAMES, SLOT_FEATURE_SCALES,
};
use searoom_sim::{
    Action, ActionKind, DISCRETE_ACTIONS, Encounter, Env, EnvConfig, EnvState, FAMILIES,
    FamilyParams, REWARD_TERMS, RewardTerms, RuleViolations, SHIELD_MODES, ScenarioSource, Shield,
    ShieldConfig, StepOutcome, Vec2, generate_by_name, next_episode_seed,
};

use crate::config::{from_py, to_py};
use crate::convert::{IntArg, describe};
use crate::error::{Error, Result, guard};

/// A scenario source from Python: a family name, JSON text or a file path (a str), or a
/// scenario document (a dict); `params` generate a family's scenarios.
pub(crate) fn scenario_source(
    scenario: &Bound<'_, PyAny>,
    params: &FamilyParams,
) -> Result<ScenarioSource> {
    if let Ok(text) = scenario.cast::<PyString>() {
        return Ok(ScenarioSource::parse(&text.to_cow()?, params)?);
    }
    if scenario.is_none() {
        return Err(Error::argument(
            "scenario must be a family name, a scenario dict or a file path, got None",
        ));
    }
    // The sim reads a scenario document from its text (and checks it there).
    let document = crate::config::to_value("scenario", scenario)?.to_string();
    Ok(ScenarioSource::parse(&document, params)?)
}

/// The environment core with the VO safety shield (mode `off`: unshielded). Configuration is
/// given as dicts (or None): `config` an EnvConfig, `shield` a ShieldConfig, `params` the
/// FamilyParams used when a family name is reset; unknown keys and out-of-range values raise
/// InvalidArgumentError naming the field (its `path`).
#[pyclass(name = "Env", module = "searoom._native")]
pub(crate) struct PyEnv {
    env: Env<Shield>,
    params: FamilyParams,
    state: EnvState,
    /// Seed of the last episode started, which a reset naming no seed continues.
    last_seed: Option<u64>,
    /// The scenario source, read once.
    source: Option<ScenarioSource>,
}

#[pymethods]
impl PyEnv {
    #[new]
    #[pyo3(signature = (config = None, shield = None, params = None))]
    fn new(
        config: Option<&Bound<'_, PyAny>>,
        shield: Option<&Bound<'_, PyAny>>,
        params: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self> {
        guard(|| {
            let config: EnvConfig = from_py("config", config)?;
            let shield: ShieldConfig = from_py("shield", shield)?;
            let params: FamilyParams = from_py("params", params)?;
            params.validate()?;
            let shield = Shield::new(shield)?;
            Ok(Self {
                env: Env::new(config, shield)?,
                params,
                state: EnvState::default(),
                last_seed: None,
                source: None,
            })
        })
    }

    /// Reads `scenario` (a family name, a scenario dict or JSON text, or a file path) now,
    /// once: later resets without a scenario use what was read, as a batch does.
    fn set_scenario(&mut self, scenario: &Bound<'_, PyAny>) -> Result<()> {
        guard(|| {
            self.source = Some(scenario_source(scenario, &self.params)?);
            Ok(())
        })
    }

    /// Starts an episode with `seed` (fixing the generated scenario, disturbance and sensor
    /// noise; `None` continues the seed chain of the last episode, `next_episode_seed`);
    /// returns the first observation as a new float32 array. `scenario` (read once, as
    /// `set_scenario` does) replaces the scenario for this and later episodes once the
    /// episode has started; `None` keeps the present one.
    #[pyo3(signature = (scenario = None, seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        scenario: Option<&Bound<'py, PyAny>>,
        seed: Option<IntArg>,
    ) -> Result<Bound<'py, PyArray1<f32>>> {
        guard(|| {
            let seed = seed.map(|s| s.seed("seed")).transpose()?;
            let seed = match (seed, self.last_seed) {
                (Some(s), _) => s,
                (None, Some(last)) => next_episode_seed(last),
                (None, None) => {
                    return Err(Error::argument(
                        "the first reset needs a seed (later ones continue its chain)",
                    ));
                }
            };
            let given = scenario
                .map(|s| scenario_source(s, &self.params))
                .transpose()?;
            let source = given.as_ref().or(self.source.as_ref()).ok_or_else(|| {
                Error::argument("no scenario: give one to the first reset or to set_scenario")
            })?;
            let scenario = source.scenario(seed)?;
            let mut obs = vec![0.0f32; self.env.observation_len()];
            self.env.reset(&scenario, seed, &mut obs)?;
            self.last_seed = Some(seed);
            // Kept only once it has built a world, so that a bad one does not stick.
            if let Some(given) = given {
                self.source = Some(given);
            }
            Ok(obs.into_pyarray(py))
        })
    }

    /// Seed of the last episode started (None before the first reset).
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.last_seed
    }

    /// Advances one decision interval. `action`: a float32 or float64 array of shape (2,) in
    /// [-1, 1] (continuous) or an int index of `discrete_action_names()` (discrete). Returns
    /// (obs, reward, terminated, truncated, info).
    #[allow(clippy::type_complexity)] // the Gymnasium step tuple
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> Result<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        guard(|| {
            let action = extract_action(action, self.env.config().action)?;
            let mut obs = vec![0.0f32; self.env.observation_len()];
            let out = self.env.step(action, &mut obs)?;
            let info = info_dict(py, &out)?;
            Ok((
                obs.into_pyarray(py),
                out.reward,
                out.terminated,
                out.truncated,
                info,
            ))
        })
    }

    /// The true state of every ship (own ship first) and obstacle, as a dict of numpy arrays.
    fn state<'py>(&mut self, py: Python<'py>) -> Result<Bound<'py, PyDict>> {
        guard(|| {
            self.env.state_into(&mut self.state)?;
            state_dict(py, &self.state, &self.env)
        })
    }

    /// Length of the observation.
    #[getter]
    fn observation_len(&self) -> Result<usize> {
        guard(|| Ok(self.env.observation_len()))
    }

    /// Whether actions are discrete.
    #[getter]
    fn discrete(&self) -> Result<bool> {
        guard(|| Ok(self.env.config().action == ActionKind::Discrete))
    }

    /// Whether the episode has ended (or none has begun).
    #[getter]
    fn is_over(&self) -> Result<bool> {
        guard(|| Ok(self.env.is_over()))
    }

    /// The sensing range of the present episode (m).
    #[getter]
    fn sensing_range(&self) -> Result<f64> {
        guard(|| Ok(self.env.sensing_range()))
    }

    /// Names of every observation feature, in order.
    fn feature_names(&self) -> Result<Vec<String>> {
        guard(|| Ok(searoom_sim::feature_names(self.env.config().k_obstacles)))
    }

    fn __repr__(&self) -> Result<String> {
        guard(|| {
            let c = self.env.config();
            Ok(format!(
                "Env(k_obstacles={}, action={:?}, shield={:?})",
                c.k_obstacles,
                c.action,
                self.env.filter().config().mode
            ))
        })
    }
}

/// An [`EnvState`] as a dict of numpy arrays (keys documented in `searoom.env`).
/// `env`'s goal is added as `goal` (x, y) and `goal_radius`.
pub(crate) fn state_dict<'py>(
    py: Python<'py>,
    s: &EnvState,
    env: &Env<Shield>,
) -> Result<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "time"), s.time)?;
    macro_rules! put {
        ($($key:literal => $field:ident),* $(,)?) => {
            $(d.set_item(intern!(py, $key), s.$field.clone().into_pyarray(py))?;)*
        };
    }
    put!(
        "ids" => ship_id,
        "roles" => ship_role,
        "encounters" => ship_encounter,
        "x" => x,
        "y" => y,
        "headings" => heading,
        "speeds" => speed,
        "yaw_rates" => yaw_rate,
        "vx" => vx,
        "vy" => vy,
        "lengths" => length,
        "beams" => beam,
        "collision_radii" => radius,
        "disc_obstacles" => disc_obstacle,
        "disc_x" => disc_x,
        "disc_y" => disc_y,
        "disc_radii" => disc_radius,
        "polygon_obstacles" => polygon_obstacle,
        "polygon_starts" => polygon_start,
        "polygon_x" => polygon_x,
        "polygon_y" => polygon_y,
    );
    if let Some(world) = env.world() {
        let (goal, radius) = world.goal();
        d.set_item(intern!(py, "goal"), (goal.x, goal.y))?;
        d.set_item(intern!(py, "goal_radius"), radius)?;
    }
    Ok(d)
}

impl PyEnv {
    /// The environment core, for the renderer (read only).
    pub(crate) fn core(&self) -> &Env<Shield> {
        &self.env
    }
}

/// A continuous action from a float array of shape (2,), or a discrete one from an int (a
/// Python int, a numpy integer or a 0-d integer array); anything else is rejected.
pub(crate) fn extract_action(obj: &Bound<'_, PyAny>, kind: ActionKind) -> Result<Action> {
    match kind {
        ActionKind::Continuous => {
            let arr = obj.cast::<PyUntypedArray>().map_err(|_| {
                Error::argument(format!(
                    "a continuous action must be a numpy array of shape (2,) and dtype float32 \
                     or float64, got {}",
                    describe(obj)
                ))
            })?;
            if arr.shape() != [2] {
                return Err(Error::argument(format!(
                    "a continuous action must have shape (2,), got {}",
                    describe(obj)
                )));
            }
            let py = obj.py();
            let dt = arr.dtype();
            let a = if dt.is_equiv_to(&numpy::dtype::<f64>(py)) {
                let a = obj.cast::<PyArray1<f64>>().map_err(Error::from_cast)?;
                let a = a.readonly();
                let a = a.as_array();
                [a[0], a[1]]
            } else if dt.is_equiv_to(&numpy::dtype::<f32>(py)) {
                let a = obj.cast::<PyArray1<f32>>().map_err(Error::from_cast)?;
                let a = a.readonly();
                let a = a.as_array();
                [f64::from(a[0]), f64::from(a[1])]
            } else {
                return Err(Error::argument(format!(
                    "a continuous action must have dtype float32 or float64, got {}",
                    describe(obj)
                )));
            };
            Ok(Action::Continuous(a))
        }
        ActionKind::Discrete => {
            let bad = || {
                // The value itself for an integer out of range (str() is exact for any int).
                let value = match obj.str() {
                    Ok(s) if obj.is_instance_of::<PyInt>() || is_integer_scalar(obj) => {
                        format!("{s} (")
                    }
                    _ => String::new(),
                };
                let close = if value.is_empty() { "" } else { ")" };
                Error::argument(format!(
                    "a discrete action must be an int in 0..{}, got {value}{}{close}",
                    DISCRETE_ACTIONS.len(),
                    describe(obj)
                ))
            };
            if obj.is_instance_of::<PyBool>() {
                return Err(bad());
            }
            let value: i64 = if obj.is_instance_of::<PyInt>() {
                obj.extract().map_err(|_| bad())?
            } else if let Ok(arr) = obj.cast::<PyUntypedArray>() {
                // numpy integer scalars are not arrays; a 0-d integer array is accepted too.
                if arr.ndim() != 0 || !b"iu".contains(&arr.dtype().kind()) {
                    return Err(bad());
                }
                obj.call_method0("item")?.extract().map_err(|_| bad())?
            } else {
                let np_integer = obj
                    .py()
                    .import(pyo3::intern!(obj.py(), "numpy"))?
                    .getattr(pyo3::intern!(obj.py(), "integer"))?;
                if !obj.is_instance(&np_integer)? {
                    return Err(bad());
                }
                obj.extract().map_err(|_| bad())?
            };
            let index = usize::try_from(value).map_err(|_| bad())?;
            if index >= DISCRETE_ACTIONS.len() {
                return Err(bad());
            }
            Ok(Action::Discrete(index))
        }
    }
}

/// Whether `obj` is a numpy integer scalar or a 0-d integer array.
fn is_integer_scalar(obj: &Bound<'_, PyAny>) -> bool {
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        return arr.ndim() == 0 && b"iu".contains(&arr.dtype().kind());
    }
    let py = obj.py();
    py.import(pyo3::intern!(py, "numpy"))
        .and_then(|np| np.getattr(pyo3::intern!(py, "integer")))
        .and_then(|t| obj.is_instance(&t))
        .unwrap_or(false)
}

fn vec2<'py>(py: Python<'py>, v: Vec2) -> Bound<'py, PyArray1<f64>> {
    vec![v.x, v.y].into_pyarray(py)
}

pub(crate) fn terms_dict<'py>(py: Python<'py>, t: &RewardTerms) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, value) in term_keys(py).iter().zip(t.as_array()) {
        d.set_item(name, value)?;
    }
    Ok(d)
}

pub(crate) fn term_keys(py: Python<'_>) -> [&Bound<'_, pyo3::types::PyString>; RewardTerms::COUNT] {
    [
        intern!(py, "progress"),
        intern!(py, "goal"),
        intern!(py, "collision"),
        intern!(py, "near_miss"),
        intern!(py, "out_of_bounds"),
        intern!(py, "give_way_starboard"),
        intern!(py, "give_way_port"),
        intern!(py, "crossing_ahead"),
        intern!(py, "stand_on"),
        intern!(py, "shield"),
        intern!(py, "smoothness"),
        intern!(py, "encounter"),
    ]
}

/// The step's info dict (see `searoom.env` for its keys).
pub(crate) fn info_dict<'py>(py: Python<'py>, out: &StepOutcome) -> PyResult<Bound<'py, PyDict>> {
    let info = PyDict::new(py);
    info.set_item(intern!(py, "reward_terms"), terms_dict(py, &out.terms)?)?;
    info.set_item(
        intern!(py, "reward_terms_raw"),
        terms_dict(py, &out.raw_terms)?,
    )?;
    info.set_item(intern!(py, "cost"), out.cost)?;
    let v: &RuleViolations = &out.violations;
    let violations = PyDict::new(py);
    violations.set_item(intern!(py, "rule14"), v.rule14)?;
    violations.set_item(intern!(py, "rule15"), v.rule15)?;
    violations.set_item(intern!(py, "rule16"), v.rule16)?;
    violations.set_item(intern!(py, "rule17"), v.rule17)?;
    info.set_item(intern!(py, "violations"), violations)?;

    let f = &out.filter;
    let shield = PyDict::new(py);
    shield.set_item(intern!(py, "intervened"), f.intervened)?;
    shield.set_item(intern!(py, "commanded"), vec2(py, f.commanded))?;
    shield.set_item(intern!(py, "executed"), vec2(py, f.executed))?;
    shield.set_item(intern!(py, "correction"), f.correction)?;
    shield.set_item(intern!(py, "infeasible"), f.infeasible)?;
    shield.set_item(intern!(py, "rules_relaxed"), f.rules_relaxed)?;
    shield.set_item(intern!(py, "stand_on_held"), f.stand_on_held)?;
    shield.set_item(intern!(py, "min_ttc_before"), f.min_ttc_before)?;
    shield.set_item(intern!(py, "min_ttc_after"), f.min_ttc_after)?;
    shield.set_item(intern!(py, "max_inflation"), f.max_inflation)?;
    shield.set_item(intern!(py, "n_cones"), f.cones)?;
    shield.set_item(intern!(py, "n_rules"), f.rules)?;
    info.set_item(intern!(py, "shield"), shield)?;

    let e = &out.events;
    info.set_item(intern!(py, "collision"), e.collision)?;
    info.set_item(intern!(py, "collisions"), e.collisions)?;
    info.set_item(intern!(py, "near_miss"), e.near_miss)?;
    info.set_item(intern!(py, "near_misses"), e.near_misses)?;
    info.set_item(intern!(py, "goal_reached"), e.goal_reached)?;
    info.set_item(intern!(py, "out_of_bounds"), e.out_of_bounds)?;
    info.set_item(intern!(py, "time_limit"), e.time_limit)?;
    info.set_item(intern!(py, "goal_distance"), e.goal_distance)?;
    info.set_item(intern!(py, "step"), e.step)?;
    info.set_item(intern!(py, "time"), e.time)?;
    info.set_item(intern!(py, "min_clearance"), e.min_clearance)?;
    info.set_item(intern!(py, "min_dcpa"), e.min_dcpa)?;
    Ok(info)
}

/// Names of the discrete manoeuvres, by action index.
#[pyfunction]
pub(crate) fn discrete_action_names() -> Result<Vec<&'static str>> {
    guard(|| Ok(DISCRETE_ACTIONS.iter().map(|m| m.name).collect()))
}

/// The scenario family names.
#[pyfunction]
pub(crate) fn family_names() -> Result<Vec<&'static str>> {
    guard(|| Ok(FAMILIES.to_vec()))
}

/// Reward term names, in the order the reward sums them.
#[pyfunction]
pub(crate) fn reward_term_names() -> Result<Vec<&'static str>> {
    guard(|| Ok(REWARD_TERMS.iter().map(|t| t.name).collect()))
}

/// The default reward weights, by term name.
#[pyfunction]
pub(crate) fn default_reward_weights(py: Python<'_>) -> Result<Bound<'_, PyDict>> {
    guard(|| {
        let d = PyDict::new(py);
        for t in REWARD_TERMS {
            d.set_item(t.name, t.default_weight)?;
        }
        Ok(d)
    })
}

/// The reward terms, in the order the reward sums them: (name, definition, default weight).
#[pyfunction]
pub(crate) fn reward_term_table() -> Result<Vec<(&'static str, &'static str, f64)>> {
    guard(|| {
        Ok(REWARD_TERMS
            .iter()
            .map(|t| (t.name, t.definition, t.default_weight))
            .collect())
    })
}

/// The shield modes an environment accepts (`shield=`), `off` included.
#[pyfunction]
pub(crate) fn shield_mode_names() -> Result<Vec<&'static str>> {
    guard(|| Ok(SHIELD_MODES.iter().map(|(name, _)| *name).collect()))
}

/// The observation feature tables: (own, slot), each a list of (name, meaning, scale).
#[pyfunction]
#[allow(clippy::type_complexity)] // two lists of rows
pub(crate) fn feature_table(py: Python<'_>) -> Result<(Bound<'_, PyList>, Bound<'_, PyList>)> {
    guard(|| feature_rows(py))
}

fn feature_rows(py: Python<'_>) -> Result<(Bound<'_, PyList>, Bound<'_, PyList>)> {
    let own = PyList::empty(py);
    for i in 0..OWN_FEATURE_NAMES.len() {
        own.append((
            OWN_FEATURE_NAMES[i],
            OWN_FEATURE_MEANINGS[i],
            OWN_FEATURE_SCALES[i],
        ))?;
    }
    let slot = PyList::empty(py);
    for i in 0..SLOT_FEATURE_NAMES.len() {
        slot.append((
            SLOT_FEATURE_NAMES[i],
            SLOT_FEATURE_MEANINGS[i],
            SLOT_FEATURE_SCALES[i],
        ))?;
    }
    Ok((own, slot))
}

/// Names of the codes of `state()["roles"]`, by code.
#[pyfunction]
pub(crate) fn ship_role_names() -> Result<Vec<&'static str>> {
    guard(|| Ok(searoom_sim::env::SHIP_ROLE_NAMES.to_vec()))
}

/// Names of the codes of `state()["encounters"]`, by code.
#[pyfunction]
pub(crate) fn encounter_names() -> Result<Vec<&'static str>> {
    guard(|| Ok(Encounter::ALL.iter().map(|e| e.name()).collect()))
}

/// The scenario a family generates for `seed` (with generator `params`, a dict), as a dict
/// (lists and floats as `json.loads` gives them) to edit and pass back.
#[pyfunction]
#[pyo3(signature = (family, seed, params = None))]
pub(crate) fn generate_scenario<'py>(
    py: Python<'py>,
    family: &str,
    seed: IntArg,
    params: Option<&Bound<'py, PyAny>>,
) -> Result<Bound<'py, PyAny>> {
    guard(|| {
        let seed = seed.seed("seed")?;
        let params: FamilyParams = from_py("params", params)?;
        params.validate()?;
        to_py(py, &generate_by_name(family, seed, &params)?)
    })
}
