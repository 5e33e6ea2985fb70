//! A batch's outcomes as columns: for each number of a [`StepOutcome`], one contiguous run of
//! N values, written by the thread that stepped each environment while its outcome is still
//! in that core's cache. Callers that hand the batch to another language (numpy arrays, one per
//! field) copy whole columns instead of gathering fields from N scattered outcomes.
//!
//! An environment that did not step (reset this step, or since a reset) has zeros everywhere.

use crate::env::StepOutcome;
use crate::env::reward::RewardTerms;

/// A float column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FloatColumn {
    /// `StepOutcome::reward`.
    Reward,
    /// `StepOutcome::cost`.
    Cost,
    /// The shield's `correction`.
    Correction,
    /// The shield's `min_ttc_before`.
    MinTtcBefore,
    /// The shield's `min_ttc_after`.
    MinTtcAfter,
    /// The events' `goal_distance`.
    GoalDistance,
    /// The events' `time`.
    Time,
    /// The events' `min_clearance`.
    MinClearance,
    /// The events' `min_dcpa`.
    MinDcpa,
    /// The shield's `max_inflation`.
    MaxInflation,
    /// Weighted reward term `k` (in [`RewardTerms::NAMES`] order).
    Term(usize),
    /// Unweighted reward term `k`.
    RawTerm(usize),
}

/// Float columns before the reward terms.
const FLOAT_FIXED: usize = 10;

/// A reward term's index, checked: a term past the last would read the next column.
fn term(k: usize) -> usize {
    assert!(
        k < RewardTerms::COUNT,
        "reward term {k} is not in 0..{}",
        RewardTerms::COUNT
    );
    k
}

impl FloatColumn {
    /// Number of float columns.
    pub const COUNT: usize = FLOAT_FIXED + 2 * RewardTerms::COUNT;

    /// The column's place in [`OutcomeColumns::float_block`].
    pub fn index(self) -> usize {
        match self {
            Self::Reward => 0,
            Self::Cost => 1,
            Self::Correction => 2,
            Self::MinTtcBefore => 3,
            Self::MinTtcAfter => 4,
            Self::GoalDistance => 5,
            Self::Time => 6,
            Self::MinClearance => 7,
            Self::MinDcpa => 8,
            Self::MaxInflation => 9,
            Self::Term(k) => FLOAT_FIXED + term(k),
            Self::RawTerm(k) => FLOAT_FIXED + RewardTerms::COUNT + term(k),
        }
    }
}

/// A flag column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlagColumn {
    /// `StepOutcome::terminated`.
    Terminated,
    /// `StepOutcome::truncated`.
    Truncated,
    /// Rule 14 broken.
    Rule14,
    /// Rule 15 broken.
    Rule15,
    /// Rule 16 broken.
    Rule16,
    /// Rule 17 broken.
    Rule17,
    /// The shield's `intervened`.
    Intervened,
    /// The shield's `infeasible`.
    Infeasible,
    /// The shield's `rules_relaxed`.
    RulesRelaxed,
    /// The shield's `stand_on_held`.
    StandOnHeld,
    /// The events' `collision`.
    Collision,
    /// The events' `near_miss`.
    NearMiss,
    /// The events' `goal_reached`.
    GoalReached,
    /// The events' `out_of_bounds`.
    OutOfBounds,
    /// The events' `time_limit`.
    TimeLimit,
}

impl FlagColumn {
    /// Number of flag columns.
    pub const COUNT: usize = 15;
}

/// A count column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CountColumn {
    /// The shield's cones.
    Cones,
    /// The shield's rule wedges.
    Rules,
    /// The events' collisions.
    Collisions,
    /// The events' near misses.
    NearMisses,
    /// The events' step.
    Step,
}

impl CountColumn {
    /// Number of count columns.
    pub const COUNT: usize = 5;
}

/// One environment's values of every column.
pub(crate) struct Row {
    floats: [f64; FloatColumn::COUNT],
    flags: [bool; FlagColumn::COUNT],
    counts: [i64; CountColumn::COUNT],
    commanded: [f64; 2],
    executed: [f64; 2],
}

impl Row {
    /// The row of `outcome` (zeros for none).
    pub(crate) fn of(outcome: Option<&StepOutcome>) -> Self {
        let Some(o) = outcome else {
            return Self {
                floats: [0.0; FloatColumn::COUNT],
                flags: [false; FlagColumn::COUNT],
                counts: [0; CountColumn::COUNT],
                commanded: [0.0; 2],
                executed: [0.0; 2],
            };
        };
        let (f, e, v) = (&o.filter, &o.events, &o.violations);
        let mut floats = [0.0; FloatColumn::COUNT];
        floats[..FLOAT_FIXED].copy_from_slice(&[
            o.reward,
            o.cost,
            f.correction,
            f.min_ttc_before,
            f.min_ttc_after,
            e.goal_distance,
            e.time,
            e.min_clearance,
            e.min_dcpa,
            f.max_inflation,
        ]);
        let terms = FLOAT_FIXED..FLOAT_FIXED + RewardTerms::COUNT;
        floats[terms].copy_from_slice(&o.terms.as_array());
        floats[FLOAT_FIXED + RewardTerms::COUNT..].copy_from_slice(&o.raw_terms.as_array());
        Self {
            floats,
            flags: [
                o.terminated,
                o.truncated,
                v.rule14,
                v.rule15,
                v.rule16,
                v.rule17,
                f.intervened,
                f.infeasible,
                f.rules_relaxed,
                f.stand_on_held,
                e.collision,
                e.near_miss,
                e.goal_reached,
                e.out_of_bounds,
                e.time_limit,
            ],
            counts: [
                f.cones as i64,
                f.rules as i64,
                e.collisions as i64,
                e.near_misses as i64,
                e.step as i64,
            ],
            commanded: [f.commanded.x, f.commanded.y],
            executed: [f.executed.x, f.executed.y],
        }
    }
}

impl Row {
    /// The flags as one word: bit `k` is flag column `k`.
    pub(crate) fn flag_bits(&self) -> u64 {
        self.flags
            .iter()
            .enumerate()
            .fold(0, |word, (k, &f)| word | u64::from(f) << k)
    }
}

/// Every environment's last outcome as columns (see the module docs).
#[derive(Debug, Clone)]
pub struct OutcomeColumns {
    n: usize,
    floats: Vec<f64>,
    flags: Vec<bool>,
    counts: Vec<i64>,
    commanded: Vec<[f64; 2]>,
    executed: Vec<[f64; 2]>,
}

impl OutcomeColumns {
    /// Zeroed columns for `n` environments.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            floats: vec![0.0; FloatColumn::COUNT * n],
            flags: vec![false; FlagColumn::COUNT * n],
            counts: vec![0; CountColumn::COUNT * n],
            commanded: vec![[0.0; 2]; n],
            executed: vec![[0.0; 2]; n],
        }
    }

    /// A float column, one value per environment.
    pub fn float(&self, c: FloatColumn) -> &[f64] {
        let k = c.index();
        &self.floats[k * self.n..(k + 1) * self.n]
    }

    /// A flag column.
    pub fn flag(&self, c: FlagColumn) -> &[bool] {
        let k = c as usize;
        &self.flags[k * self.n..(k + 1) * self.n]
    }

    /// A count column.
    pub fn count(&self, c: CountColumn) -> &[i64] {
        let k = c as usize;
        &self.counts[k * self.n..(k + 1) * self.n]
    }

    /// Every float column, one after another in the order of [`FloatColumn::index`]
    /// (`COUNT x N`).
    pub fn float_block(&self) -> &[f64] {
        &self.floats
    }

    /// Every flag column, in the order of [`FlagColumn`] (`COUNT x N`).
    pub fn flag_block(&self) -> &[bool] {
        &self.flags
    }

    /// Every count column, in the order of [`CountColumn`] (`COUNT x N`).
    pub fn count_block(&self) -> &[i64] {
        &self.counts
    }

    /// The shield's commanded velocities (east, north).
    pub fn commanded(&self) -> &[[f64; 2]] {
        &self.commanded
    }

    /// The shield's executed velocities.
    pub fn executed(&self) -> &[[f64; 2]] {
        &self.executed
    }

    /// Sets every flag column from one word per environment ([`Row::flag_bits`]'s layout).
    pub(crate) fn set_flags(&mut self, words: &[u64]) {
        for (k, column) in self.flags.chunks_exact_mut(self.n).enumerate() {
            for (flag, &word) in column.iter_mut().zip(words) {
                *flag = word >> k & 1 != 0;
            }
        }
    }

    /// Writes environment `i`'s row.
    pub(crate) fn set(&mut self, i: usize, row: &Row) {
        assert!(i < self.n, "environment {i} is not in 0..{}", self.n);
        // SAFETY: `i` is in the columns, which `self` borrows exclusively.
        unsafe { self.writer().write(i, row) }
    }

    /// Raw views for the threads of a step (see [`ColumnWriter::write`]).
    pub(crate) fn writer(&mut self) -> ColumnWriter {
        ColumnWriter {
            n: self.n,
            floats: self.floats.as_mut_ptr(),
            flags: self.flags.as_mut_ptr(),
            counts: self.counts.as_mut_ptr(),
            commanded: self.commanded.as_mut_ptr(),
            executed: self.executed.as_mut_ptr(),
        }
    }
}

/// Raw views of a batch's columns, shared by the threads of one step.
#[derive(Clone, Copy)]
pub(crate) struct ColumnWriter {
    n: usize,
    floats: *mut f64,
    flags: *mut bool,
    counts: *mut i64,
    commanded: *mut [f64; 2],
    executed: *mut [f64; 2],
}

impl ColumnWriter {
    /// Writes environment `i`'s row.
    ///
    /// # Safety
    /// `i < n`, the columns outlive the call, and no other thread touches index `i` of any
    /// column meanwhile.
    pub(crate) unsafe fn write(&self, i: usize, row: &Row) {
        // SAFETY: the caller's contract; every offset is `k * n + i` with `k` below the
        // column count and `i < n`.
        unsafe {
            for (k, &x) in row.flags.iter().enumerate() {
                *self.flags.add(k * self.n + i) = x;
            }
            self.write_unflagged(i, row);
        }
    }

    /// [`ColumnWriter::write`] but for the flag columns, which the caller keeps as
    /// [`Row::flag_bits`] and sets after the step ([`OutcomeColumns::set_flags`]).
    ///
    /// # Safety
    /// As [`ColumnWriter::write`].
    pub(crate) unsafe fn write_unflagged(&self, i: usize, row: &Row) {
        let n = self.n;
        // SAFETY: as in `write`.
        unsafe {
            for (k, &x) in row.floats.iter().enumerate() {
                *self.floats.add(k * n + i) = x;
            }
            for (k, &x) in row.counts.iter().enumerate() {
                *self.counts.add(k * n + i) = x;
            }
            *self.commanded.add(i) = row.commanded;
            *self.executed.add(i) = row.executed;
        }
    }
}
