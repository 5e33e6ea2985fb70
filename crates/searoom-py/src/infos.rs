//! The step results of a batch as Python objects, in two phases: `prepare` makes every array
//! and dict a step returns (zeroed, with the GIL, while the crew's helpers are already
//! stepping), `fill` copies the batch's columns into them once the step is done. Making some
//! fifty numpy arrays and their dicts costs as much as stepping a dozen environments; in the
//! first phase it overlaps the helpers' work instead of following it.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyString};
use searoom_sim::{Batch, CountColumn, FlagColumn, FloatColumn, OutcomeColumns, RewardTerms};

use crate::error::Result;

/// The arrays of a step tuple: observations `(N, obs_len)`, rewards, terminated, truncated.
pub(crate) struct StepArrays<'py> {
    obs: Bound<'py, PyArray1<f32>>,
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

impl<'py> StepArrays<'py> {
    /// Zeroed arrays for `n` environments whose observations hold `obs_values` values.
    pub(crate) fn prepare(py: Python<'py>, n: usize, obs_values: usize) -> Result<Self> {
        Ok(Self {
            obs: PyArray1::zeros(py, obs_values, false),
            rewards: PyArray1::zeros(py, n, false),
            terminated: PyArray1::zeros(py, n, false),
            truncated: PyArray1::zeros(py, n, false),
        })
    }

    /// Copies the batch's last step (observations from `obs`) into the arrays.
    pub(crate) fn fill(self, batch: &Batch, obs: &[f32]) -> Result<StepTuple<'py>> {
        let cols = batch.columns();
        self.obs.readwrite().as_slice_mut()?.copy_from_slice(obs);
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
        let n = batch.num_envs();
        Ok((
            self.obs.reshape([n, batch.observation_len()])?,
            self.rewards,
            self.terminated,
            self.truncated,
        ))
    }
}

/// The arrays of stable-baselines3's step: observations, float32 rewards, dones, infos.
pub(crate) struct Sb3Arrays<'py> {
    obs: Bound<'py, PyArray1<f32>>,
    rewards: Bound<'py, PyArray1<f32>>,
    dones: Bound<'py, PyArray1<bool>>,
    infos: Bound<'py, PyList>,
}

/// stable-baselines3's step tuple, as Python receives it.
pub(crate) type Sb3Tuple<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyList>,
);

impl<'py> Sb3Arrays<'py> {
    /// Zeroed arrays and N empty info dicts (`obs_values` as for [`StepArrays::prepare`]).
    pub(crate) fn prepare(py: Python<'py>, n: usize, obs_values: usize) -> Result<Self> {
        Ok(Self {
            obs: PyArray1::zeros(py, obs_values, false),
            rewards: PyArray1::zeros(py, n, false),
            dones: PyArray1::zeros(py, n, false),
            infos: prepare_sb3(py, n)?,
        })
    }

    /// Copies the batch's last step in: rewards as float32, `dones` terminated or truncated,
    /// the ended environments' infos (`fill_sb3`).
    pub(crate) fn fill(self, batch: &Batch, obs: &[f32]) -> Result<Sb3Tuple<'py>> {
        let cols = batch.columns();
        self.obs.readwrite().as_slice_mut()?.copy_from_slice(obs);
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
        fill_sb3(&self.infos, batch)?;
        let n = batch.num_envs();
        Ok((
            self.obs.reshape([n, batch.observation_len()])?,
            self.rewards,
            self.dones,
            self.infos,
        ))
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
/// layout: a dict of arrays, each key with a `_key` mask; nested dicts likewise). The arrays
/// of one dtype are rows of one block, so that `fill` is a few copies: views of a block cost a
/// third of new arrays, and a step fills five buffers instead of fifty. The masks of one info
/// are one array.
pub(crate) struct GymInfo<'py> {
    dict: Bound<'py, PyDict>,
    mask: Bound<'py, PyArray1<bool>>,
    /// Every float column (`FloatColumn::COUNT x N`), flags and counts likewise.
    floats: Bound<'py, PyArray1<f64>>,
    flags: Bound<'py, PyArray1<bool>>,
    counts: Bound<'py, PyArray1<i64>>,
    /// The shield's commanded and executed velocities, `(N, 2)`.
    commanded: Bound<'py, PyArray2<f64>>,
    executed: Bound<'py, PyArray2<f64>>,
}

impl<'py> GymInfo<'py> {
    /// Every array and dict of an info over `n` environments, zeroed.
    pub(crate) fn prepare(py: Python<'py>, n: usize) -> Result<Self> {
        let info = Self {
            dict: PyDict::new(py),
            mask: PyArray1::zeros(py, n, false),
            floats: PyArray1::zeros(py, FloatColumn::COUNT * n, false),
            flags: PyArray1::zeros(py, FlagColumn::COUNT * n, false),
            counts: PyArray1::zeros(py, CountColumn::COUNT * n, false),
            commanded: PyArray2::zeros(py, [n, 2], false),
            executed: PyArray2::zeros(py, [n, 2], false),
        };
        let floats = info.floats.reshape([FloatColumn::COUNT, n])?;
        let flags = info.flags.reshape([FlagColumn::COUNT, n])?;
        let counts = info.counts.reshape([CountColumn::COUNT, n])?;
        let f = |c: FloatColumn| floats.get_item(c.index());
        let b = |c: FlagColumn| flags.get_item(c as usize);
        let i = |c: CountColumn| counts.get_item(c as usize);
        let d = &info.dict;
        let m = &info.mask;
        // Each key with its `_key` mask (both interned: the key set is fixed).
        macro_rules! put {
            ($dict:expr, $key:literal, $value:expr) => {{
                $dict.set_item(intern!(py, $key), $value)?;
                $dict.set_item(intern!(py, concat!("_", $key)), m)?;
            }};
        }
        let (names, masks) = term_keys(py);
        for (raw, column) in [
            (false, FloatColumn::Term as fn(usize) -> FloatColumn),
            (true, FloatColumn::RawTerm),
        ] {
            let sub = PyDict::new(py);
            for (k, (name, mask_name)) in names.iter().zip(masks).enumerate() {
                sub.set_item(name.bind(py), f(column(k))?)?;
                sub.set_item(mask_name.bind(py), m)?;
            }
            if raw {
                put!(d, "reward_terms_raw", sub);
            } else {
                put!(d, "reward_terms", sub);
            }
        }
        put!(d, "cost", f(FloatColumn::Cost)?);
        let violations = PyDict::new(py);
        put!(violations, "rule14", b(FlagColumn::Rule14)?);
        put!(violations, "rule15", b(FlagColumn::Rule15)?);
        put!(violations, "rule16", b(FlagColumn::Rule16)?);
        put!(violations, "rule17", b(FlagColumn::Rule17)?);
        put!(d, "violations", violations);

        let shield = PyDict::new(py);
        put!(shield, "intervened", b(FlagColumn::Intervened)?);
        put!(shield, "commanded", &info.commanded);
        put!(shield, "executed", &info.executed);
        put!(shield, "correction", f(FloatColumn::Correction)?);
        put!(shield, "infeasible", b(FlagColumn::Infeasible)?);
        put!(shield, "rules_relaxed", b(FlagColumn::RulesRelaxed)?);
        put!(shield, "stand_on_held", b(FlagColumn::StandOnHeld)?);
        put!(shield, "min_ttc_before", f(FloatColumn::MinTtcBefore)?);
        put!(shield, "min_ttc_after", f(FloatColumn::MinTtcAfter)?);
        put!(shield, "n_cones", i(CountColumn::Cones)?);
        put!(shield, "n_rules", i(CountColumn::Rules)?);
        put!(d, "shield", shield);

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
        Ok(info)
    }

    /// Copies the columns into the arrays: rows where `mask` holds, zeros elsewhere (`exact`:
    /// the columns are zero there already). Returns the dict, empty when the mask is (as a
    /// single environment that did not step has no info); the masks are made read-only.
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
        let read_only = PyDict::new(py);
        read_only.set_item(intern!(py, "write"), false)?;
        self.mask
            .call_method(intern!(py, "setflags"), (), Some(&read_only))?;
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
                    if m {
                        d.copy_from_slice(x);
                    }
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
        Some(GymInfo::prepare(py, n)?.fill(cols, mask, false)?)
    } else {
        None
    };
    Ok((infos, final_info))
}

/// stable-baselines3's info list over N environments: N empty dicts, made while the crew
/// steps; `fill_sb3` adds the keys of the environments that ended.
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
