//! Round trips through JSON and TOML.

use super::*;

proptest! {
    #[test]
    fn generated_scenarios_round_trip_exactly(
        family in 0..Family::ALL.len(),
        seed in any::<u64>(),
        rough in any::<bool>(),
        behaviour in 0..3u8,
        large in any::<bool>(),
        n_ships in 1..40usize,
    ) {
        let s = generate(Family::ALL[family], seed, &params(rough, behaviour, large, n_ships)).unwrap();
        assert_round_trips(&s);
    }
}

#[test]
fn extreme_seeds_round_trip_in_both_formats() {
    for seed in [0, 1, i64::MAX as u64, i64::MAX as u64 + 1, u64::MAX] {
        let s = generate(Family::HeadOn, seed, &FamilyParams::default()).unwrap();
        assert_round_trips(&s);
        let toml = s.to_toml_string().unwrap();
        // Above i64::MAX the seed is a decimal string, the only form TOML can hold.
        assert_eq!(
            toml.contains(&format!("seed = \"{seed}\"")),
            seed > i64::MAX as u64
        );
    }
}

#[test]
fn odd_text_round_trips_in_both_formats() {
    let mut s = generate(Family::Imazu, 3, &FamilyParams::default()).unwrap();
    for name in [
        "",
        "[[[[[[[[[[".repeat(20).as_str(),
        "a\"b\\c\n\t\u{1f6a2} 'q' # = {x}",
        "\u{0}\u{7f}",
    ] {
        s.name = name.to_string();
        s.targets[0].ship.name = Some(format!("{name}!"));
        assert_round_trips(&s);
    }
}
