//! Actions: the continuous and discrete action spaces and the velocity each action commands
//! inside own ship's VCS.

use serde::{Deserialize, Serialize};

use searoom_geometry::Vcs;

use super::EnvError;
use crate::Vec2;
use crate::angle::wrap_pi;

/// Which action space the environment takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionKind {
    /// `[a_speed, a_heading]` in `[-1, 1]^2`.
    #[default]
    Continuous,
    /// An index into [`DISCRETE_ACTIONS`].
    Discrete,
}

/// One action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// `[a_speed, a_heading]`, each in `[-1, 1]`.
    Continuous([f64; 2]),
    /// An index into [`DISCRETE_ACTIONS`].
    Discrete(usize),
}

impl Action {
    /// Checks the action against an environment taking `kind` actions, as [`Env::step`](super::Env::step) does;
    /// a batch checks every action this way before it steps any environment.
    pub fn validate(&self, kind: ActionKind) -> Result<(), EnvError> {
        match (kind, *self) {
            (ActionKind::Continuous, Action::Continuous(a)) => check_continuous(a),
            (ActionKind::Discrete, Action::Discrete(index)) => {
                if index < DISCRETE_ACTIONS.len() {
                    Ok(())
                } else {
                    Err(EnvError::UnknownDiscreteAction { index })
                }
            }
            (expected, _) => Err(EnvError::WrongActionKind { expected }),
        }
    }
}

fn check_continuous(action: [f64; 2]) -> Result<(), EnvError> {
    for (index, &a) in action.iter().enumerate() {
        if !a.is_finite() {
            return Err(EnvError::NonFiniteAction { index });
        }
        if !(-1.0..=1.0).contains(&a) {
            return Err(EnvError::ActionOutOfRange { index, value: a });
        }
    }
    Ok(())
}

/// A discrete manoeuvre: heading and speed relative to holding the present ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manoeuvre {
    /// Name.
    pub name: &'static str,
    /// Heading: `None` holds; `Some(f)` moves by `f` times the VCS half-width from the held
    /// heading (positive to port, counter-clockwise), clamped into the VCS.
    pub turn: Option<f64>,
    /// Speed: -1 the slowest reachable, 0 hold, +1 the fastest reachable.
    pub speed: i8,
}

const fn manoeuvre(name: &'static str, turn: Option<f64>, speed: i8) -> Manoeuvre {
    Manoeuvre { name, turn, speed }
}

/// The discrete action set. "Small" is a third of the reachable turn, "large" the whole of it
/// (the VCS edge); "faster" and "slower" the fastest and slowest reachable speed (hardest
/// braking: there is no separate stop, since the VCS bounds what one interval can shed).
pub const DISCRETE_ACTIONS: [Manoeuvre; 9] = [
    manoeuvre("hold", None, 0),
    manoeuvre("starboard_small", Some(-1.0 / 3.0), 0),
    manoeuvre("starboard_large", Some(-2.0), 0),
    manoeuvre("port_small", Some(1.0 / 3.0), 0),
    manoeuvre("port_large", Some(2.0), 0),
    manoeuvre("faster", None, 1),
    manoeuvre("slower", None, -1),
    manoeuvre("starboard_large_slower", Some(-2.0), -1),
    manoeuvre("port_large_slower", Some(2.0), -1),
];

/// The velocity over ground a continuous action commands in `vcs` (see the module docs).
pub fn continuous_velocity(vcs: &Vcs, action: [f64; 2]) -> Result<Vec2, EnvError> {
    check_continuous(action)?;
    let (lo, hi) = vcs.speed_range();
    // Written so that +-1 give the bounds exactly.
    let speed = 0.5 * ((1.0 - action[0]) * lo + (1.0 + action[0]) * hi);
    Ok(vcs.velocity(speed, action[1] * vcs.half_width()))
}

/// The velocity over ground a discrete action commands in `vcs`, for a ship at `heading` and
/// `speed` through the water.
pub fn discrete_velocity(
    vcs: &Vcs,
    heading: f64,
    speed: f64,
    index: usize,
) -> Result<Vec2, EnvError> {
    let m = DISCRETE_ACTIONS
        .get(index)
        .ok_or(EnvError::UnknownDiscreteAction { index })?;
    let (lo, hi) = vcs.speed_range();
    let hw = vcs.half_width();
    let hold = wrap_pi(heading - vcs.heading()).clamp(-hw, hw);
    let offset = match m.turn {
        None => hold,
        Some(f) => (hold + f * hw).clamp(-hw, hw),
    };
    let s = match m.speed {
        0 => speed.clamp(lo, hi),
        s if s > 0 => hi,
        _ => lo,
    };
    Ok(vcs.velocity(s, offset))
}
