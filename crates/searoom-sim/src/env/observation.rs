//! The observation vector: its layout, feature names and scales, and how obstacles are ranked.
//!
//! Layout: [`OWN_FEATURES`] own-ship features, then `K` obstacle slots of [`SLOT_FEATURES`]
//! features each, the most dangerous first; empty slots are all zeros (mask 0). Every feature is
//! clamped into `[-1, 1]`. "Own frame": `fwd` along own heading, `port` 90 degrees
//! counter-clockwise of it.
//!
//! Own ship (`speed_max`, `yaw_rate_max` from own preset):
//!
//! | # | name | value | scale |
//! |---|---|---|---|
//! | 0 | `own_speed` | speed through the water | `speed_max` |
//! | 1 | `own_yaw_rate` | yaw rate, counter-clockwise (to port) positive | `yaw_rate_max` |
//! | 2 | `goal_sin` | sine of the goal's bearing minus own heading (positive: goal to port) | 1 |
//! | 3 | `goal_cos` | its cosine | 1 |
//! | 4 | `goal_distance` | distance to the goal | the episode's initial goal distance |
//! | 5 | `own_sog_fwd` | velocity over ground, own frame, forward | `speed_max` |
//! | 6 | `own_sog_port` | velocity over ground, own frame, to port (drift) | `speed_max` |
//! | 7 | `vcs_speed_lo` | slowest reachable speed through the water this interval | `speed_max` |
//! | 8 | `vcs_speed_hi` | fastest reachable speed through the water | `speed_max` |
//! | 9 | `vcs_heading_mid` | middle of the reachable headings minus own heading | `pi` |
//! | 10 | `vcs_half_width` | half-width of the reachable headings | `pi` |
//! | 11 | `time_fraction` | intervals done over the time limit's | 1 |
//!
//! Each obstacle slot (`R` the episode's sensing range, `V` = 2 `speed_max`, `t_max` the
//! scenario's COLREG risk horizon):
//!
//! | # | name | value | scale |
//! |---|---|---|---|
//! | 0 | `mask` | 1 for an obstacle, 0 for padding | 1 |
//! | 1 | `rel_x` | its position minus own, own frame, forward | `R` |
//! | 2 | `rel_y` | the same, to port | `R` |
//! | 3 | `rel_vx` | its velocity over ground minus own, own frame, forward | `V` |
//! | 4 | `rel_vy` | the same, to port | `V` |
//! | 5 | `radius` | combined collision radius (own plus its) | `R` |
//! | 6 | `tcpa` | time to the closest point of approach (negative: past) | `t_max` |
//! | 7 | `dcpa` | centre distance at the closest point of approach from now on | `R` |
//! | 8..=12 | `head_on`, `crossing_give_way`, `crossing_stand_on`, `overtaking`, `overtaken` | own ship's held encounter role, one-hot (all 0: none) | 1 |
//! | 13 | `is_static` | 1 for a static-obstacle disc | 1 |
//! | 14 | `in_vo` | 1 when own present velocity lies in its VO (eq. 1, combined radius, truncated at `t_max`) | 1 |
//!
//! Ships are what own ship senses (the scenario's sensor) within `R` of own position; static
//! obstacles are the shield discs whose outline comes within `R`, at most one per scenario
//! obstacle (the disc the present velocity would hit first, else its nearest), so that one
//! long breakwater does not fill every slot.
//! Roles come from the world's encounter trackers.
//!
//! Danger ranking (most dangerous first), lexicographic:
//! 1. on a collision course: the present relative velocity brings the discs within the
//!    combined radius at some time (finite TTC, 0 when overlapping), by TTC ascending;
//! 2. then the COLREG risk gate (`0 <= tcpa <= t_max`, `dcpa <= d_min`), by TCPA ascending;
//! 3. then the rest, by gap (centre distance minus combined radius) ascending;
//!
//! ties by ships before statics, then index.

use searoom_geometry::{Cone, cpa_unchecked, ttc_unchecked};

use super::{ContactDisc, Env, EnvError, StaticDisc, VelocityFilter};
use crate::Vec2;
use crate::angle::wrap_pi;
use crate::colreg::Encounter;
use crate::vessel::track::TrackCovariance;

/// Number of own-ship features.
pub const OWN_FEATURES: usize = 12;

/// Number of features per obstacle slot.
pub const SLOT_FEATURES: usize = 15;

/// Names of the own-ship features, in order.
pub const OWN_FEATURE_NAMES: [&str; OWN_FEATURES] = [
    "own_speed",
    "own_yaw_rate",
    "goal_sin",
    "goal_cos",
    "goal_distance",
    "own_sog_fwd",
    "own_sog_port",
    "vcs_speed_lo",
    "vcs_speed_hi",
    "vcs_heading_mid",
    "vcs_half_width",
    "time_fraction",
];

/// Names of the features of one obstacle slot, in order.
pub const SLOT_FEATURE_NAMES: [&str; SLOT_FEATURES] = [
    "mask",
    "rel_x",
    "rel_y",
    "rel_vx",
    "rel_vy",
    "radius",
    "tcpa",
    "dcpa",
    "head_on",
    "crossing_give_way",
    "crossing_stand_on",
    "overtaking",
    "overtaken",
    "is_static",
    "in_vo",
];

/// Index of the first one-hot encounter feature within a slot.
const ENCOUNTER_OFFSET: usize = 8;

/// Length of the observation with `k` obstacle slots.
pub const fn observation_len(k: usize) -> usize {
    OWN_FEATURES + k * SLOT_FEATURES
}

/// Names of every feature of the observation with `k` slots (`obstacle{i}.{name}` for slot
/// `i`), for documentation and debugging (allocates).
pub fn feature_names(k: usize) -> Vec<String> {
    let mut out: Vec<String> = OWN_FEATURE_NAMES.iter().map(|s| s.to_string()).collect();
    for i in 0..k {
        out.extend(
            SLOT_FEATURE_NAMES
                .iter()
                .map(|s| format!("obstacle{i}.{s}")),
        );
    }
    out
}

/// What each own feature is, for the docs table.
pub const OWN_FEATURE_MEANINGS: [&str; OWN_FEATURES] = [
    "speed through the water",
    "yaw rate, counter-clockwise (to port) positive",
    "sine of the goal's bearing minus own heading (positive: goal to port)",
    "cosine of the same angle",
    "distance to the goal",
    "velocity over ground in own frame, forward",
    "velocity over ground in own frame, to port",
    "slowest speed through the water reachable this interval",
    "fastest speed through the water reachable this interval",
    "middle of the reachable headings minus own heading",
    "half-width of the reachable headings",
    "intervals done over the time limit's",
];

/// What each slot feature is, for the docs table.
pub const SLOT_FEATURE_MEANINGS: [&str; SLOT_FEATURES] = [
    "1 for an obstacle, 0 for padding",
    "its position minus own, own frame, forward",
    "its position minus own, own frame, to port",
    "its velocity over ground minus own, own frame, forward",
    "its velocity over ground minus own, own frame, to port",
    "combined collision radius (own plus its)",
    "time to the closest point of approach (negative: past)",
    "centre distance at the closest point of approach from now on",
    "own ship's held role is head-on",
    "own ship's held role is crossing give-way",
    "own ship's held role is crossing stand-on",
    "own ship's held role is overtaking",
    "own ship's held role is overtaken",
    "1 for a static-obstacle disc",
    "1 when own present velocity lies in its VO (truncated at t_max)",
];

/// The scale of each own feature as text, for the docs table.
pub const OWN_FEATURE_SCALES: [&str; OWN_FEATURES] = [
    "speed_max",
    "yaw_rate_max",
    "1",
    "1",
    "initial goal distance",
    "speed_max",
    "speed_max",
    "speed_max",
    "speed_max",
    "pi",
    "pi",
    "1",
];

/// The scale of each slot feature as text, for the docs table.
pub const SLOT_FEATURE_SCALES: [&str; SLOT_FEATURES] = [
    "1",
    "sensing_range",
    "sensing_range",
    "2 speed_max",
    "2 speed_max",
    "sensing_range",
    "t_max",
    "sensing_range",
    "1",
    "1",
    "1",
    "1",
    "1",
    "1",
    "1",
];

/// One sensed obstacle, as ranked and encoded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Candidate {
    /// Ships: target index; statics: scenario obstacle index.
    pub index: usize,
    pub is_static: bool,
    /// Position and velocity over ground (sensed for ships).
    pub position: Vec2,
    pub velocity: Vec2,
    /// Combined radius.
    pub radius: f64,
    pub encounter: Encounter,
    pub tier: u8,
    pub key: f64,
    pub tcpa: f64,
    pub dcpa: f64,
}

impl Candidate {
    /// Ranks an obstacle relative to own ship (position `own_p`, velocity over ground `own_v`).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        index: usize,
        is_static: bool,
        position: Vec2,
        velocity: Vec2,
        radius: f64,
        encounter: Encounter,
        own_p: Vec2,
        own_v: Vec2,
        t_max: f64,
        d_min: f64,
    ) -> Self {
        let p = position - own_p;
        let v = own_v - velocity;
        let cpa = cpa_unchecked(p, v);
        let ttc = ttc_unchecked(p, v, radius);
        let (tier, key) = if ttc.is_finite() {
            (0, ttc)
        } else if cpa.tcpa >= 0.0 && cpa.tcpa <= t_max && cpa.dcpa <= d_min {
            (1, cpa.tcpa)
        } else {
            (2, p.norm() - radius)
        };
        Self {
            index,
            is_static,
            position,
            velocity,
            radius,
            encounter,
            tier,
            key,
            tcpa: cpa.tcpa,
            dcpa: cpa.dcpa,
        }
    }

    /// The danger ranking (module docs; more dangerous first: tier, key, ships before statics,
    /// index) as one integer for the candidate at position `j` of a list that holds the ships
    /// by index and then the statics by obstacle, so that the position breaks ties as the
    /// last two criteria do: the tier, the key in `f64::total_cmp` order, then `j`. One
    /// integer comparison per step of the sort instead of four.
    pub fn danger_rank(&self, j: u32) -> u128 {
        let bits = self.key.to_bits() as i64;
        // total_cmp's order as unsigned: flip the magnitude of negatives, then the sign bit.
        let key = ((bits ^ ((((bits >> 63) as u64) >> 1) as i64)) as u64) ^ (1 << 63);
        (u128::from(self.tier) << 96) | (u128::from(key) << 32) | u128::from(j)
    }
}

/// Scales of one observation, as reciprocals: a slot divides seven features by them, and a
/// multiplication costs a fraction of a division.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scales {
    pub inv_range: f64,
    pub inv_rel_speed: f64,
    pub inv_t_max: f64,
    /// The VO horizon of the slot's in-cone flag.
    pub t_max: f64,
}

impl Scales {
    pub(crate) fn new(range: f64, rel_speed: f64, t_max: f64) -> Self {
        Self {
            inv_range: 1.0 / range,
            inv_rel_speed: 1.0 / rel_speed,
            inv_t_max: 1.0 / t_max,
            t_max,
        }
    }
}

#[inline]
fn clamp1(x: f64) -> f32 {
    // NaN cannot reach here (inputs are finite), but never let one through.
    if x.is_nan() {
        0.0
    } else {
        x.clamp(-1.0, 1.0) as f32
    }
}

/// Writes one obstacle slot. `fwd`, `port`: own-frame axes.
pub(crate) fn write_slot(
    out: &mut [f32],
    c: &Candidate,
    own_p: Vec2,
    own_v: Vec2,
    fwd: Vec2,
    port: Vec2,
    s: &Scales,
) {
    let p = c.position - own_p;
    let w = c.velocity - own_v;
    out[0] = 1.0;
    out[1] = clamp1(p.dot(&fwd) * s.inv_range);
    out[2] = clamp1(p.dot(&port) * s.inv_range);
    out[3] = clamp1(w.dot(&fwd) * s.inv_rel_speed);
    out[4] = clamp1(w.dot(&port) * s.inv_rel_speed);
    out[5] = clamp1(c.radius * s.inv_range);
    out[6] = clamp1(c.tcpa * s.inv_t_max);
    out[7] = clamp1(c.dcpa * s.inv_range);
    for f in &mut out[ENCOUNTER_OFFSET..ENCOUNTER_OFFSET + 5] {
        *f = 0.0;
    }
    let hot = match c.encounter {
        Encounter::None => None,
        Encounter::HeadOn => Some(0),
        Encounter::CrossingGiveWay => Some(1),
        Encounter::CrossingStandOn => Some(2),
        Encounter::Overtaking => Some(3),
        Encounter::Overtaken => Some(4),
    };
    if let Some(h) = hot {
        out[ENCOUNTER_OFFSET + h] = 1.0;
    }
    out[13] = if c.is_static { 1.0 } else { 0.0 };
    // The world's state is within the geometry's bound, and the horizon positive.
    let in_vo = Cone::vo_contains_unchecked(p, c.velocity, c.radius, s.t_max, own_v);
    out[14] = if in_vo { 1.0 } else { 0.0 };
}

/// Own-ship features, in the order of [`OWN_FEATURE_NAMES`].
pub(crate) struct OwnFeatures {
    pub speed: f64,
    pub yaw_rate: f64,
    pub goal_sin: f64,
    pub goal_cos: f64,
    pub goal_distance: f64,
    pub sog_fwd: f64,
    pub sog_port: f64,
    pub vcs_lo: f64,
    pub vcs_hi: f64,
    pub vcs_mid: f64,
    pub vcs_half: f64,
    pub time_fraction: f64,
}

pub(crate) fn write_own(out: &mut [f32], f: &OwnFeatures) {
    let v = [
        f.speed,
        f.yaw_rate,
        f.goal_sin,
        f.goal_cos,
        f.goal_distance,
        f.sog_fwd,
        f.sog_port,
        f.vcs_lo,
        f.vcs_hi,
        f.vcs_mid,
        f.vcs_half,
        f.time_fraction,
    ];
    for (o, x) in out.iter_mut().zip(v) {
        *o = clamp1(x);
    }
}

impl<F: VelocityFilter> Env<F> {
    /// Refreshes the VCS, the filter's inputs and writes the observation.
    pub(super) fn observe(&mut self, out: &mut [f32]) -> Result<(), EnvError> {
        let vcs = self
            .world
            .as_mut()
            .ok_or(EnvError::NotReset)?
            .own_vcs_kept()?;
        let world = self.world.as_ref().ok_or(EnvError::NotReset)?;
        let own = world.own();
        let (own_p, own_v) = (own.state.position, own.velocity);
        let range = self.range;
        let colreg = world.colreg();
        let (t_max, d_min) = (colreg.t_max, colreg.d_min);
        let pairs = world.events().pairs();

        self.contacts.clear();
        self.roles.clear();
        self.candidates.clear();
        let covariances = world.contact_covariances();
        for (k, c) in world.contacts().iter().enumerate() {
            let target = &world.targets()[c.index];
            let encounter = pairs.get(c.index).map_or(Encounter::None, |p| p.encounter);
            self.contacts.push(ContactDisc {
                position: c.position,
                velocity: c.velocity,
                radius: target.radius,
                covariance: covariances
                    .get(k)
                    .copied()
                    .unwrap_or(TrackCovariance::EXACT),
            });
            self.roles.push(Some(encounter));
            if (c.position - own_p).norm_squared() <= range * range {
                self.candidates.push(Candidate::new(
                    c.index,
                    false,
                    c.position,
                    c.velocity,
                    own.radius + target.radius,
                    encounter,
                    own_p,
                    own_v,
                    t_max,
                    d_min,
                ));
            }
        }
        // A linear scan in disc order: cheaper than the indexed query, whose result must be
        // sorted, for the few hundred discs of a harbour.
        self.statics.clear();
        for slot in &mut self.best_static {
            *slot = None;
        }
        for (j, d) in world.obstacles().shield_discs().iter().enumerate() {
            let p = d.disc.center - own_p;
            let reach = range + d.disc.radius;
            if p.norm_squared() > reach * reach {
                continue;
            }
            self.statics.push(StaticDisc {
                center: d.disc.center,
                radius: d.disc.radius,
            });
            // Per obstacle, the disc the present velocity hits first, else the nearest.
            let r = own.radius + d.disc.radius;
            let key = (ttc_unchecked(p, own_v, r), p.norm() - r);
            let best = &mut self.best_static[d.obstacle];
            if best.is_none_or(|(t, g, _)| key.0 < t || (key.0 == t && key.1 < g)) {
                *best = Some((key.0, key.1, j));
            }
        }
        let discs = world.obstacles().shield_discs();
        for &(_, _, j) in self.best_static.iter().flatten() {
            let d = &discs[j];
            self.candidates.push(Candidate::new(
                d.obstacle,
                true,
                d.disc.center,
                Vec2::zeros(),
                own.radius + d.disc.radius,
                Encounter::None,
                own_p,
                own_v,
                t_max,
                d_min,
            ));
        }
        let k = self.config.k_obstacles;
        self.ranked.clear();
        self.ranked.extend(
            self.candidates
                .iter()
                .zip(0u32..)
                .map(|(c, j)| c.danger_rank(j)),
        );
        if self.ranked.len() > k && k > 0 {
            self.ranked.select_nth_unstable(k - 1);
        }
        let shown = self.ranked.len().min(k);
        self.ranked[..shown].sort_unstable();

        let speed_max = own.preset.speed_max.max(1e-9);
        let (lo, hi) = vcs.speed_range();
        let goal = world.goal().0;
        let to_goal = goal - own_p;
        let fwd = world.heading_unit(0);
        let port = Vec2::new(-fwd.y, fwd.x);
        // The goal's bearing relative to own heading, as its sine and cosine: the goal's unit
        // vector in own frame (no angle, so no arctangent and no sine of it).
        let goal_norm = to_goal.norm();
        let (goal_sin, goal_cos) = if goal_norm > 0.0 {
            (
                port.dot(&to_goal) / goal_norm,
                fwd.dot(&to_goal) / goal_norm,
            )
        } else {
            (0.0, 1.0)
        };
        write_own(
            &mut out[..OWN_FEATURES],
            &OwnFeatures {
                speed: own.state.speed / speed_max,
                yaw_rate: own.state.yaw_rate / own.preset.yaw_rate_max.max(1e-9),
                goal_sin,
                goal_cos,
                goal_distance: world.events().goal_distance() / self.initial_goal_distance,
                sog_fwd: own_v.dot(&fwd) / speed_max,
                sog_port: own_v.dot(&port) / speed_max,
                vcs_lo: lo / speed_max,
                vcs_hi: hi / speed_max,
                vcs_mid: wrap_pi(vcs.heading() - own.state.heading) / std::f64::consts::PI,
                vcs_half: vcs.half_width() / std::f64::consts::PI,
                time_fraction: world.step_count() as f64 / world.limit_steps().max(1) as f64,
            },
        );
        let scales = Scales::new(range, 2.0 * speed_max, t_max);
        let slots = out[OWN_FEATURES..].chunks_exact_mut(SLOT_FEATURES);
        for (i, slot) in slots.enumerate() {
            match self.ranked[..shown]
                .get(i)
                .map(|&r| &self.candidates[r as u32 as usize])
            {
                Some(c) => write_slot(slot, c, own_p, own_v, fwd, port, &scales),
                None => slot.fill(0.0),
            }
        }
        self.vcs = Some(vcs);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn candidate(index: usize, is_static: bool, tier: u8, key: f64) -> Candidate {
        Candidate {
            index,
            is_static,
            position: Vec2::zeros(),
            velocity: Vec2::zeros(),
            radius: 1.0,
            encounter: Encounter::None,
            tier,
            key,
            tcpa: 0.0,
            dcpa: 0.0,
        }
    }

    /// The ranking spelt out criterion by criterion.
    fn danger_order(a: &Candidate, b: &Candidate) -> std::cmp::Ordering {
        a.tier
            .cmp(&b.tier)
            .then(a.key.total_cmp(&b.key))
            .then(a.is_static.cmp(&b.is_static))
            .then(a.index.cmp(&b.index))
    }

    fn any_key() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e6f64..1e6,
            Just(0.0),
            Just(-0.0),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            (0u32..4).prop_map(f64::from),
        ]
    }

    proptest! {
        /// Sorting by rank is sorting by the danger order, for ships listed by index and
        /// then statics by obstacle.
        #[test]
        fn danger_rank_orders_as_danger_order(
            ships in proptest::collection::vec((0u8..3, any_key()), 0..12),
            statics in proptest::collection::vec((0u8..3, any_key()), 0..6),
        ) {
            let list: Vec<Candidate> = ships
                .iter()
                .enumerate()
                .map(|(i, &(t, k))| candidate(2 * i + 1, false, t, k))
                .chain(statics.iter().enumerate().map(|(i, &(t, k))| candidate(i, true, t, k)))
                .collect();
            let mut by_order: Vec<usize> = (0..list.len()).collect();
            by_order.sort_by(|&a, &b| danger_order(&list[a], &list[b]));
            let mut ranks: Vec<u128> =
                list.iter().zip(0u32..).map(|(c, j)| c.danger_rank(j)).collect();
            ranks.sort_unstable();
            let by_rank: Vec<usize> = ranks.iter().map(|&r| r as u32 as usize).collect();
            prop_assert_eq!(by_rank, by_order);
        }
    }
}
