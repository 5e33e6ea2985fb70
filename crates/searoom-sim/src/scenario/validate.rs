//! [`Scenario::validate`]: every field within its range, and no two bodies in collision at
//! the start; the error names the field path.

use super::{Behaviour, OwnShipSpec, Scenario, ScenarioError, ShipSpec, StaticObstacle};
use crate::Vec2;
use crate::bounds::{
    MAX_DURATION, MAX_HEADING, MAX_INTERVAL, MAX_RANGE, MAX_SIZE, MAX_SPEED, MAX_SUBSTEPS,
    MIN_INTERVAL,
};
use crate::error::SimError;
use crate::vessel::VesselPreset;

pub(super) fn check(
    path: impl FnOnce() -> String,
    ok: bool,
    reason: &str,
) -> Result<(), ScenarioError> {
    if ok {
        Ok(())
    } else {
        Err(ScenarioError::new(path(), reason))
    }
}

/// Largest coordinate magnitude accepted (m): far beyond any harbour, and small enough that
/// differences and squared ranges of positions stay finite.
pub const MAX_COORDINATE: f64 = 1e7;

/// Most discs a disc chain may lay (its polyline length over its radius).
pub const MAX_CHAIN_DISCS: f64 = 100_000.0;

/// Most target ships of a scenario (as many as a `multi_ship` family draws): the start check
/// and the encounter bookkeeping are quadratic in them.
pub const MAX_TARGETS: usize = 1024;

/// Most static obstacles of a scenario, and most points of one polyline or polygon.
pub const MAX_OBSTACLES: usize = 10_000;

fn coord(p: [f64; 2]) -> bool {
    p.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE)
}

fn pos(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

fn size(x: f64) -> bool {
    pos(x) && x <= MAX_SIZE
}

const DURATION: &str = "must be finite, > 0 and at most 1e6 s";
const RANGE: &str = "must be finite, > 0 and at most 1e8 m";
const SIZE: &str = "must be finite, > 0 and at most 1e5 m";
const COORDINATE: &str = "must be finite and within 1e7 m of the origin";

/// A field error of the configuration structs, placed under `prefix`. Their field names are
/// dotted from the struct (`current.velocity[0]`), some already carry the prefix
/// (`sensor.range`).
fn nested(prefix: &str, e: SimError) -> ScenarioError {
    match e {
        SimError::Invalid { field, reason } => {
            let field = field
                .strip_prefix(prefix)
                .and_then(|f| f.strip_prefix('.'))
                .unwrap_or(field);
            ScenarioError::new(format!("{prefix}.{field}"), reason)
        }
        SimError::Geometry(g) => ScenarioError::new(prefix, g.to_string()),
    }
}

impl ShipSpec {
    /// The ship's parameters: the named (or custom) preset with the size overrides applied.
    pub fn resolve_preset(&self, path: &str) -> Result<VesselPreset, ScenarioError> {
        let mut preset = match (self.preset.as_str(), &self.custom) {
            ("custom", Some(c)) => *c,
            ("custom", None) => {
                return Err(ScenarioError::new(
                    format!("{path}.custom"),
                    "required when preset is \"custom\"",
                ));
            }
            (name, None) => VesselPreset::named(name).ok_or_else(|| {
                ScenarioError::new(
                    format!("{path}.preset"),
                    format!(
                        "unknown preset {name:?}; expected one of {:?} or \"custom\"",
                        VesselPreset::NAMES
                    ),
                )
            })?,
            (_, Some(_)) => {
                return Err(ScenarioError::new(
                    format!("{path}.custom"),
                    "only allowed when preset is \"custom\"",
                ));
            }
        };
        if let Some(l) = self.length {
            check(|| format!("{path}.length"), size(l), SIZE)?;
            preset.length = l;
        }
        if let Some(b) = self.beam {
            check(|| format!("{path}.beam"), size(b), SIZE)?;
            preset.beam = b;
        }
        preset
            .validate()
            .map_err(|e| nested(&format!("{path}.custom"), e))?;
        Ok(preset)
    }

    fn validate(&self, path: &str, dt: f64) -> Result<VesselPreset, ScenarioError> {
        let preset = self.resolve_preset(path)?;
        check(
            || format!("{path}.custom.substep"),
            dt / preset.substep <= MAX_SUBSTEPS,
            "too small for dt: more than 1e5 sub-steps per decision interval",
        )?;
        check(
            || format!("{path}.position"),
            coord(self.position),
            COORDINATE,
        )?;
        check(
            || format!("{path}.heading"),
            self.heading.abs() <= MAX_HEADING,
            "must be finite and within 1e3 rad in magnitude",
        )?;
        check(
            || format!("{path}.speed"),
            self.speed.is_finite() && self.speed >= 0.0 && self.speed <= preset.speed_max,
            "must be finite, >= 0 and at most the preset's speed_max",
        )?;
        Ok(preset)
    }

    /// Initial position as a vector.
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.position[0], self.position[1])
    }
}

fn validate_points(path: &str, points: &[[f64; 2]], min: usize) -> Result<(), ScenarioError> {
    check(
        || path.to_string(),
        points.len() >= min,
        &format!("needs at least {min} point(s)"),
    )?;
    check(
        || path.to_string(),
        points.len() <= MAX_OBSTACLES,
        "at most 10000 points",
    )?;
    for (i, p) in points.iter().enumerate() {
        check(|| format!("{path}[{i}]"), coord(*p), COORDINATE)?;
    }
    Ok(())
}

impl Behaviour {
    fn validate(&self, path: &str) -> Result<(), ScenarioError> {
        match self {
            Behaviour::ConstantVelocity | Behaviour::Anchored | Behaviour::NonCompliant { .. } => {
                Ok(())
            }
            Behaviour::Rogue { turn_at } => check(
                || format!("{path}.turn_at"),
                turn_at.is_finite() && *turn_at >= 0.0 && *turn_at <= MAX_DURATION,
                "must be finite, >= 0 and at most 1e6 s",
            ),
            Behaviour::Waypoints {
                waypoints,
                speed,
                lookahead,
                ..
            } => {
                validate_points(&format!("{path}.waypoints"), waypoints, 1)?;
                if let Some(s) = speed {
                    check(
                        || format!("{path}.speed"),
                        pos(*s) && *s <= MAX_SPEED,
                        "must be finite, > 0 and at most 100 m/s",
                    )?;
                }
                if let Some(l) = lookahead {
                    check(
                        || format!("{path}.lookahead"),
                        pos(*l) && *l <= MAX_RANGE,
                        RANGE,
                    )?;
                }
                Ok(())
            }
            Behaviour::Colreg {
                horizon, waypoints, ..
            } => {
                if let Some(h) = horizon {
                    check(
                        || format!("{path}.horizon"),
                        pos(*h) && *h <= MAX_DURATION,
                        DURATION,
                    )?;
                }
                validate_points(&format!("{path}.waypoints"), waypoints, 0)
            }
        }
    }
}

impl StaticObstacle {
    fn validate(&self, path: &str) -> Result<(), ScenarioError> {
        match self {
            StaticObstacle::Disc { center, radius } => {
                check(|| format!("{path}.center"), coord(*center), COORDINATE)?;
                check(|| format!("{path}.radius"), size(*radius), SIZE)
            }
            StaticObstacle::DiscChain { points, radius } => {
                validate_points(&format!("{path}.points"), points, 1)?;
                check(|| format!("{path}.radius"), size(*radius), SIZE)?;
                check(
                    || format!("{path}.radius"),
                    self.laid_discs() <= MAX_CHAIN_DISCS,
                    "too small for the chain's length: it would lay more than 100000 discs",
                )
            }
            StaticObstacle::Polygon { vertices } => {
                validate_points(&format!("{path}.vertices"), vertices, 3)?;
                check(
                    || format!("{path}.vertices"),
                    is_convex_ccw(vertices),
                    "must be a convex polygon with counter-clockwise vertices",
                )
            }
        }
    }

    /// About how many discs a disc chain lays (its length over its radius; 0 for the others).
    fn laid_discs(&self) -> f64 {
        match self {
            StaticObstacle::DiscChain { points, radius } => {
                let length: f64 = points
                    .windows(2)
                    .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                    .sum();
                length / radius
            }
            _ => 0.0,
        }
    }
}

/// Every turn to the left, and one turn in all: a star whose every turn is left winds more
/// than once and is not convex.
fn is_convex_ccw(vertices: &[[f64; 2]]) -> bool {
    let n = vertices.len();
    let v = |i: usize| Vec2::new(vertices[i % n][0], vertices[i % n][1]);
    let mut turning = 0.0;
    for i in 0..n {
        let (a, b, c) = (v(i), v(i + 1), v(i + 2));
        let (e1, e2) = (b - a, c - b);
        let cross = e1.x * e2.y - e1.y * e2.x;
        if cross.is_nan() || cross <= 0.0 {
            return false;
        }
        turning += cross.atan2(e1.dot(&e2));
    }
    (turning - std::f64::consts::TAU).abs() < 1e-6
}

/// Most learning ships in one scenario (own ship and `agents`).
pub const MAX_AGENTS: usize = 256;

/// A learning ship's checks (own ship or an agent): its ship, its goal and goal radius, and a
/// start outside the goal disc (which would reach the goal on the first step).
fn validate_learner(
    spec: &OwnShipSpec,
    path: &str,
    dt: f64,
) -> Result<VesselPreset, ScenarioError> {
    let preset = spec.ship.validate(&format!("{path}.ship"), dt)?;
    check(|| format!("{path}.goal"), coord(spec.goal), COORDINATE)?;
    check(
        || format!("{path}.goal_radius"),
        pos(spec.goal_radius) && spec.goal_radius <= MAX_RANGE,
        RANGE,
    )?;
    let start = spec.ship.position();
    check(
        || format!("{path}.goal"),
        (Vec2::new(spec.goal[0], spec.goal[1]) - start).norm() > spec.goal_radius,
        &format!("must lie farther than goal_radius from {path}.ship.position"),
    )?;
    Ok(preset)
}

impl Scenario {
    /// Checks every field and that no two bodies start in collision; the error names the first
    /// bad field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check(
            || "time_limit".into(),
            pos(self.time_limit) && self.time_limit <= MAX_DURATION,
            DURATION,
        )?;
        check(
            || "dt".into(),
            (MIN_INTERVAL..=MAX_INTERVAL).contains(&self.dt),
            "must be in [1e-3, 3600] s",
        )?;
        check(
            || "dt".into(),
            self.dt <= self.time_limit,
            "must not exceed time_limit",
        )?;
        let own = validate_learner(&self.own_ship, "own_ship", self.dt)?;
        if let Some(b) = &self.bounds {
            check(|| "bounds.min".into(), coord(b.min), COORDINATE)?;
            check(|| "bounds.max".into(), coord(b.max), COORDINATE)?;
            check(
                || "bounds".into(),
                b.min[0] < b.max[0] && b.min[1] < b.max[1],
                "min must be south-west of max",
            )?;
            check(
                || "own_ship.ship.position".into(),
                b.contains(self.own_ship.ship.position()),
                "must lie inside bounds",
            )?;
            for (i, a) in self.agents.iter().enumerate() {
                check(
                    || format!("agents[{i}].ship.position"),
                    b.contains(a.ship.position()),
                    "must lie inside bounds",
                )?;
            }
        }
        self.disturbances
            .validate()
            .map_err(|e| nested("disturbances", e))?;
        self.sensor.validate().map_err(|e| nested("sensor", e))?;
        self.colreg.validate().map_err(|e| nested("colreg", e))?;

        check(
            || "targets".into(),
            self.targets.len() <= MAX_TARGETS,
            "at most 1024 target ships",
        )?;
        check(
            || "obstacles".into(),
            self.obstacles.len() <= MAX_OBSTACLES,
            "at most 10000 obstacles",
        )?;
        check(
            || "agents".into(),
            self.agents.len() < MAX_AGENTS,
            "at most 255 agents besides own_ship",
        )?;
        let mut discs = Vec::with_capacity(self.targets.len() + self.agents.len() + 1);
        discs.push((
            "own_ship".to_string(),
            self.own_ship.ship.position(),
            own.collision_radius(),
        ));
        let mut ids = std::collections::BTreeSet::new();
        // Ids of the learning ships are checked only where there are several.
        if let (Some(id), false) = (self.own_ship.ship.id, self.agents.is_empty()) {
            ids.insert(id);
        }
        for (i, a) in self.agents.iter().enumerate() {
            let path = format!("agents[{i}]");
            let preset = validate_learner(a, &path, self.dt)?;
            if let Some(id) = a.ship.id {
                check(|| format!("{path}.ship.id"), ids.insert(id), "duplicate id")?;
            }
            discs.push((path, a.ship.position(), preset.collision_radius()));
        }
        for (i, t) in self.targets.iter().enumerate() {
            let path = format!("targets[{i}]");
            let preset = t.ship.validate(&format!("{path}.ship"), self.dt)?;
            t.behaviour.validate(&format!("{path}.behaviour"))?;
            if let Some(id) = t.ship.id {
                check(|| format!("{path}.ship.id"), ids.insert(id), "duplicate id")?;
            }
            discs.push((path, t.ship.position(), preset.collision_radius()));
        }
        let goals: Vec<(String, Vec2)> = std::iter::once(&self.own_ship)
            .chain(&self.agents)
            .enumerate()
            .map(|(i, a)| {
                let path = match i {
                    0 => "own_ship.goal".to_string(),
                    i => format!("agents[{}].goal", i - 1),
                };
                (path, Vec2::new(a.goal[0], a.goal[1]))
            })
            .collect();
        let mut laid = 0.0;
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate(&format!("obstacles[{i}]"))?;
            laid += o.laid_discs();
            check(
                || "obstacles".into(),
                laid <= MAX_CHAIN_DISCS,
                "the disc chains would lay more than 100000 discs in all",
            )?;
            for (path, goal) in &goals {
                check(
                    || path.clone(),
                    o.signed_distance(*goal) > 0.0,
                    &format!("lies inside obstacles[{i}]"),
                )?;
            }
        }
        for (a, (name_a, pa, ra)) in discs.iter().enumerate() {
            for (name_b, pb, rb) in &discs[a + 1..] {
                if (pb - pa).norm() < ra + rb {
                    return Err(ScenarioError::new(
                        format!("{name_b}.ship.position"),
                        format!("starts in collision with {name_a}"),
                    ));
                }
            }
            for (j, o) in self.obstacles.iter().enumerate() {
                if o.signed_distance(*pa) < *ra {
                    let field = if a == 0 {
                        "own_ship.ship.position".into()
                    } else {
                        format!("{name_a}.ship.position")
                    };
                    return Err(ScenarioError::new(
                        field,
                        format!("starts in collision with obstacles[{j}]"),
                    ));
                }
            }
        }
        Ok(())
    }
}
