//! Static obstacles as the world uses them: their true outlines for collision checks, and discs
//! for the shield's zero-velocity cones, both behind spatial indexes.
//!
//! Outlines (the truth):
//! - `disc`: the disc itself;
//! - `disc_chain`: the laid discs themselves: along each segment of the polyline, discs of
//!   `radius` centred at equal spacing of at most `radius` (the segment end points included), so
//!   a chain is a union of discs and needs no other shape;
//! - `polygon`: the convex polygon, by its signed distance.
//!
//! Shield discs (what a VO with zero velocity is built from): the disc, every disc of a chain,
//! and for a polygon a *covering chain* along its boundary: discs of radius
//! [`ObstacleConfig::polygon_disc_radius`] centred on the edges at most that radius apart. The
//! union of these discs contains the boundary band, so a velocity outside all of their cones
//! never enters the polygon (a ship cannot get inside without crossing the boundary). The cost is
//! a margin of up to one disc radius outward of the true edge; a single nearest-point disc would
//! be cheaper but does not stop a ship sliding along an edge into a corner.

use searoom_geometry::{Disc, polygon_signed_distance, segment_distance};
use serde::{Deserialize, Serialize};

use crate::Vec2;
use crate::sea::spatial::HashGrid;

/// A static obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StaticObstacle {
    /// A buoy, rock or pile.
    Disc {
        /// Centre (m).
        center: [f64; 2],
        /// Radius (m).
        radius: f64,
    },
    /// Discs of `radius` laid along the polyline `points`, at most `radius` apart.
    DiscChain {
        /// Polyline vertices (m).
        points: Vec<[f64; 2]>,
        /// Disc radius (m).
        radius: f64,
    },
    /// A convex polygon, vertices counter-clockwise.
    Polygon {
        /// Vertices (m).
        vertices: Vec<[f64; 2]>,
    },
}

impl StaticObstacle {
    /// Distance from `p` to the obstacle's outline (negative inside).
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        match self {
            StaticObstacle::Disc { center, radius } => (p - vec2(*center)).norm() - radius,
            StaticObstacle::DiscChain { points, radius } => {
                // The laid discs cover the polyline band at least to radius * sqrt(3) / 2.
                let mut best = f64::INFINITY;
                for w in points.windows(2) {
                    best = best.min(segment_distance(p, vec2(w[0]), vec2(w[1])));
                }
                if points.len() == 1 {
                    best = (p - vec2(points[0])).norm();
                }
                best - radius
            }
            StaticObstacle::Polygon { vertices } => {
                polygon_signed_distance(p, vertices.iter().map(|&a| vec2(a)))
            }
        }
    }
}

/// How polygons are turned into shield discs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleConfig {
    /// Radius of the discs covering a polygon's boundary (m, > 0). Default 5 m: a tenth of a
    /// small harbour basin's features, and the polygon's outline grows by at most that much.
    pub polygon_disc_radius: f64,
}

impl Default for ObstacleConfig {
    fn default() -> Self {
        Self {
            polygon_disc_radius: 5.0,
        }
    }
}

/// A disc the shield may treat as a stationary obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleDisc {
    /// The disc.
    pub disc: Disc,
    /// Index of the scenario obstacle it belongs to.
    pub obstacle: usize,
}

#[derive(Debug, Clone)]
struct Polygon {
    obstacle: usize,
    /// Range into `Obstacles::vertices`.
    start: usize,
    len: usize,
    /// Bounding circle.
    center: Vec2,
    radius: f64,
}

/// The static obstacles of a world.
#[derive(Debug, Clone)]
pub struct Obstacles {
    count: usize,
    /// True outlines that are discs (buoys and chain discs).
    outline_discs: Vec<ObstacleDisc>,
    outline_centers: Vec<Vec2>,
    outline_grid: HashGrid,
    max_outline_radius: f64,
    polygons: Vec<Polygon>,
    vertices: Vec<Vec2>,
    /// Shield discs.
    shield: Vec<ObstacleDisc>,
    shield_centers: Vec<Vec2>,
    shield_grid: HashGrid,
    max_shield_radius: f64,
}

/// A schema position as a vector.
fn vec2(a: [f64; 2]) -> Vec2 {
    Vec2::new(a[0], a[1])
}

/// Discs of `radius` along the polyline, at most `radius` apart, end points included.
fn lay_chain(points: &[[f64; 2]], radius: f64, obstacle: usize, out: &mut Vec<ObstacleDisc>) {
    let mut push = |c: Vec2| {
        out.push(ObstacleDisc {
            disc: Disc { center: c, radius },
            obstacle,
        })
    };
    push(vec2(points[0]));
    for w in points.windows(2) {
        let (a, b) = (vec2(w[0]), vec2(w[1]));
        let n = ((b - a).norm() / radius).ceil().max(1.0) as usize;
        for k in 1..=n {
            push(a + (b - a) * (k as f64 / n as f64));
        }
    }
}

fn grid_cell(max_radius: f64) -> f64 {
    // A few disc diameters, but not so small that a shield query visits thousands of cells.
    (4.0 * max_radius).max(20.0)
}

impl Obstacles {
    /// Builds the outlines, the shield discs and both indexes (all allocation happens here).
    pub fn new(obstacles: &[StaticObstacle], config: &ObstacleConfig) -> Self {
        let mut outline_discs = Vec::new();
        let mut polygons = Vec::new();
        let mut vertices = Vec::new();
        let mut shield = Vec::new();
        for (i, o) in obstacles.iter().enumerate() {
            match o {
                StaticObstacle::Disc { center, radius } => {
                    let d = ObstacleDisc {
                        disc: Disc {
                            center: vec2(*center),
                            radius: *radius,
                        },
                        obstacle: i,
                    };
                    outline_discs.push(d);
                    shield.push(d);
                }
                StaticObstacle::DiscChain { points, radius } => {
                    let from = outline_discs.len();
                    lay_chain(points, *radius, i, &mut outline_discs);
                    shield.extend_from_slice(&outline_discs[from..]);
                }
                StaticObstacle::Polygon { vertices: vs } => {
                    let start = vertices.len();
                    vertices.extend(vs.iter().map(|&p| vec2(p)));
                    let pts = &vertices[start..];
                    let center = pts.iter().sum::<Vec2>() / pts.len() as f64;
                    let radius = pts.iter().map(|p| (p - center).norm()).fold(0.0, f64::max);
                    polygons.push(Polygon {
                        obstacle: i,
                        start,
                        len: pts.len(),
                        center,
                        radius,
                    });
                    let mut ring = vs.clone();
                    ring.push(vs[0]);
                    lay_chain(&ring, config.polygon_disc_radius, i, &mut shield);
                    shield.pop(); // the closing disc repeats the first
                }
            }
        }
        let outline_centers: Vec<Vec2> = outline_discs.iter().map(|d| d.disc.center).collect();
        let max_outline_radius = outline_discs
            .iter()
            .map(|d| d.disc.radius)
            .fold(0.0, f64::max);
        let mut outline_grid = HashGrid::new(outline_centers.len(), grid_cell(max_outline_radius));
        outline_grid.rebuild(&outline_centers);
        let shield_centers: Vec<Vec2> = shield.iter().map(|d| d.disc.center).collect();
        let max_shield_radius = shield.iter().map(|d| d.disc.radius).fold(0.0, f64::max);
        let mut shield_grid = HashGrid::new(shield_centers.len(), grid_cell(max_shield_radius));
        shield_grid.rebuild(&shield_centers);
        Self {
            count: obstacles.len(),
            outline_discs,
            outline_centers,
            outline_grid,
            max_outline_radius,
            polygons,
            vertices,
            shield,
            shield_centers,
            shield_grid,
            max_shield_radius,
        }
    }

    /// Number of scenario obstacles.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The outline discs (buoys and every laid chain disc).
    pub fn outline_discs(&self) -> &[ObstacleDisc] {
        &self.outline_discs
    }

    /// Vertices of the polygon obstacles, as `(obstacle index, vertices)`.
    pub fn polygons(&self) -> impl Iterator<Item = (usize, &[Vec2])> {
        self.polygons
            .iter()
            .map(|p| (p.obstacle, &self.vertices[p.start..p.start + p.len]))
    }

    /// Every shield disc.
    pub fn shield_discs(&self) -> &[ObstacleDisc] {
        &self.shield
    }

    /// Calls `f(obstacle, gap)` for every outline part whose gap to the point `p` is below
    /// `reach`: `gap` is the distance from `p` to the part's outline (negative inside). A
    /// disc chain may report the same obstacle once per laid disc.
    pub fn for_each_gap_below(&self, p: Vec2, reach: f64, mut f: impl FnMut(usize, f64)) {
        let discs = &self.outline_discs;
        let centers = &self.outline_centers;
        self.outline_grid
            .for_each_candidate(p, reach + self.max_outline_radius, |i| {
                let gap = (centers[i] - p).norm() - discs[i].disc.radius;
                if gap < reach {
                    f(discs[i].obstacle, gap);
                }
            });
        for poly in &self.polygons {
            if (p - poly.center).norm() - poly.radius < reach {
                let gap = polygon_signed_distance(
                    p,
                    self.vertices[poly.start..poly.start + poly.len]
                        .iter()
                        .copied(),
                );
                if gap < reach {
                    f(poly.obstacle, gap);
                }
            }
        }
    }

    /// Smallest gap from `p` to each obstacle closer than `reach`, written as
    /// `(obstacle, gap)` into `out` in obstacle order (one entry per obstacle).
    pub fn gaps_below(&self, p: Vec2, reach: f64, out: &mut Vec<(usize, f64)>) {
        out.clear();
        self.for_each_gap_below(p, reach, |o, gap| {
            match out.iter_mut().find(|(k, _)| *k == o) {
                Some(e) => e.1 = e.1.min(gap),
                None => out.push((o, gap)),
            }
        });
        out.sort_unstable_by_key(|e| e.0);
    }

    /// The shield discs whose outline comes within `range` of `p` (centre distance minus
    /// radius `<= range`), written into `out` in index order.
    pub fn shield_discs_within(&self, p: Vec2, range: f64, out: &mut Vec<ObstacleDisc>) {
        out.clear();
        let (shield, centers) = (&self.shield, &self.shield_centers);
        let start = out.len();
        self.shield_grid
            .for_each_candidate(p, range + self.max_shield_radius, |i| {
                if (centers[i] - p).norm() - shield[i].disc.radius <= range {
                    out.push(shield[i]);
                }
            });
        // Grid order depends on hashing only, but a stable order is easier to reason about.
        out[start..].sort_unstable_by(|a, b| {
            a.obstacle.cmp(&b.obstacle).then(
                a.disc
                    .center
                    .x
                    .total_cmp(&b.disc.center.x)
                    .then(a.disc.center.y.total_cmp(&b.disc.center.y)),
            )
        });
    }

    /// Largest number of shield discs [`Obstacles::shield_discs_within`] can return.
    pub fn shield_disc_count(&self) -> usize {
        self.shield.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_discs_are_at_most_a_radius_apart() {
        let obs = [StaticObstacle::DiscChain {
            points: vec![[0.0, 0.0], [10.0, 0.0], [10.0, 7.0]],
            radius: 3.0,
        }];
        let o = Obstacles::new(&obs, &ObstacleConfig::default());
        let d = o.outline_discs();
        assert_eq!(d.first().unwrap().disc.center, Vec2::zeros());
        assert_eq!(d.last().unwrap().disc.center, Vec2::new(10.0, 7.0));
        for w in d.windows(2) {
            assert!((w[1].disc.center - w[0].disc.center).norm() <= 3.0 + 1e-12);
        }
    }

    #[test]
    fn polygon_gap_is_signed_and_covered_by_shield_discs() {
        let square = vec![[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]];
        let obs = [StaticObstacle::Polygon { vertices: square }];
        let o = Obstacles::new(&obs, &ObstacleConfig::default());
        let mut gaps = Vec::new();
        o.gaps_below(Vec2::new(10.0, 25.0), 10.0, &mut gaps);
        assert_eq!(gaps, vec![(0, 5.0)]);
        o.gaps_below(Vec2::new(10.0, 12.0), 10.0, &mut gaps);
        assert_eq!(gaps, vec![(0, -8.0)]);
        // Every boundary point lies inside some shield disc.
        for k in 0..80 {
            let t = k as f64 / 80.0 * 80.0;
            let p = match (t / 20.0) as usize {
                0 => Vec2::new(t, 0.0),
                1 => Vec2::new(20.0, t - 20.0),
                2 => Vec2::new(60.0 - t, 20.0),
                _ => Vec2::new(0.0, 80.0 - t),
            };
            assert!(
                o.shield_discs()
                    .iter()
                    .any(|d| (d.disc.center - p).norm() <= d.disc.radius)
            );
        }
        let mut near = Vec::new();
        o.shield_discs_within(Vec2::new(10.0, 30.0), 6.0, &mut near);
        assert!(!near.is_empty() && near.iter().all(|d| d.disc.center.y == 20.0));
    }
}
