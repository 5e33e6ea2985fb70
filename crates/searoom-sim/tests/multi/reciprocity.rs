//! Reciprocity, asserted: goal-directed agents all behind IVO (or all behind HIVO), exact
//! sensing, never collide with each other unless the shield of one of the two flagged a step
//! infeasible before or at the collision, over 1,000 seeded episodes per multi-agent family.
//! The counts are printed (`--nocapture`); `examples/reciprocity.rs` tabulates them with VO
//! beside and larger circles.

use searoom_sim::ShieldMode;

use super::runner::run;

const EPISODES: usize = 1000;

fn assert_reciprocal(family: &str, k: usize) {
    for mode in [ShieldMode::Ivo, ShieldMode::Hivo] {
        let t = run(family, k, mode, EPISODES, 0);
        assert_eq!(t.episodes, EPISODES);
        eprintln!("{family} x{k} {mode:?}: {t:?}");
        assert_eq!(
            t.collisions_unflagged, 0,
            "{family} {mode:?}: agent-agent collisions without an infeasible step: {t:?}"
        );
        // The agents do get somewhere: the test is not passed by standing still.
        assert!(t.goals * 10 >= t.agents * 9, "{family} {mode:?}: {t:?}");
    }
}

#[test]
fn ma_head_on_is_collision_free_under_ivo_and_hivo() {
    assert_reciprocal("ma_head_on", 2);
}

#[test]
fn ma_crossing_is_collision_free_under_ivo_and_hivo() {
    assert_reciprocal("ma_crossing", 4);
}

#[test]
fn ma_imazu_is_collision_free_under_ivo_and_hivo() {
    assert_reciprocal("ma_imazu", 4);
}

#[test]
fn ma_circle_is_collision_free_under_ivo_and_hivo() {
    assert_reciprocal("ma_circle", 8);
}
