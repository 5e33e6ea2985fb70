//! The true-state export: every ship and obstacle as flat arrays.

use super::{Env, EnvError, VelocityFilter, encounter_code, role_code};
use crate::colreg::Encounter;

/// The true state of every ship and obstacle, as flat arrays (ships: own ship first, then the
/// targets in scenario order).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnvState {
    /// Simulated time (s).
    pub time: f64,
    /// Scenario ids.
    pub ship_id: Vec<u32>,
    /// Codes of [`SHIP_ROLE_NAMES`](super::SHIP_ROLE_NAMES).
    pub ship_role: Vec<u8>,
    /// Own ship's held encounter role with each ship ([`encounter_code`]; 0 for own ship).
    pub ship_encounter: Vec<u8>,
    /// Position east (m).
    pub x: Vec<f64>,
    /// Position north (m).
    pub y: Vec<f64>,
    /// Heading (rad, ENU).
    pub heading: Vec<f64>,
    /// Speed through the water (m/s).
    pub speed: Vec<f64>,
    /// Yaw rate (rad/s, counter-clockwise positive).
    pub yaw_rate: Vec<f64>,
    /// Velocity over ground east (m/s).
    pub vx: Vec<f64>,
    /// Velocity over ground north (m/s).
    pub vy: Vec<f64>,
    /// Length overall (m).
    pub length: Vec<f64>,
    /// Beam (m).
    pub beam: Vec<f64>,
    /// Collision radius (m).
    pub radius: Vec<f64>,
    /// Outline discs (buoys and chain discs): the scenario obstacle each belongs to.
    pub disc_obstacle: Vec<u32>,
    /// Their centres east (m).
    pub disc_x: Vec<f64>,
    /// Their centres north (m).
    pub disc_y: Vec<f64>,
    /// Their radii (m).
    pub disc_radius: Vec<f64>,
    /// Polygon obstacles: the scenario obstacle of each.
    pub polygon_obstacle: Vec<u32>,
    /// Vertex offsets: polygon `i` has vertices `polygon_start[i]..polygon_start[i + 1]`.
    pub polygon_start: Vec<u32>,
    /// Vertices east (m).
    pub polygon_x: Vec<f64>,
    /// Vertices north (m).
    pub polygon_y: Vec<f64>,
}

impl<F: VelocityFilter> Env<F> {
    /// The true state of every ship and obstacle, written into `out` (its buffers reused).
    pub fn state_into(&self, out: &mut EnvState) -> Result<(), EnvError> {
        let world = self.world.as_ref().ok_or(EnvError::NotReset)?;
        out.time = world.time();
        macro_rules! fill {
            ($($field:ident),*) => { $(out.$field.clear();)* };
        }
        fill!(
            ship_id,
            ship_role,
            ship_encounter,
            x,
            y,
            heading,
            speed,
            yaw_rate,
            vx,
            vy,
            length,
            beam,
            radius,
            disc_obstacle,
            disc_x,
            disc_y,
            disc_radius,
            polygon_obstacle,
            polygon_start,
            polygon_x,
            polygon_y
        );
        let pairs = world.events().pairs();
        for (i, s) in world.ships().iter().enumerate() {
            out.ship_id.push(s.id);
            out.ship_role.push(role_code(s.role));
            let e = if i == 0 {
                Encounter::None
            } else {
                pairs.get(i - 1).map_or(Encounter::None, |p| p.encounter)
            };
            out.ship_encounter.push(encounter_code(e));
            out.x.push(s.state.position.x);
            out.y.push(s.state.position.y);
            out.heading.push(s.state.heading);
            out.speed.push(s.state.speed);
            out.yaw_rate.push(s.state.yaw_rate);
            out.vx.push(s.velocity.x);
            out.vy.push(s.velocity.y);
            out.length.push(s.preset.length);
            out.beam.push(s.preset.beam);
            out.radius.push(s.radius);
        }
        for d in world.obstacles().outline_discs() {
            out.disc_obstacle.push(d.obstacle as u32);
            out.disc_x.push(d.disc.center.x);
            out.disc_y.push(d.disc.center.y);
            out.disc_radius.push(d.disc.radius);
        }
        out.polygon_start.push(0);
        for (obstacle, vs) in world.obstacles().polygons() {
            out.polygon_obstacle.push(obstacle as u32);
            out.polygon_x.extend(vs.iter().map(|v| v.x));
            out.polygon_y.extend(vs.iter().map(|v| v.y));
            out.polygon_start.push(out.polygon_x.len() as u32);
        }
        Ok(())
    }

    /// [`Env::state_into`] into a new value.
    pub fn state(&self) -> Result<EnvState, EnvError> {
        let mut s = EnvState::default();
        self.state_into(&mut s)?;
        Ok(s)
    }
}
