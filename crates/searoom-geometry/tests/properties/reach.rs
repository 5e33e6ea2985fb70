//! Cones that cannot reach the VCS change nothing.

use super::*;

/// The cone kinds whose union holds an obstacle's forbidden set (HIVO: both halves).
fn halves(kind: ConeKind) -> &'static [ConeKind] {
    match kind {
        ConeKind::Hivo => &[ConeKind::Vo, ConeKind::Ivo],
        ConeKind::Vo => &[ConeKind::Vo],
        ConeKind::Ivo => &[ConeKind::Ivo],
    }
}

/// The scene's obstacles that `may_reach` keeps for the disc `(c, rad)`, and how many it drops.
fn reaching(s: &Scene, c: Vec2, rad: f64) -> (Vec<VelocityObstacle>, usize) {
    let all = crate_obstacles(s);
    let kept: Vec<VelocityObstacle> = s
        .obs
        .iter()
        .zip(&all)
        .filter(|(o, _)| VelocityObstacle::may_reach(s.kind, o.p, s.v_r, o.v_o, o.r, s.tau, c, rad))
        .map(|(_, cone)| *cone)
        .collect();
    let dropped = all.len() - kept.len();
    (kept, dropped)
}

/// The selection over the cones that `may_reach` keeps for the VCS's bounding disc is the one
/// over all: the same velocity (to the selection's tolerance) with the same flags.
fn same_selection_without_unreachable_cones(s: &Scene) -> Result<(), TestCaseError> {
    let vcs = crate_vcs(s);
    let (bc, br) = vcs.bounding_disc();
    let (kept, _) = reaching(s, bc, br);
    let mut scratch = SelectionScratch::new();
    let all = safe_velocity(s.command, &vcs, &crate_obstacles(s), &mut scratch).unwrap();
    let some = safe_velocity(s.command, &vcs, &kept, &mut scratch).unwrap();
    prop_assert_eq!(all.infeasible, some.infeasible);
    if !all.infeasible {
        let tol = 1e-9 * scale(s);
        prop_assert!(
            (all.velocity - some.velocity).norm() <= tol,
            "{all:?} {some:?}"
        );
        prop_assert_eq!(all.intervened, some.intervened);
    }
    Ok(())
}

/// No point of the disc `(c, rad)` penetrates within the horizon under any cone of an obstacle
/// that `may_reach` rules out for it (the reference's depth).
fn forbids_nothing_where_ruled_out(s: &Scene, c: Vec2, rad: f64) -> Result<(), TestCaseError> {
    for o in &s.obs {
        if VelocityObstacle::may_reach(s.kind, o.p, s.v_r, o.v_o, o.r, s.tau, c, rad) {
            continue;
        }
        for u in disc_points(c, rad, 300).chain([c + v(rad, 0.0), c - v(0.0, rad)]) {
            for &k in halves(s.kind) {
                let d = depth_kind(k, s, o, u);
                prop_assert!(d < 0.0, "{k:?} forbids {u:?} (depth {d}) in {o:?}");
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cfg(500))]

    /// An obstacle that `may_reach` rules out for a disc forbids nothing in it: no point of the
    /// disc penetrates within the horizon under any of its cones (the reference's depth, with
    /// the test's own geometry).
    #[test]
    fn may_reach_rules_out_only_cones_that_forbid_nothing_there(
        s in scene_strategy(),
        off in (-1.0..1.0f64, -1.0..1.0f64),
        rad in 0.0..8.0f64,
    ) {
        forbids_nothing_where_ruled_out(&s, s.center + v(off.0, off.1) * 8.0, rad)?;
    }

    /// The same on degenerate scenes: overlapping and touching discs, `p = 0`, `r = 0`, zero
    /// relative velocity, zero and infinite horizons.
    #[test]
    fn may_reach_on_degenerate_scenes(
        xs in prop::collection::vec(0.0..1.0f64, 64),
        k in 0usize..3,
        n in 1usize..=6,
        off in (-1.0..1.0f64, -1.0..1.0f64),
        rad in 0.0..8.0f64,
    ) {
        let s = degenerate_scene(&xs, kind_of(k), n);
        forbids_nothing_where_ruled_out(&s, s.center + v(off.0, off.1) * 8.0, rad)?;
        same_selection_without_unreachable_cones(&s)?;
    }

    /// Dropping the obstacles that cannot reach the VCS's bounding disc leaves the selection
    /// as it was: the same velocity (to the selection's tolerance) with the same flags.
    #[test]
    fn selection_without_unreachable_cones_is_the_same(s in scene_strategy()) {
        same_selection_without_unreachable_cones(&s)?;
    }
}

/// `may_reach` is not vacuous: over random scenes with a small VCS it rules out most cones
/// that are far or beyond the horizon's reach, and keeps every cone its disc's centre is in.
#[test]
fn may_reach_drops_most_distant_cones() {
    // SplitMix64: numbers in [0, 1) from a fixed seed.
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut unit = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / 2f64.powi(64)
    };
    let (mut dropped, mut total) = (0, 0);
    for i in 0..300 {
        let xs: Vec<f64> = (0..64).map(|_| unit()).collect();
        let mut s = build_scene(&xs, kind_of(i % 3), 6, true);
        s.half_width = s.half_width.min(0.3);
        s.hi = s.lo + 0.5;
        let (bc, br) = crate_vcs(&s).bounding_disc();
        let (_, d) = reaching(&s, bc, br);
        dropped += d;
        total += s.obs.len();
        for o in &s.obs {
            for &k in halves(s.kind) {
                if depth_kind(k, &s, o, bc) > 0.0 {
                    assert!(VelocityObstacle::may_reach(
                        s.kind, o.p, s.v_r, o.v_o, o.r, s.tau, bc, br
                    ));
                }
            }
        }
    }
    assert!(dropped * 2 > total, "{dropped} of {total}");
}
