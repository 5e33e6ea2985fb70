//! What one picture shows, decoupled from the simulator: a [`Frame`] can be filled from a
//! [`World`] or built by hand (tests, logs replayed from disk).

use std::collections::TryReserveError;

use searoom_geometry::{ConeKind, Disc, Vcs, VelocityObstacle};
use searoom_sim::{Encounter, ShipRole, Vec2, World};

/// Own ship or a target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The ship the policy commands.
    Own,
    /// Any other ship.
    Target,
}

/// One ship as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShipView {
    /// Scenario id (keys the trail).
    pub id: u32,
    /// Own ship or target.
    pub role: Role,
    /// Position (m, east/north).
    pub position: Vec2,
    /// Heading (rad, counter-clockwise from east).
    pub heading: f64,
    /// Length overall (m).
    pub length: f64,
    /// Beam (m).
    pub beam: f64,
    /// Safety-disc radius (m).
    pub radius: f64,
    /// Velocity over ground (m/s).
    pub velocity: Vec2,
    /// Own ship's encounter role with this target (`None` for own ship and unengaged ships).
    pub encounter: Encounter,
}

/// Short label of an encounter role, or `None` when there is nothing to say.
pub fn encounter_label(e: Encounter) -> Option<&'static str> {
    match e {
        Encounter::None => None,
        Encounter::HeadOn => Some("head-on"),
        Encounter::CrossingGiveWay => Some("give-way"),
        Encounter::CrossingStandOn => Some("stand-on"),
        Encounter::Overtaking => Some("overtaking"),
        Encounter::Overtaken => Some("overtaken"),
    }
}

/// Most positions per ship a user may ask trails to keep (the bindings check it): more than a
/// day of 1 s steps.
pub const MAX_TRAIL: usize = 100_000;

/// Positions reserved for a trail when its ship is first seen; a longer ring grows as it fills,
/// so a long capacity costs memory only as an episode lasts.
const FIRST_RESERVE: usize = 1024;

/// Past positions of every ship, each in a ring buffer of fixed capacity.
#[derive(Debug, Clone, PartialEq)]
pub struct Trails {
    capacity: usize,
    trails: Vec<Trail>,
}

#[derive(Debug, Clone, PartialEq)]
struct Trail {
    id: u32,
    points: Vec<Vec2>,
    /// Index of the oldest point once the buffer is full.
    head: usize,
}

impl Trails {
    /// Trails keeping the last `capacity` positions of each ship (at least 2). Memory follows
    /// the positions recorded, not `capacity`; a binding taking it from a user bounds it by
    /// [`MAX_TRAIL`].
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity: capacity.max(2),
            trails: Vec::new(),
        }
    }

    /// Positions kept per ship.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Forgets every trail (a new episode); keeps the buffers.
    pub fn clear(&mut self) {
        for t in &mut self.trails {
            t.points.clear();
            t.head = 0;
        }
    }

    /// Appends `position` to the trail of ship `id`. Allocates for a ship not seen before and
    /// while a ring longer than 1024 positions fills; an allocation that fails is an error,
    /// and the trail is left as it was.
    pub fn push(&mut self, id: u32, position: Vec2) -> Result<(), TryReserveError> {
        let cap = self.capacity;
        let k = match self.trails.iter().position(|t| t.id == id) {
            Some(k) => k,
            None => {
                let mut points = Vec::new();
                points.try_reserve_exact(cap.min(FIRST_RESERVE))?;
                self.trails.try_reserve(1)?;
                self.trails.push(Trail {
                    id,
                    points,
                    head: 0,
                });
                self.trails.len() - 1
            }
        };
        let t = &mut self.trails[k];
        if t.points.len() < cap {
            if t.points.len() == t.points.capacity() {
                let grow = t.points.len().min(cap - t.points.len());
                t.points.try_reserve_exact(grow.max(1))?;
            }
            t.points.push(position);
        } else {
            t.points[t.head] = position;
            t.head = (t.head + 1) % cap;
        }
        Ok(())
    }

    /// Appends every ship's present position (call once per step).
    pub fn record(&mut self, world: &World) -> Result<(), TryReserveError> {
        for s in world.ships() {
            self.push(s.id, s.state.position)?;
        }
        Ok(())
    }

    /// The trail of ship `id`, oldest first, as two slices (the ring's two halves).
    pub fn get(&self, id: u32) -> Option<(&[Vec2], &[Vec2])> {
        let t = self.trails.iter().find(|t| t.id == id)?;
        let (a, b) = t.points.split_at(t.head);
        Some((b, a))
    }

    /// Every trail as `(id, older half, newer half)`.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &[Vec2], &[Vec2])> {
        self.trails.iter().map(|t| {
            let (a, b) = t.points.split_at(t.head);
            (t.id, b, a)
        })
    }
}

/// The inset in velocity space: own VCS, the cones, the commanded and executed velocities.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VelocityPanel {
    /// Own ship's velocity change space (over ground).
    pub vcs: Option<Vcs>,
    /// Cones of the nearby ships (and whatever else the shield uses).
    pub cones: Vec<VelocityObstacle>,
    /// Own ship's present velocity over ground (m/s).
    pub own_velocity: Vec2,
    /// The velocity the policy asked for (m/s).
    pub commanded: Option<Vec2>,
    /// The velocity the shield executed (m/s).
    pub executed: Option<Vec2>,
}

/// Everything one picture shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Simulated time (s).
    pub time: f64,
    /// Own ship first (if any), then the targets.
    pub ships: Vec<ShipView>,
    /// Disc obstacles: buoys and the discs of every disc chain.
    pub discs: Vec<Disc>,
    /// Vertices of every polygon obstacle, back to back; see [`Frame::polygons`].
    pub polygon_vertices: Vec<Vec2>,
    /// `(start, len)` of each polygon in `polygon_vertices`.
    pub polygon_ranges: Vec<(usize, usize)>,
    /// Own ship's goal (position, radius).
    pub goal: Option<(Vec2, f64)>,
    /// The scenario's box, `(south-west, north-east)`, if it has one.
    pub bounds: Option<(Vec2, Vec2)>,
    /// Past positions.
    pub trails: Trails,
    /// The velocity inset.
    pub panel: VelocityPanel,
}

/// How [`Frame::update`] builds the panel's cones from the sensed contacts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeOptions {
    /// VO, IVO or HIVO.
    pub kind: ConeKind,
    /// Time horizon (s, `inf` for untruncated cones).
    pub horizon: f64,
    /// Contacts farther than this from own ship get no cone (m).
    pub range: f64,
}

impl Default for ConeOptions {
    fn default() -> Self {
        Self {
            kind: ConeKind::Hivo,
            horizon: 60.0,
            range: 1500.0,
        }
    }
}

impl Default for Frame {
    fn default() -> Self {
        Self::new(200)
    }
}

impl Frame {
    /// An empty frame whose trails keep `trail_capacity` positions per ship (see [`Trails::new`]).
    pub fn new(trail_capacity: usize) -> Self {
        Self {
            time: 0.0,
            ships: Vec::new(),
            discs: Vec::new(),
            polygon_vertices: Vec::new(),
            polygon_ranges: Vec::new(),
            goal: None,
            bounds: None,
            trails: Trails::new(trail_capacity),
            panel: VelocityPanel::default(),
        }
    }

    /// A frame of `world` now (empty trails; see [`Frame::update`]).
    pub fn from_world(world: &World, cones: &ConeOptions, trail_capacity: usize) -> Self {
        let mut f = Self::new(trail_capacity);
        f.update(world, cones);
        f
    }

    /// Refills everything but the trails and the commanded/executed velocities from `world`,
    /// reusing the buffers. Cones come from what own ship senses (`World::contacts`), with the
    /// combined radius of the two hulls.
    pub fn update(&mut self, world: &World, opts: &ConeOptions) {
        self.time = world.time();
        let pairs = world.events().pairs();
        self.ships.clear();
        // Sized for every ship and contact at once, so that later updates reuse the buffers.
        self.ships.reserve(world.ships().len());
        for (i, s) in world.ships().iter().enumerate() {
            let encounter = if i == 0 {
                Encounter::None
            } else {
                // Pairs come in target order; search only if that ever changes.
                pairs
                    .get(i - 1)
                    .filter(|p| p.index == i - 1)
                    .or_else(|| pairs.iter().find(|p| p.index == i - 1))
                    .map_or(Encounter::None, |p| p.encounter)
            };
            self.ships.push(ShipView {
                id: s.id,
                role: match s.role {
                    ShipRole::Own => Role::Own,
                    ShipRole::Target(_) | ShipRole::Agent => Role::Target,
                },
                position: s.state.position,
                heading: s.state.heading,
                length: s.preset.length,
                beam: s.preset.beam,
                radius: s.radius,
                velocity: s.velocity,
                encounter,
            });
        }
        let obs = world.obstacles();
        self.discs.clear();
        self.discs
            .extend(obs.outline_discs().iter().map(|d| d.disc));
        self.polygon_vertices.clear();
        self.polygon_ranges.clear();
        for (_, vs) in obs.polygons() {
            self.polygon_ranges
                .push((self.polygon_vertices.len(), vs.len()));
            self.polygon_vertices.extend_from_slice(vs);
        }
        self.goal = Some(world.goal());
        self.bounds = world
            .bounds()
            .map(|b| (Vec2::new(b.min[0], b.min[1]), Vec2::new(b.max[0], b.max[1])));

        let own = world.own();
        self.panel.vcs = world.own_vcs().ok();
        self.panel.own_velocity = own.velocity;
        self.panel.cones.clear();
        self.panel.cones.reserve(world.targets().len());
        let targets = world.targets();
        for c in world.contacts() {
            let p = c.position - own.state.position;
            let Some(t) = targets.get(c.index) else {
                continue;
            };
            if p.norm() > opts.range {
                continue;
            }
            let r = own.radius + t.radius;
            if let Ok(vo) =
                VelocityObstacle::new(opts.kind, p, own.velocity, c.velocity, r, opts.horizon)
            {
                self.panel.cones.push(vo);
            }
        }
    }

    /// The polygon obstacles' vertex lists.
    pub fn polygons(&self) -> impl Iterator<Item = &[Vec2]> {
        self.polygon_ranges
            .iter()
            .map(|&(s, n)| &self.polygon_vertices[s..s + n])
    }

    /// Own ship, if the frame has one.
    pub fn own(&self) -> Option<&ShipView> {
        self.ships.iter().find(|s| s.role == Role::Own)
    }
}
