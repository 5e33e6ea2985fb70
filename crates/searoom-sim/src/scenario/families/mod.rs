//! Scenario families: named, seeded generators of [`Scenario`]s.
//!
//! [`generate`] (or [`generate_by_name`]) maps a family, a seed and [`FamilyParams`] to a
//! scenario; the same inputs always give the same scenario. Each scenario records its family
//! and seed, and is validated before it is returned.
//!
//! # Common construction
//! Own ship uses the `usv` preset (or `large_ship`, [`FamilyParams::own_preset`]); targets use
//! the same preset. Own ship starts at the origin. In the encounter families the designed
//! target is placed so that both ships reach the same point at the same time `T` (the meeting
//! time) on constant velocities, then shifted perpendicular to the relative velocity by an
//! offset `e`: the encounter starts with `TCPA = T` and `DCPA = |e| <= 0.2 d_min`, inside the
//! risk gate of the scenario's [`ColregConfig`]. Angles below are mariners' degrees: the
//! course difference is the target's heading minus own heading, clockwise; 180 is reciprocal.
//! The goal lies on own ship's initial course, twice the distance to the meeting point; the
//! time limit is `4 T`; the bounds box holds the starts, the goal and every ship's position
//! at `2 T`, with a margin (200 m; 3 km for large ships).
//!
//! # Encounter families (USV values; `large_ship` in brackets)
//! | family | own speed (m/s) | target speed (m/s) | `T` (s) | course difference | `|e|` (m) |
//! |---|---|---|---|---|---|
//! | `head_on` | U[2, 4] ([5, 8]) | U[2, 4] ([5, 8]) | U[80, 160] ([600, 1500]) | 180 + U[-3, 3] | <= 20 (185) |
//! | `crossing_give_way` | U[2, 4] ([5, 8]) | U[2, 4] ([5, 8]) | same | 180 + U[35, 120] (target from starboard) | same |
//! | `crossing_stand_on` | U[2, 4] ([5, 8]) | U[2, 4] ([5, 8]) | same | 180 - U[35, 120] (target from port) | same |
//! | `overtaking` | U[2, 4] ([5, 8]) | own x U[0.3, 0.6] | same | U[-10, 10] | same |
//! | `overtaken` | U[1.5, 2.5] ([3.5, 4.3]) | own x U[1.5, 2] | same | U[-10, 10] | same |
//!
//! Own heading is uniform in [0, 360). The initial range and relative bearing follow from the
//! construction: the range is `|v_own - v_target| T` (60-1300 m for the USV), the bearing that
//! of the relative velocity. Each family classifies as its namesake at the start (tested over
//! thousands of seeds): head-on within a few degrees of the bow from both ships; crossing
//! bearings of roughly 10-95 degrees on the target's side; overtaking and overtaken within
//! about 50 degrees of the stern line.
//!
//! # `multi_ship`
//! `n_ships` targets (default 8, at most [`MAX_SHIPS`]). Own speed and heading as above. Each
//! target meets own ship's track at a time U[T_min / 2, T_max k] with `k = max(1,
//! sqrt(n / 8))` (so crowds spread out), with a course difference U[0, 360), a speed from the
//! target range and an offset U[-1.5 d_min, 1.5 d_min] (about two in three are at risk). A
//! target starting within twice the sum of collision radii of a ship already placed is drawn
//! again. The goal and time limit use `T_max`.
//!
//! # `harbour`
//! A basin closed by two side moles and a quay (disc chains and a polygon), a breakwater across
//! its mouth with a passage of width U[25, 50] m centred U[-80, 80] m off the axis, a convex
//! pier on a random side, two pairs of lateral buoys outside the passage and 0-3 isolated
//! buoys beyond. Own ship starts inside the basin, U[-150, 150] m across and 250 m from the
//! breakwater, heading for the passage at U[1.5, 3] m/s; the goal lies 320 m outside. Traffic:
//! one ship inbound through the passage (U[1.5, 3] m/s), one crossing the mouth from each side
//! (U[2, 4] m/s, 140-260 m off the breakwater), and one anchored in the basin. The whole layout
//! is rotated by U[0, 360) degrees, and scaled by own ship's length for `large_ship`. Time
//! limit: three times the nominal passage time.
//!
//! # `imazu`
//! The 22 encounter problems of Imazu (1987), case [`FamilyParams::imazu_case`] (drawn
//! uniformly from the seed when absent). Own ship heads north; each target's course and speed
//! (1 or 0.7 of own ship's) is data ([`IMAZU_CASES`]), and every ship reaches one common point
//! at the same time `T`, which fixes the positions; the tabulated relative bearings follow from
//! that and are checked against it. The set follows the tabulation of Sawada et al. (2021) as
//! used by public collision-avoidance benchmarks, cross-checked against two independent
//! public encodings of it: cases 1-4 one target, 5-12 two, 13-22 three. As tabulated there,
//! cases 8 and 22 repeat the courses of 5 and 15; they are kept so the numbering matches.
//! Scaling: the original places own ship 6 NM from the meeting point at some 15 knots, about
//! 75 lengths of a 150 m ship. The USV keeps the proportion: 3 m/s for `T = 100` s, 300 m (75
//! USV lengths); `large_ship` runs at 15 knots for `T = 1440` s, the original 6 NM.
//!
//! # `mixed`
//! A training mixture: the seed draws a family with the weights of [`MIXED_WEIGHTS`], then
//! generates it from a seed derived from the first (Imazu case drawn too). The scenario keeps
//! family `mixed` and the seed; its name says which family was drawn.
//!
//! # Variants
//! - `rough` (or the suffix `_rough` on a family name): the same geometry (separate random
//!   streams) with the rough sensor ([`SensorConfig::rough`], its contacts tracked; range 12 NM
//!   for large ships), a
//!   current of U[0.1, 0.5] m/s ([0.2, 1]) in a uniform direction varying sinusoidally by a
//!   quarter of its magnitude over U[600, 1800] s, and wind of U[2, 12] m/s in a uniform
//!   direction with gusts of 15 % of it (leeway 0.03; 0.01 for large ships). Canonical
//!   families use a perfect sensor and calm water.
//! - `behaviour` of the moving targets: constant velocity (default, so the shield's guarantee
//!   can be checked against it), COLREG-compliant (HIVO), or a mixture per target of 40 %
//!   constant velocity, 40 % COLREG-compliant, 10 % ignoring own ship, 10 % turning the wrong
//!   way, or rogue (each turns once onto a collision course with own ship at a seeded moment,
//!   [`TargetBehaviour::Rogue`]). Anchored ships stay anchored.
//!
//! # Multi-agent families
//! `ma_head_on`, `ma_crossing`, `ma_imazu` and `ma_circle` ([`generate_multi`]): several
//! learning ships with their own goals; see `multi`'s module docs.
//!
//! Large ships use thresholds of their scale: `t_max` 1800 s, `d_min` 0.5 NM, release after
//! 60 s clear or beyond 5 NM, and a 5 s decision interval.

mod encounters;
mod harbour;
mod imazu;
mod multi;

pub use imazu::{IMAZU_CASES, ImazuTarget, imazu_encounter};
pub use multi::{MAX_CIRCLE_AGENTS, MULTI_FAMILIES, generate_multi, is_multi_family};

use std::f64::consts::TAU;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::Vec2;
use crate::angle::unit;
use crate::colreg::{ColregConfig, Encounter};
use crate::scenario::{
    AvoidanceCone, Behaviour, Bounds, NonCompliance, OwnShipSpec, Scenario, ScenarioError,
    ShipSpec, StaticObstacle, TargetSpec,
};
use crate::sea::disturbance::{CurrentConfig, CurrentVariation, DisturbanceConfig, WindConfig};
use crate::vessel::sensor::SensorConfig;
use crate::vessel::{KNOT, VesselPreset};

/// One nautical mile (m).
const NM: f64 = 1852.0;

/// Most target ships a generator places.
pub const MAX_SHIPS: usize = 1024;

/// Names of the families, as [`generate_by_name`] takes them.
pub const FAMILIES: &[&str] = &[
    "head_on",
    "crossing_give_way",
    "crossing_stand_on",
    "overtaking",
    "overtaken",
    "multi_ship",
    "harbour",
    "imazu",
    "mixed",
];

/// The suffix of a family name that selects the rough variant.
pub const ROUGH_SUFFIX: &str = "_rough";

/// A scenario family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Rule 14, one target.
    HeadOn,
    /// Rules 15-16, one target on the starboard side.
    CrossingGiveWay,
    /// Rules 15, 17, one target on the port side.
    CrossingStandOn,
    /// Rule 13, own ship overtakes one target.
    Overtaking,
    /// Rule 13, one target overtakes own ship.
    Overtaken,
    /// N random ships.
    MultiShip,
    /// Breakwaters, a narrow passage, buoys and traffic.
    Harbour,
    /// The 22 Imazu problems.
    Imazu,
    /// The training mixture.
    Mixed,
}

impl Family {
    /// Every family, in the order of [`FAMILIES`].
    pub const ALL: [Family; 9] = [
        Family::HeadOn,
        Family::CrossingGiveWay,
        Family::CrossingStandOn,
        Family::Overtaking,
        Family::Overtaken,
        Family::MultiShip,
        Family::Harbour,
        Family::Imazu,
        Family::Mixed,
    ];

    /// The family's name.
    pub fn name(self) -> &'static str {
        FAMILIES[Self::ALL.iter().position(|f| *f == self).unwrap_or(0)]
    }

    /// The family of a name in [`FAMILIES`].
    pub fn from_name(name: &str) -> Option<Self> {
        FAMILIES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
    }

    /// The encounter own ship has with the designed target (target 0) at the start, for the
    /// single-encounter families.
    pub fn encounter(self) -> Option<Encounter> {
        match self {
            Family::HeadOn => Some(Encounter::HeadOn),
            Family::CrossingGiveWay => Some(Encounter::CrossingGiveWay),
            Family::CrossingStandOn => Some(Encounter::CrossingStandOn),
            Family::Overtaking => Some(Encounter::Overtaking),
            Family::Overtaken => Some(Encounter::Overtaken),
            _ => None,
        }
    }
}

/// How the moving targets of a generated scenario behave.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetBehaviour {
    /// Constant course and speed.
    #[default]
    ConstantVelocity,
    /// COLREG-compliant avoidance with HIVO.
    Colreg,
    /// Per target: 40 % constant velocity, 40 % COLREG-compliant, 10 % ignoring own ship,
    /// 10 % turning the wrong way.
    Mixed,
    /// Rogue: holds course and speed, then turns onto a collision course with own ship at a
    /// moment drawn per target, uniform in the first quarter of the time limit past its
    /// first twentieth (for the encounter families, between a fifth of the meeting time and
    /// the meeting time).
    Rogue,
}

/// Generator parameters; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FamilyParams {
    /// Target ships of `multi_ship` (1..=[`MAX_SHIPS`], default 8).
    pub n_ships: usize,
    /// Imazu case 1..=22 (absent: drawn from the seed).
    pub imazu_case: Option<u8>,
    /// The rough variant: noisy sensor, current and wind.
    pub rough: bool,
    /// Behaviour of the moving targets.
    pub behaviour: TargetBehaviour,
    /// Own ship's preset, `"usv"` or `"large_ship"`; targets use the same.
    pub own_preset: String,
}

impl Default for FamilyParams {
    fn default() -> Self {
        Self {
            n_ships: 8,
            imazu_case: None,
            rough: false,
            behaviour: TargetBehaviour::ConstantVelocity,
            own_preset: "usv".into(),
        }
    }
}

impl FamilyParams {
    /// Checks every field; the error names it under `params`.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if !(1..=MAX_SHIPS).contains(&self.n_ships) {
            return Err(ScenarioError::new(
                "params.n_ships",
                format!("must be in 1..={MAX_SHIPS}, found {}", self.n_ships),
            ));
        }
        if let Some(c) = self.imazu_case
            && !(1..=22).contains(&c)
        {
            return Err(ScenarioError::new(
                "params.imazu_case",
                format!("must be in 1..=22, found {c}"),
            ));
        }
        if VesselPreset::named(&self.own_preset).is_none() {
            return Err(ScenarioError::new(
                "params.own_preset",
                format!(
                    "unknown preset {:?}; expected one of {:?}",
                    self.own_preset,
                    VesselPreset::NAMES
                ),
            ));
        }
        Ok(())
    }
}

/// Weights of the `mixed` family (they sum to 1).
pub const MIXED_WEIGHTS: [(Family, f64); 8] = [
    (Family::HeadOn, 0.12),
    (Family::CrossingGiveWay, 0.14),
    (Family::CrossingStandOn, 0.14),
    (Family::Overtaking, 0.08),
    (Family::Overtaken, 0.08),
    (Family::MultiShip, 0.24),
    (Family::Harbour, 0.12),
    (Family::Imazu, 0.08),
];

/// Generates a family's scenario. Errors only for invalid parameters.
pub fn generate(
    family: Family,
    seed: u64,
    params: &FamilyParams,
) -> Result<Scenario, ScenarioError> {
    params.validate()?;
    let scale = PresetScale::of(&params.own_preset);
    let mut g = ScenarioBuilder {
        rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        scale: &scale,
    };
    let mut layout = match family {
        Family::HeadOn
        | Family::CrossingGiveWay
        | Family::CrossingStandOn
        | Family::Overtaking
        | Family::Overtaken => g.encounter(family),
        Family::MultiShip => g.multi_ship(params.n_ships)?,
        Family::Harbour => g.harbour(),
        Family::Imazu => {
            let case = params
                .imazu_case
                .unwrap_or_else(|| g.rng.random_range(1..=22u8));
            g.imazu(case)
        }
        Family::Mixed => return mixed(seed, params),
    };
    // Behaviours and disturbances draw from their own streams, so the geometry of a seed is the
    // same whatever the options.
    let mut behaviour_rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5851_f42d_4c95_7f2d);
    for t in &mut layout.targets {
        if t.behaviour == Behaviour::ConstantVelocity {
            t.behaviour = pick_behaviour(params.behaviour, layout.time_limit, &mut behaviour_rng);
        }
    }
    let (disturbances, sensor) = if params.rough {
        rough(
            &scale,
            &mut Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x1405_7b7e_f767_814f),
        )
    } else {
        (DisturbanceConfig::default(), SensorConfig::default())
    };
    let suffix = if params.rough { " rough" } else { "" };
    let scenario = Scenario {
        name: format!("{}{} seed {seed}{suffix}", family.name(), layout.detail),
        family: Some(family.name().into()),
        seed: Some(seed),
        own_ship: layout.own,
        agents: Vec::new(),
        targets: layout.targets,
        obstacles: layout.obstacles,
        disturbances,
        sensor,
        colreg: scale.colreg,
        time_limit: layout.time_limit,
        dt: scale.dt,
        bounds: Some(layout.bounds),
    };
    scenario.validate()?;
    Ok(scenario)
}

/// [`generate`] by name: a name of [`FAMILIES`], optionally with [`ROUGH_SUFFIX`].
pub fn generate_by_name(
    name: &str,
    seed: u64,
    params: &FamilyParams,
) -> Result<Scenario, ScenarioError> {
    let (base, rough) = match name.strip_suffix(ROUGH_SUFFIX) {
        Some(base) if Family::from_name(base).is_some() => (base, true),
        _ => (name, false),
    };
    let family = Family::from_name(base).ok_or_else(|| {
        ScenarioError::new(
            "family",
            format!(
                "unknown family {name:?}; expected one of {FAMILIES:?}, optionally with the \
                 suffix {ROUGH_SUFFIX:?}"
            ),
        )
    })?;
    if rough {
        let params = FamilyParams {
            rough: true,
            ..params.clone()
        };
        generate(family, seed, &params)
    } else {
        generate(family, seed, params)
    }
}

fn mixed(seed: u64, params: &FamilyParams) -> Result<Scenario, ScenarioError> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x2545_f491_4f6c_dd1d);
    let u: f64 = rng.random();
    let mut acc = 0.0;
    let mut family = MIXED_WEIGHTS[MIXED_WEIGHTS.len() - 1].0;
    for (f, w) in MIXED_WEIGHTS {
        acc += w;
        if u < acc {
            family = f;
            break;
        }
    }
    let mut s = generate(family, rng.random(), params)?;
    s.name = format!("mixed seed {seed}: {}", s.name);
    s.family = Some(Family::Mixed.name().into());
    s.seed = Some(seed);
    Ok(s)
}

fn pick_behaviour(
    kind: TargetBehaviour,
    time_limit: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> Behaviour {
    let colreg = Behaviour::Colreg {
        cone: AvoidanceCone::Hivo,
        horizon: None,
        waypoints: Vec::new(),
    };
    match kind {
        TargetBehaviour::ConstantVelocity => Behaviour::ConstantVelocity,
        TargetBehaviour::Colreg => colreg,
        TargetBehaviour::Rogue => Behaviour::Rogue {
            turn_at: rng.random_range(0.05..=0.25) * time_limit,
        },
        TargetBehaviour::Mixed => {
            let u: f64 = rng.random();
            if u < 0.4 {
                Behaviour::ConstantVelocity
            } else if u < 0.8 {
                colreg
            } else if u < 0.9 {
                Behaviour::NonCompliant {
                    mode: NonCompliance::Ignore,
                }
            } else {
                Behaviour::NonCompliant {
                    mode: NonCompliance::WrongWay,
                }
            }
        }
    }
}

fn rough(scale: &PresetScale, rng: &mut Xoshiro256PlusPlus) -> (DisturbanceConfig, SensorConfig) {
    let current =
        unit(rng.random_range(0.0..TAU)) * rng.random_range(scale.current.0..=scale.current.1);
    let amplitude = 0.25 * current.norm();
    let wind_speed = rng.random_range(2.0..=12.0);
    let wind = unit(rng.random_range(0.0..TAU)) * wind_speed;
    let disturbances = DisturbanceConfig {
        current: CurrentConfig {
            velocity: [current.x, current.y],
            variation: CurrentVariation::Sinusoid {
                amplitude: [amplitude, amplitude],
                period: rng.random_range(600.0..=1800.0),
            },
        },
        wind: WindConfig {
            velocity: [wind.x, wind.y],
            leeway: scale.leeway,
            gust_sigma: 0.15 * wind_speed,
            ..WindConfig::default()
        },
    };
    let sensor = SensorConfig {
        range: Some(scale.sensor_range),
        ..SensorConfig::rough()
    };
    (disturbances, sensor)
}

/// The numbers that differ between own-ship presets (see the module docs).
struct PresetScale {
    preset: &'static str,
    length: f64,
    collision_radius: f64,
    speed: (f64, f64),
    overtaken_own: (f64, f64),
    meet_time: (f64, f64),
    imazu_speed: f64,
    imazu_time: f64,
    colreg: ColregConfig,
    goal_radius: f64,
    dt: f64,
    margin: f64,
    current: (f64, f64),
    leeway: f64,
    sensor_range: f64,
}

impl PresetScale {
    fn of(preset: &str) -> Self {
        if preset == "large_ship" {
            let p = VesselPreset::large_ship();
            Self {
                preset: "large_ship",
                length: p.length,
                collision_radius: p.collision_radius(),
                speed: (5.0, 8.0),
                overtaken_own: (3.5, 4.3),
                meet_time: (600.0, 1500.0),
                imazu_speed: 15.0 * KNOT,
                imazu_time: 1440.0,
                colreg: ColregConfig::large_ship(),
                goal_radius: 300.0,
                dt: 5.0,
                margin: 3000.0,
                current: (0.2, 1.0),
                leeway: 0.01,
                sensor_range: 12.0 * NM,
            }
        } else {
            let p = VesselPreset::usv();
            Self {
                preset: "usv",
                length: p.length,
                collision_radius: p.collision_radius(),
                speed: (2.0, 4.0),
                overtaken_own: (1.5, 2.5),
                meet_time: (80.0, 160.0),
                imazu_speed: 3.0,
                imazu_time: 100.0,
                colreg: ColregConfig::default(),
                goal_radius: 10.0,
                dt: 1.0,
                margin: 200.0,
                current: (0.1, 0.5),
                leeway: 0.03,
                sensor_range: 1500.0,
            }
        }
    }

    /// Harbour dimensions are given for the USV and scaled by own ship's length.
    fn harbour_factor(&self) -> f64 {
        self.length / VesselPreset::usv().length
    }
}

/// What a generator lays out; [`generate`] adds the options.
struct Layout {
    own: OwnShipSpec,
    targets: Vec<TargetSpec>,
    obstacles: Vec<StaticObstacle>,
    time_limit: f64,
    bounds: Bounds,
    detail: String,
}

/// A family's scenario in the making: the seeded draws and the own-ship preset's scale.
struct ScenarioBuilder<'a> {
    rng: Xoshiro256PlusPlus,
    scale: &'a PresetScale,
}

/// A position as the scenario schema holds it.
fn to_point(v: Vec2) -> [f64; 2] {
    [v.x, v.y]
}

fn ship(
    scale: &PresetScale,
    id: Option<u32>,
    position: Vec2,
    heading: f64,
    speed: f64,
) -> ShipSpec {
    ShipSpec {
        id,
        name: None,
        preset: scale.preset.into(),
        custom: None,
        length: None,
        beam: None,
        position: to_point(position),
        heading,
        speed,
    }
}

/// Where a target with velocity `v_target` starts so that it meets own ship (at `own`, with
/// `v_own`) after `t`, shifted by `offset` perpendicular to the relative velocity: then
/// `TCPA = t` and `DCPA = |offset|`.
fn meeting_start(own: Vec2, v_own: Vec2, v_target: Vec2, t: f64, offset: f64) -> Vec2 {
    let rel = v_own - v_target;
    let n = rel.norm();
    let normal = if n > 1e-9 {
        Vec2::new(-rel.y, rel.x) / n
    } else {
        Vec2::new(1.0, 0.0)
    };
    own + rel * t + normal * offset
}

/// The box around `points`, `margin` wider on every side.
fn bounds_around(points: &[Vec2], margin: f64) -> Bounds {
    let mut min = [f64::INFINITY; 2];
    let mut max = [f64::NEG_INFINITY; 2];
    for p in points {
        min = [min[0].min(p.x), min[1].min(p.y)];
        max = [max[0].max(p.x), max[1].max(p.y)];
    }
    Bounds {
        min: [min[0] - margin, min[1] - margin],
        max: [max[0] + margin, max[1] + margin],
    }
}

fn deg(x: f64) -> f64 {
    x.to_radians()
}

impl ScenarioBuilder<'_> {
    fn uniform(&mut self, range: (f64, f64)) -> f64 {
        self.rng.random_range(range.0..=range.1)
    }
}
