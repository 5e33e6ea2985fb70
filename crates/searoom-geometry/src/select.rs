//! Safe-velocity selection: the admissible velocity outside every cone that is nearest the
//! command, by exact candidate enumeration.
//!
//! The feasible set is the VCS minus the union of the (open) cones. Its nearest point to the
//! command is the command itself, a foot of perpendicular on one boundary piece, or a vertex
//! (an end point, or an intersection of two pieces). Pieces are visited in order of their
//! distance to the command, which bounds every candidate on them from below; the search stops as
//! soon as that bound reaches the best feasible candidate, so typically a handful of pieces and
//! intersections are examined although the candidate set is O(k^2).
//!
//! Cones that cannot reach the disc bounding the VCS are dropped first (exactly: a lower bound
//! on their distance exceeds the VCS's largest speed).
//!
//! When nothing is feasible the selection maximises the minimum time to collision by bisection
//! on a common horizon, each probe being the exact search, and reports `infeasible`.
//!
//! COLREG passing-side constraints ([`Wedge`]) are further forbidden sets: their edges join the
//! enumeration and their membership joins the feasibility test, but they never count towards a
//! time to collision. Safety comes first: when the rules leave nothing feasible, the rules are
//! dropped (and `rules_relaxed` reported) before the cones are.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::Vec2;
use crate::cone::VelocityObstacle;
use crate::error::{Result, finite_vec};
use crate::primitive::Primitive;
use crate::rule::Wedge;
use crate::vcs::Vcs;

/// Marks a heap entry that stands for a whole (not yet expanded) obstacle.
const OBSTACLE_TAG: u32 = 1 << 31;

/// Marks a heap entry that stands for a whole (not yet expanded) rule wedge.
const RULE_TAG: u32 = 1 << 30;

/// Grid used to search the VCS when no velocity is safe (speeds x headings).
pub const FALLBACK_GRID: (usize, usize) = (9, 37);

/// The outcome of one selection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafeVelocity {
    /// The chosen velocity (m/s, same frame as the command).
    pub velocity: Vec2,
    /// Whether the chosen velocity differs from the command.
    pub intervened: bool,
    /// `|velocity - command|` (m/s).
    pub correction: f64,
    /// No admissible velocity lies outside every cone; `velocity` maximises the minimum TTC.
    pub infeasible: bool,
    /// Whether the command itself was admissible (inside the VCS).
    pub command_admissible: bool,
    /// Minimum time to collision over all obstacles of the command (s, `inf` when none). For a
    /// HIVO velocity on the line of sight, the better of its two cones (as the selection sees it).
    pub min_ttc_command: f64,
    /// Minimum time to collision over all obstacles of the chosen velocity (s).
    pub min_ttc: f64,
    /// Some admissible velocity is outside every cone but none also satisfies every rule, so the
    /// rules were dropped: `velocity` is the nearest velocity outside the cones alone. Always
    /// `false` without rules, and when `infeasible` (the fallback ignores the rules).
    pub rules_relaxed: bool,
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    /// Squared distance from the command to the piece (a lower bound for all its candidates).
    dist_sq: f64,
    index: u32,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    // Reversed: BinaryHeap is a max-heap and we pop the nearest piece first; ties by index keep
    // the order (and so the result) deterministic.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .dist_sq
            .total_cmp(&self.dist_sq)
            .then_with(|| other.index.cmp(&self.index))
    }
}

/// Reusable buffers of the selection: after the first calls reach their high-water mark, a
/// selection allocates nothing.
#[derive(Debug, Default, Clone)]
pub struct SelectionScratch {
    pieces: Vec<Primitive>,
    feet: Vec<Vec2>,
    heap: BinaryHeap<Entry>,
    visited: Vec<u32>,
    /// Indices of the obstacles whose cones can reach the VCS.
    active: Vec<u32>,
    /// Indices of the rules whose wedges can reach the VCS.
    active_rules: Vec<u32>,
    /// Obstacles re-truncated by the infeasible fallback.
    retruncated: Vec<VelocityObstacle>,
}

impl SelectionScratch {
    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Total capacity of the buffers (elements): it stops growing once the selection has seen
    /// its largest input, after which a selection allocates nothing.
    pub fn capacity(&self) -> usize {
        self.pieces.capacity()
            + self.feet.capacity()
            + self.heap.capacity()
            + self.visited.capacity()
            + self.active.capacity()
            + self.active_rules.capacity()
            + self.retruncated.capacity()
    }

    /// Buffers sized for `n_obstacles` cones of any kind.
    pub fn with_capacity(n_obstacles: usize) -> Self {
        let n = 12 * n_obstacles + 12;
        Self {
            pieces: Vec::with_capacity(n),
            feet: Vec::with_capacity(n),
            heap: BinaryHeap::with_capacity(n),
            visited: Vec::with_capacity(n),
            active: Vec::with_capacity(n_obstacles),
            active_rules: Vec::with_capacity(n_obstacles),
            retruncated: Vec::with_capacity(n_obstacles),
        }
    }
}

/// Minimum over `obstacles` of the selection's TTC (HIVO line of sight: the better cone).
fn selection_min_ttc(u: Vec2, obstacles: &[VelocityObstacle]) -> f64 {
    // No TTC falls below -inf: the search never stops early.
    selection_min_ttc_from(u, obstacles, f64::NEG_INFINITY).unwrap_or(f64::NEG_INFINITY)
}

/// [`selection_min_ttc`], or `None` as soon as a cone's TTC falls below `floor`: such a
/// velocity cannot beat a pick whose TTC is `floor` (the fallback's grid stops early).
fn selection_min_ttc_from(u: Vec2, obstacles: &[VelocityObstacle], floor: f64) -> Option<f64> {
    let mut min = f64::INFINITY;
    for o in obstacles {
        min = min.min(o.selection_ttc(u, false));
        if min < floor {
            return None;
        }
    }
    Some(min)
}

/// The same with the exact root, for reports.
fn report_min_ttc(u: Vec2, obstacles: &[VelocityObstacle]) -> f64 {
    obstacles
        .iter()
        .map(|o| o.selection_ttc(u, true))
        .fold(f64::INFINITY, f64::min)
}

/// Minimum time to collision of `u` over `obstacles` (s).
pub fn min_time_to_collision(u: Vec2, obstacles: &[VelocityObstacle]) -> f64 {
    obstacles
        .iter()
        .map(|o| o.time_to_collision(u))
        .fold(f64::INFINITY, f64::min)
}

/// The admissible velocity outside every obstacle's cone nearest `command`, with its report.
///
/// `command` and the VCS must be in the same frame as the cones (velocity over ground when the
/// VCS is shifted by the current). The result is exact up to a relative tolerance of 1e-9: no
/// feasible velocity is nearer the command. A command that is admissible and outside every cone
/// is returned unchanged. For HIVO obstacles the feasible set of eq. 3 is not closed; the
/// selection returns the nearest point of its closure (possibly on the line of sight).
///
/// When no admissible velocity is safe, `infeasible` is set and `velocity` is the admissible
/// velocity nearest the command among those whose minimum time to collision (over all
/// obstacles, horizons ignored) is within a relative 1e-7 of the largest achievable; it is found
/// by bisection on a common horizon with the exact search. Already-overlapping obstacles make
/// every closing velocity score 0.
pub fn safe_velocity(
    command: Vec2,
    vcs: &Vcs,
    obstacles: &[VelocityObstacle],
    scratch: &mut SelectionScratch,
) -> Result<SafeVelocity> {
    safe_velocity_with_rules(command, vcs, obstacles, &[], scratch)
}

/// [`safe_velocity`] with COLREG passing-side constraints: the admissible velocity nearest
/// `command` outside every cone and every rule wedge.
///
/// Rules are hard constraints below safety: if no admissible velocity satisfies cones and rules
/// together but some satisfies the cones, the nearest of those is returned with
/// `rules_relaxed`; only when the cones alone are infeasible does the max-min-TTC fallback of
/// [`safe_velocity`] run, without rules. Rules do not enter any time to collision.
pub fn safe_velocity_with_rules(
    command: Vec2,
    vcs: &Vcs,
    obstacles: &[VelocityObstacle],
    rules: &[Wedge],
    scratch: &mut SelectionScratch,
) -> Result<SafeVelocity> {
    select(command, vcs, obstacles, rules, scratch, true)
}

/// [`safe_velocity_with_rules`] without the report's times to collision: the same velocity and
/// flags, with `min_ttc_command` and `min_ttc` NaN. For callers that measure the times their
/// own way (the shield reports them against the uninflated hulls), which saves two exact times
/// per obstacle per call.
pub fn safe_velocity_with_rules_untimed(
    command: Vec2,
    vcs: &Vcs,
    obstacles: &[VelocityObstacle],
    rules: &[Wedge],
    scratch: &mut SelectionScratch,
) -> Result<SafeVelocity> {
    select(command, vcs, obstacles, rules, scratch, false)
}

fn select(
    command: Vec2,
    vcs: &Vcs,
    obstacles: &[VelocityObstacle],
    rules: &[Wedge],
    scratch: &mut SelectionScratch,
    timed: bool,
) -> Result<SafeVelocity> {
    let report_min_ttc = |u: Vec2, obstacles: &[VelocityObstacle]| {
        if timed {
            report_min_ttc(u, obstacles)
        } else {
            f64::NAN
        }
    };
    let command = finite_vec("command", command)?;
    let command_admissible = vcs.contains(command);
    let min_ttc_command = report_min_ttc(command, obstacles);
    let report = |velocity: Vec2, infeasible: bool, min_ttc: f64, rules_relaxed: bool| {
        let correction = (velocity - command).norm();
        SafeVelocity {
            velocity,
            intervened: correction > 0.0,
            correction,
            infeasible,
            command_admissible,
            min_ttc_command,
            min_ttc,
            rules_relaxed,
        }
    };
    let command_safe = command_admissible && !obstacles.iter().any(|o| o.forbids(command));
    if command_safe && !rules.iter().any(|w| w.forbids(command)) {
        return Ok(report(command, false, min_ttc_command, false));
    }

    if let Some(u) = search(command, vcs, obstacles, rules, scratch) {
        return Ok(report(u, false, report_min_ttc(u, obstacles), false));
    }
    if !rules.is_empty() {
        // The search's candidates are boundary points: the command itself is checked here.
        if command_safe {
            return Ok(report(command, false, min_ttc_command, true));
        }
        if let Some(u) = search(command, vcs, obstacles, &[], scratch) {
            return Ok(report(u, false, report_min_ttc(u, obstacles), true));
        }
    }

    // Nothing is safe. Seed with the best of the boundary feet and a grid of the VCS ...
    let mut pick = vcs.project(command);
    let mut pick_key = (
        selection_min_ttc(pick, obstacles),
        (pick - command).norm_squared(),
    );
    let mut consider = |u: Vec2| {
        if !vcs.contains(u) {
            return;
        }
        let Some(ttc) = selection_min_ttc_from(u, obstacles, pick_key.0) else {
            return;
        };
        let key = (ttc, (u - command).norm_squared());
        if key.0 > pick_key.0 || (key.0 == pick_key.0 && key.1 < pick_key.1) {
            pick = u;
            pick_key = key;
        }
    };
    for &foot in scratch.feet.iter() {
        consider(foot);
    }
    for u in vcs.grid(FALLBACK_GRID.0, FALLBACK_GRID.1) {
        consider(u);
    }

    // ... then bisect on a common horizon T: `feasible(T)` (some admissible velocity has
    // min TTC >= T) is monotone, true at the seed's TTC and false at the obstacles' largest
    // horizon. The last feasible probe is the nearest velocity with min TTC >= T.
    let mut lo = pick_key.0;
    if lo.is_finite() {
        let max_h = obstacles.iter().map(max_horizon).fold(0.0_f64, f64::max);
        let mut hi = max_h;
        let mut found: Option<Vec2> = None;
        if !hi.is_finite() {
            // Untruncated obstacles: grow until infeasible (bounded: a VCS far from every apex
            // has finite TTC everywhere).
            let mut t = lo.max(1e-3);
            hi = f64::INFINITY;
            for _ in 0..60 {
                t *= 2.0;
                match probe(command, vcs, obstacles, t, scratch) {
                    Some(u) => {
                        lo = t;
                        found = Some(u);
                    }
                    None => {
                        hi = t;
                        break;
                    }
                }
            }
        }
        if hi.is_finite() && hi > lo {
            for _ in 0..64 {
                if hi - lo <= 1e-7 * hi {
                    break;
                }
                let mid = if lo > 0.0 && hi > 4.0 * lo {
                    (lo * hi).sqrt()
                } else {
                    0.5 * (lo + hi)
                };
                match probe(command, vcs, obstacles, mid, scratch) {
                    Some(u) => {
                        lo = mid;
                        found = Some(u);
                    }
                    None => hi = mid,
                }
            }
        }
        if let Some(u) = found {
            // The probe's tolerance lets its TTC fall a hair below `lo`; accept that.
            if selection_min_ttc(u, obstacles) >= pick_key.0 * (1.0 - 1e-7) {
                pick = u;
            }
        }
    }
    Ok(report(pick, true, report_min_ttc(pick, obstacles), false))
}

fn max_horizon(o: &VelocityObstacle) -> f64 {
    match o {
        VelocityObstacle::Vo(c) | VelocityObstacle::Ivo(c) => c.horizon(),
        VelocityObstacle::Hivo(h) => h.vo.horizon(),
    }
}

/// The exact search with every obstacle truncated at `horizon`.
fn probe(
    command: Vec2,
    vcs: &Vcs,
    obstacles: &[VelocityObstacle],
    horizon: f64,
    scratch: &mut SelectionScratch,
) -> Option<Vec2> {
    let mut list = std::mem::take(&mut scratch.retruncated);
    list.clear();
    list.extend(
        obstacles
            .iter()
            .map(|o| o.with_horizon(horizon).expect("horizon is positive")),
    );
    let out = search(command, vcs, &list, &[], scratch);
    scratch.retruncated = list;
    out
}

/// Nearest feasible velocity by exact candidate enumeration, or `None` when nothing is feasible.
/// Leaves the feet of the command on every boundary piece in `scratch.feet` when it returns
/// `None` (what the infeasible fallback starts from).
fn search(
    command: Vec2,
    vcs: &Vcs,
    obstacles: &[VelocityObstacle],
    rules: &[Wedge],
    scratch: &mut SelectionScratch,
) -> Option<Vec2> {
    let SelectionScratch {
        pieces,
        feet,
        heap,
        visited,
        active,
        active_rules,
        ..
    } = scratch;
    pieces.clear();
    feet.clear();
    visited.clear();
    active.clear();
    active_rules.clear();

    // A cone that cannot reach a disc bounding the VCS forbids nothing there: drop it from
    // both the boundary and the membership tests (exact, not a heuristic).
    let (bc, br) = vcs.bounding_disc();
    let reach = br + 1e-9 * (1.0 + br + bc.norm());
    for (i, o) in obstacles.iter().enumerate() {
        if o.distance_lower_bound(bc) <= reach {
            active.push(i as u32);
        }
    }
    for (i, w) in rules.iter().enumerate() {
        if w.distance(bc) <= reach {
            active_rules.push(i as u32);
        }
    }
    if active.is_empty() && active_rules.is_empty() {
        // Nothing can forbid an admissible velocity, so the nearest is the projection on the
        // VCS: the feet the enumeration would find first. Nearly half the calls are such (a
        // stand-on hold's narrow set, which the command is outside of).
        return Some(vcs.project(command));
    }
    // The obstacle that rejected the last candidate is tried first: neighbouring candidates
    // tend to fall in the same cone.
    let last_reject = std::cell::Cell::new(0usize);
    let feasible = |u: Vec2| {
        if !vcs.contains(u) {
            return false;
        }
        let k = last_reject.get();
        if k < active.len() && obstacles[active[k] as usize].forbids(u) {
            return false;
        }
        for (j, &i) in active.iter().enumerate() {
            if j != k && obstacles[i as usize].forbids(u) {
                last_reject.set(j);
                return false;
            }
        }
        !active_rules.iter().any(|&i| rules[i as usize].forbids(u))
    };

    // Boundary pieces are visited in order of their distance to the command. The VCS's pieces
    // enter at once; an obstacle enters as one entry keyed by a lower bound on the distance of
    // its forbidden set, and is expanded into its pieces only when popped. (The HIVO line of
    // sight reaches beyond its cones, but only its points inside a cone's closure can be
    // boundary points of the feasible set, so the cones' bound is a valid key for it too.)
    // Keys of expanded pieces are raised to their obstacle's key so the order stays monotone.
    vcs.push_boundary(pieces);
    let mut entries = std::mem::take(heap).into_vec();
    entries.clear();
    for (i, piece) in pieces.iter().enumerate() {
        let foot = piece.project(command);
        feet.push(foot);
        entries.push(Entry {
            dist_sq: (foot - command).norm_squared(),
            index: i as u32,
        });
    }
    for (j, &i) in active.iter().enumerate() {
        let lb = obstacles[i as usize].distance_lower_bound(command);
        entries.push(Entry {
            dist_sq: lb * lb,
            index: OBSTACLE_TAG | j as u32,
        });
    }
    for (j, &i) in active_rules.iter().enumerate() {
        let d = rules[i as usize].distance(command);
        entries.push(Entry {
            dist_sq: d * d,
            index: RULE_TAG | j as u32,
        });
    }
    // In-place heapify: O(n) and no allocation.
    *heap = BinaryHeap::from(entries);

    let mut best: Option<Vec2> = None;
    let mut best_d = f64::INFINITY;
    let mut hits = [Vec2::zeros(); 2];
    while let Some(Entry { dist_sq, index }) = heap.pop() {
        if dist_sq >= best_d {
            break;
        }
        if index & (OBSTACLE_TAG | RULE_TAG) != 0 {
            let first = pieces.len();
            if index & OBSTACLE_TAG != 0 {
                obstacles[active[(index & !OBSTACLE_TAG) as usize] as usize].push_boundary(pieces);
            } else {
                rules[active_rules[(index & !RULE_TAG) as usize] as usize].push_boundary(pieces);
            }
            // A piece that misses the bounding disc carries no admissible candidate.
            let mut kept = first;
            for k in first..pieces.len() {
                let piece = pieces[k];
                if (piece.project(bc) - bc).norm_squared() <= reach * reach {
                    let foot = piece.project(command);
                    feet.push(foot);
                    pieces[kept] = piece;
                    heap.push(Entry {
                        dist_sq: (foot - command).norm_squared().max(dist_sq),
                        index: kept as u32,
                    });
                    kept += 1;
                }
            }
            pieces.truncate(kept);
            continue;
        }
        let i = index as usize;
        if feasible(feet[i]) {
            best = Some(feet[i]);
            best_d = (feet[i] - command).norm_squared();
        }
        let piece = &pieces[i];
        if matches!(piece, Primitive::Point(_)) {
            continue; // points intersect nothing
        }
        for &j in visited.iter() {
            let n = piece.intersect(&pieces[j as usize], &mut hits);
            for &x in &hits[..n] {
                let d = (x - command).norm_squared();
                if d < best_d && feasible(x) {
                    best = Some(x);
                    best_d = d;
                }
            }
        }
        visited.push(index);
    }
    best
}
