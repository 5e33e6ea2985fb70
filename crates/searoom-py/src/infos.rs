//! The step results of a batch as Python objects, in two phases: with the GIL, while the
//! batch's worker threads are already stepping, a step takes a set of arrays from the batch's
//! output caches (a cached one that no one else holds, or a new one, see `reuse.rs`) and
//! copies the infos'
//! dict templates; once the step is done, `fill` copies the batch's columns into the arrays.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyString};
use searoom_sim::{Batch, CountColumn, FlagColumn, FloatColumn, OutcomeColumns, RewardTerms};

use crate::error::Result;
use crate::reuse::{ReusableOutputs, Taken};

/// The arrays of a step tuple, kept by a batch's [`OutputCache`](crate::reuse::OutputCache):
/// observations `(N, obs_len)`, rewards, terminated, truncated.
pub(crate) struct StepSet {
    obs: Py<PyArray2<f32>>,
    rewards: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
}

impl StepSet {
    /// Zeroed arrays for `n` environments of `obs_len` observation values.
    pub(crate) fn make(py: Python<'_>, n: usize, obs_len: usize) -> Self {
        Self {
            obs: PyArray2::zeros(py, [n, obs_len], false).unbind(),
            rewards: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::zeros(py, n, false).unbind(),
            truncated: PyArray1::zeros(py, n, false).unbind(),
        }
    }

    /// The arrays, to be filled by this step.
    pub(crate) fn hand_out<'py>(&self, py: Python<'py>) -> StepArrays<'py> {
        StepArrays {
            obs: self.obs.bind(py).clone(),
            rewards: self.rewards.bind(py).clone(),
            terminated: self.terminated.bind(py).clone(),
            truncated: self.truncated.bind(py).clone(),
        }
    }
}

impl ReusableOutputs for StepSet {
    fn objects(&self, py: Python<'_>) -> Vec<Py<PyAny>> {
        vec![
            self.obs.clone_ref(py).into_any(),
            self.rewards.clone_ref(py).into_any(),
            self.terminated.clone_ref(py).into_any(),
            self.truncated.clone_ref(py).into_any(),
        ]
    }
}

/// A step tuple's arrays, handed out by a [`StepSet`].
pub(crate) struct StepArrays<'py> {
    obs: Bound<'py, PyArray2<f32>>,
    rewards: Bound<'py, PyArray1<f64>>,
    terminated: Bound<'py, PyArray1<bool>>,
    truncated: Bound<'py, PyArray1<bool>>,
}

/// The step tuple's arrays, as Python receives them.
pub(crate) type StepTuple<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// Step arrays with an `(N, obs_len)` observations' array.
pub(crate) trait ObsArray<'py> {
    fn obs(&self) -> &Bound<'py, PyArray2<f32>>;
}

impl<'py> ObsArray<'py> for StepArrays<'py> {
    fn obs(&self) -> &Bound<'py, PyArray2<f32>> {
        &self.obs
    }
}

impl<'py> ObsArray<'py> for Sb3Arrays<'py> {
    fn obs(&self) -> &Bound<'py, PyArray2<f32>> {
        &self.obs
    }
}

impl<'py> StepArrays<'py> {
    /// Copies the batch's last step (but the observations, written already) into the arrays.
    pub(crate) fn fill(self, batch: &Batch) -> Result<StepTuple<'py>> {
        let cols = batch.columns();
        for (a, c) in [
            (&self.terminated, FlagColumn::Terminated),
            (&self.truncated, FlagColumn::Truncated),
        ] {
            a.readwrite().as_slice_mut()?.copy_from_slice(cols.flag(c));
        }
        self.rewards
            .readwrite()
            .as_slice_mut()?
            .copy_from_slice(cols.float(FloatColumn::Reward));
        Ok((self.obs, self.rewards, self.terminated, self.truncated))
    }
}

/// The arrays of stable-baselines3's step, kept by a batch's
/// [`OutputCache`](crate::reuse::OutputCache): observations, float32 rewards, dones (the info
/// list is new every step).
pub(crate) struct Sb3Set {
    obs: Py<PyArray2<f32>>,
    rewards: Py<PyArray1<f32>>,
    dones: Py<PyArray1<bool>>,
}

impl Sb3Set {
    /// Zeroed arrays for `n` environments of `obs_len` observation values.
    pub(crate) fn make(py: Python<'_>, n: usize, obs_len: usize) -> Self {
        Self {
            obs: PyArray2::zeros(py, [n, obs_len], false).unbind(),
            rewards: PyArray1::zeros(py, n, false).unbind(),
            dones: PyArray1::zeros(py, n, false).unbind(),
        }
    }

    /// The arrays, to be filled by this step.
    pub(crate) fn hand_out<'py>(&self, py: Python<'py>) -> Sb3Arrays<'py> {
        Sb3Arrays {
            obs: self.obs.bind(py).clone(),
            rewards: self.rewards.bind(py).clone(),
            dones: self.dones.bind(py).clone(),
        }
    }
}

impl ReusableOutputs for Sb3Set {
    fn objects(&self, py: Python<'_>) -> Vec<Py<PyAny>> {
        vec![
            self.obs.clone_ref(py).into_any(),
            self.rewards.clone_ref(py).into_any(),
            self.dones.clone_ref(py).into_any(),
        ]
    }
}

/// stable-baselines3's step arrays, handed out by an [`Sb3Set`].
pub(crate) struct Sb3Arrays<'py> {
    obs: Bound<'py, PyArray2<f32>>,
    rewards: Bound<'py, PyArray1<f32>>,
    dones: Bound<'py, PyArray1<bool>>,
}

/// stable-baselines3's step tuple, as Python receives it.
pub(crate) type Sb3Tuple<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyList>,
);

impl<'py> Sb3Arrays<'py> {
    /// Copies the batch's last step in (but the observations, written already): rewards as
    /// float32, `dones` terminated or truncated, and into `infos` (N empty dicts) the ended
    /// environments' infos (`fill_sb3`).
    pub(crate) fn fill(self, batch: &Batch, infos: Bound<'py, PyList>) -> Result<Sb3Tuple<'py>> {
        let cols = batch.columns();
        let mut rewards = self.rewards.readwrite();
        let reward = cols.float(FloatColumn::Reward);
        for (r, &x) in rewards.as_slice_mut()?.iter_mut().zip(reward) {
            *r = x as f32;
        }
        let (term, trunc) = (
            cols.flag(FlagColumn::Terminated),
            cols.flag(FlagColumn::Truncated),
        );
        let mut dones = self.dones.readwrite();
        for ((done, &a), &b) in dones.as_slice_mut()?.iter_mut().zip(term).zip(trunc) {
            *done = a || b;
        }
        drop((rewards, dones));
        fill_sb3(&infos, batch)?;
        Ok((self.obs, self.rewards, self.dones, infos))
    }
}

/// Interned keys: the reward term names and their `_name` masks.
type TermKeys = (Vec<Py<PyString>>, Vec<Py<PyString>>);

/// The reward term names and their `_name` mask keys, interned once.
fn term_keys(py: Python<'_>) -> &'static TermKeys {
    static KEYS: PyOnceLock<TermKeys> = PyOnceLock::new();
    KEYS.get_or_init(py, || {
        let names = RewardTerms::NAMES
            .iter()
            .map(|n| PyString::intern(py, n).unbind());
        let masks = RewardTerms::NAMES
            .iter()
            .map(|n| PyString::intern(py, &format!("_{n}")).unbind());
        (names.collect(), masks.collect())
    })
}

/// The single environment's info keys batched over N environments (Gymnasium's vector
/// layout: a dict of arrays, each key with a `_key` mask; nested dicts likewise), kept by a
/// batch's [`OutputCache`](crate::reuse::OutputCache). The arrays of one dtype are rows of one
/// block, so that filling them is a few copies; the masks of one info are one read-only view of `mask_owner`. The dicts are
/// templates: each step hands out copies of them (a caller may add keys to its infos).
pub(crate) struct GymInfoSet {
    template: Py<PyDict>,
    /// The nested dicts' keys in `template` and their templates.
    nested: Vec<(Py<PyString>, Py<PyDict>)>,
    /// The masks: a read-only view of `mask_owner`, which the fill writes.
    mask: Py<PyAny>,
    mask_owner: Py<PyArray1<bool>>,
    /// Every float column (`FloatColumn::COUNT x N`), flags and counts likewise.
    floats: Py<PyArray1<f64>>,
    flags: Py<PyArray1<bool>>,
    counts: Py<PyArray1<i64>>,
    /// The shield's commanded and executed velocities, `(N, 2)`.
    commanded: Py<PyArray2<f64>>,
    executed: Py<PyArray2<f64>>,
}

impl GymInfoSet {
    /// Every array and dict of an info over `n` environments, zeroed.
    pub(crate) fn make(py: Python<'_>, n: usize) -> Result<Self> {
        let mask_owner = PyArray1::<bool>::zeros(py, n, false);
        let mask = mask_owner.call_method0(intern!(py, "view"))?;
        let read_only = PyDict::new(py);
        read_only.set_item(intern!(py, "write"), false)?;
        mask.call_method(intern!(py, "setflags"), (), Some(&read_only))?;
        let blocks = (
            PyArray1::<f64>::zeros(py, FloatColumn::COUNT * n, false),
            PyArray1::<bool>::zeros(py, FlagColumn::COUNT * n, false),
            PyArray1::<i64>::zeros(py, CountColumn::COUNT * n, false),
        );
        let commanded = PyArray2::<f64>::zeros(py, [n, 2], false);
        let executed = PyArray2::<f64>::zeros(py, [n, 2], false);
        let floats = blocks.0.reshape([FloatColumn::COUNT, n])?;
        let flags = blocks.1.reshape([FlagColumn::COUNT, n])?;
        let counts = blocks.2.reshape([CountColumn::COUNT, n])?;
        let f = |c: FloatColumn| floats.get_item(c.index());
        let b = |c: FlagColumn| flags.get_item(c as usize);
        let i = |c: CountColumn| counts.get_item(c as usize);
        let d = PyDict::new(py);
        let m = &mask;
        // Each key with its `_key` mask (both interned: the key set is fixed).
        macro_rules! put {
            ($dict:expr, $key:literal, $value:expr) => {{
                $dict.set_item(intern!(py, $key), $value)?;
                $dict.set_item(intern!(py, concat!("_", $key)), m)?;
            }};
        }
        let mut nested = Vec::new();
        let (names, masks) = term_keys(py);
        for (key, mask_key, column) in [
            (
                intern!(py, "reward_terms"),
                intern!(py, "_reward_terms"),
                FloatColumn::Term as fn(usize) -> FloatColumn,
            ),
            (
                intern!(py, "reward_terms_raw"),
                intern!(py, "_reward_terms_raw"),
                FloatColumn::RawTerm,
            ),
        ] {
            let sub = PyDict::new(py);
            for (k, (name, mask_name)) in names.iter().zip(masks).enumerate() {
                sub.set_item(name.bind(py), f(column(k))?)?;
                sub.set_item(mask_name.bind(py), m)?;
            }
            d.set_item(key, &sub)?;
            d.set_item(mask_key, m)?;
            nested.push((key.clone().unbind(), sub));
        }
        put!(d, "cost", f(FloatColumn::Cost)?);
        let violations = PyDict::new(py);
        put!(violations, "rule14", b(FlagColumn::Rule14)?);
        put!(violations, "rule15", b(FlagColumn::Rule15)?);
        put!(violations, "rule16", b(FlagColumn::Rule16)?);
        put!(violations, "rule17", b(FlagColumn::Rule17)?);
        put!(d, "violations", &violations);
        nested.push((intern!(py, "violations").clone().unbind(), violations));

        let shield = PyDict::new(py);
        put!(shield, "intervened", b(FlagColumn::Intervened)?);
        put!(shield, "commanded", &commanded);
        put!(shield, "executed", &executed);
        put!(shield, "correction", f(FloatColumn::Correction)?);
        put!(shield, "infeasible", b(FlagColumn::Infeasible)?);
        put!(shield, "rules_relaxed", b(FlagColumn::RulesRelaxed)?);
        put!(shield, "stand_on_held", b(FlagColumn::StandOnHeld)?);
        put!(shield, "min_ttc_before", f(FloatColumn::MinTtcBefore)?);
        put!(shield, "min_ttc_after", f(FloatColumn::MinTtcAfter)?);
        put!(shield, "max_inflation", f(FloatColumn::MaxInflation)?);
        put!(shield, "n_cones", i(CountColumn::Cones)?);
        put!(shield, "n_rules", i(CountColumn::Rules)?);
        put!(d, "shield", &shield);
        nested.push((intern!(py, "shield").clone().unbind(), shield));

        put!(d, "collision", b(FlagColumn::Collision)?);
        put!(d, "collisions", i(CountColumn::Collisions)?);
        put!(d, "near_miss", b(FlagColumn::NearMiss)?);
        put!(d, "near_misses", i(CountColumn::NearMisses)?);
        put!(d, "goal_reached", b(FlagColumn::GoalReached)?);
        put!(d, "out_of_bounds", b(FlagColumn::OutOfBounds)?);
        put!(d, "time_limit", b(FlagColumn::TimeLimit)?);
        put!(d, "goal_distance", f(FloatColumn::GoalDistance)?);
        put!(d, "step", i(CountColumn::Step)?);
        put!(d, "time", f(FloatColumn::Time)?);
        put!(d, "min_clearance", f(FloatColumn::MinClearance)?);
        put!(d, "min_dcpa", f(FloatColumn::MinDcpa)?);
        let nested = nested
            .into_iter()
            .map(|(key, sub)| (key, sub.unbind()))
            .collect();
        Ok(Self {
            template: d.unbind(),
            nested,
            mask: mask.unbind(),
            mask_owner: mask_owner.unbind(),
            floats: blocks.0.unbind(),
            flags: blocks.1.unbind(),
            counts: blocks.2.unbind(),
            commanded: commanded.unbind(),
            executed: executed.unbind(),
        })
    }

    /// This step's dicts and the arrays to fill: copies of a cached set's templates, a
    /// fresh set's own dicts.
    pub(crate) fn hand_out<'py>(taken: Taken<'_, Self>, py: Python<'py>) -> Result<GymInfo<'py>> {
        let set = taken.get();
        let dict = if matches!(taken, Taken::Cached(_)) {
            let dict = set.template.bind(py).copy()?;
            for (key, sub) in &set.nested {
                dict.set_item(key.bind(py), sub.bind(py).copy()?)?;
            }
            dict
        } else {
            set.template.bind(py).clone()
        };
        Ok(GymInfo {
            dict,
            mask: set.mask_owner.bind(py).clone(),
            floats: set.floats.bind(py).clone(),
            flags: set.flags.bind(py).clone(),
            counts: set.counts.bind(py).clone(),
            commanded: set.commanded.bind(py).clone(),
            executed: set.executed.bind(py).clone(),
        })
    }
}

impl ReusableOutputs for GymInfoSet {
    /// The arrays the dicts hold, each once (the mask is under every `_key`), and the blocks
    /// and mask they are views of (a caller reaches those through `.base`).
    fn objects(&self, py: Python<'_>) -> Vec<Py<PyAny>> {
        let mut all: Vec<Py<PyAny>> = vec![
            self.mask_owner.clone_ref(py).into_any(),
            self.floats.clone_ref(py).into_any(),
            self.flags.clone_ref(py).into_any(),
            self.counts.clone_ref(py).into_any(),
        ];
        let mask = self.mask.bind(py);
        all.push(mask.clone().into_any().unbind());
        let template = self.template.bind(py);
        let dicts = std::iter::once(template).chain(self.nested.iter().map(|(_, d)| d.bind(py)));
        for dict in dicts {
            for v in dict.values() {
                if !v.is(mask) && !v.is_instance_of::<PyDict>() {
                    all.push(v.unbind());
                }
            }
        }
        all
    }
}

/// One step's info: its dicts and the arrays they hold, to be filled.
pub(crate) struct GymInfo<'py> {
    dict: Bound<'py, PyDict>,
    mask: Bound<'py, PyArray1<bool>>,
    floats: Bound<'py, PyArray1<f64>>,
    flags: Bound<'py, PyArray1<bool>>,
    counts: Bound<'py, PyArray1<i64>>,
    commanded: Bound<'py, PyArray2<f64>>,
    executed: Bound<'py, PyArray2<f64>>,
}

impl<'py> GymInfo<'py> {
    /// Copies the columns into the arrays: rows where `mask` holds, zeros elsewhere (`exact`:
    /// the columns are zero there already). Returns the dict, empty when the mask is (as a
    /// single environment that did not step has no info).
    pub(crate) fn fill(
        self,
        cols: &OutcomeColumns,
        mask: &[bool],
        exact: bool,
    ) -> Result<Bound<'py, PyDict>> {
        let py = self.dict.py();
        if !mask.iter().any(|&m| m) {
            return Ok(PyDict::new(py));
        }
        self.mask.readwrite().as_slice_mut()?.copy_from_slice(mask);
        fill_rows(&self.floats, cols.float_block(), mask, exact)?;
        fill_rows(&self.flags, cols.flag_block(), mask, exact)?;
        fill_rows(&self.counts, cols.count_block(), mask, exact)?;
        for (a, pairs) in [
            (&self.commanded, cols.commanded()),
            (&self.executed, cols.executed()),
        ] {
            let mut rw = a.readwrite();
            let dst = rw.as_slice_mut()?;
            if exact {
                dst.copy_from_slice(pairs.as_flattened());
            } else {
                for ((d, x), &m) in dst.chunks_exact_mut(2).zip(pairs).zip(mask) {
                    d.copy_from_slice(if m { x } else { &[0.0; 2] });
                }
            }
        }
        Ok(self.dict)
    }
}

/// Copies a block of columns (`k x N`) into `out`; each column zero outside `mask` unless
/// `exact` (then the columns are so already).
fn fill_rows<T: numpy::Element + Copy + Default>(
    out: &Bound<'_, PyArray1<T>>,
    block: &[T],
    mask: &[bool],
    exact: bool,
) -> Result<()> {
    let mut rw = out.readwrite();
    let dst = rw.as_slice_mut()?;
    if exact {
        dst.copy_from_slice(block);
    } else {
        for (d_col, col) in dst
            .chunks_exact_mut(mask.len())
            .zip(block.chunks_exact(mask.len()))
        {
            for ((d, &x), &m) in d_col.iter_mut().zip(col).zip(mask) {
                *d = if m { x } else { T::default() };
            }
        }
    }
    Ok(())
}

/// The last step's `(infos, final_info)` from a prepared `infos`: `final_info` the same keys
/// over the environments that ended in a same-step autoreset (None when none did). Rows
/// outside a mask are zero.
pub(crate) fn gym_infos<'py>(
    py: Python<'py>,
    batch: &Batch,
    infos: GymInfo<'py>,
    mask: &mut Vec<bool>,
) -> Result<(Bound<'py, PyDict>, Option<Bound<'py, PyDict>>)> {
    let cols = batch.columns();
    let same_step = batch.autoreset() == searoom_sim::Autoreset::SameStep;
    let same_step_ends = same_step && batch.ended().iter().any(|&e| e);
    // `infos` covers the environments that stepped and whose episode goes on (all that
    // stepped, except those that ended under same-step autoreset: they are in `final_info`).
    mask.clear();
    mask.extend(
        batch
            .outcomes()
            .iter()
            .zip(batch.ended())
            .map(|(o, &e)| o.is_some() && !(same_step && e)),
    );
    // Rows of environments that did not step are zero in the columns already; those that
    // ended in a same-step autoreset are not, and leave the infos' mask.
    let infos = infos.fill(cols, mask, !same_step_ends)?;
    let final_info = if same_step_ends {
        mask.clear();
        mask.extend_from_slice(batch.ended());
        let n = batch.num_envs();
        let set = Taken::Fresh(GymInfoSet::make(py, n)?);
        Some(GymInfoSet::hand_out(set, py)?.fill(cols, mask, false)?)
    } else {
        None
    };
    Ok((infos, final_info))
}

/// stable-baselines3's info list over N environments: N empty dicts, made while the worker
/// threads step; `fill_sb3` adds the keys of the environments that ended.
pub(crate) fn prepare_sb3(py: Python<'_>, n: usize) -> Result<Bound<'_, PyList>> {
    Ok(PyList::new(py, (0..n).map(|_| PyDict::new(py)))?)
}

/// Adds to the dict of each environment that ended in the last step `terminal_observation`
/// (its last observation, a new array), `TimeLimit.truncated` (truncated and not terminated)
/// and `is_success` (goal reached).
pub(crate) fn fill_sb3(list: &Bound<'_, PyList>, batch: &Batch) -> Result<()> {
    let py = list.py();
    let d = batch.observation_len();
    let fin = batch.final_obs();
    for (i, (o, &ended)) in batch.outcomes().iter().zip(batch.ended()).enumerate() {
        if let (true, Some(o)) = (ended, o) {
            let info = list.get_item(i)?;
            let last = PyArray1::from_slice(py, &fin[i * d..(i + 1) * d]);
            info.set_item(intern!(py, "terminal_observation"), last)?;
            info.set_item(
                intern!(py, "TimeLimit.truncated"),
                o.truncated && !o.terminated,
            )?;
            info.set_item(intern!(py, "is_success"), o.events.goal_reached)?;
        }
    }
    Ok(())
}
