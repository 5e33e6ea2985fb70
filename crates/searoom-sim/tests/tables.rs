//! The tables other languages read: reward terms and shield modes.

use searoom_sim::{REWARD_TERMS, RewardTerms, RewardWeights, SHIELD_MODES, ShieldMode};

/// One entry per term, in the order of the names and weights, with the default weights.
#[test]
fn reward_terms_table_matches_terms_and_weights() {
    assert_eq!(REWARD_TERMS.len(), RewardTerms::COUNT);
    let names: Vec<&str> = REWARD_TERMS.iter().map(|t| t.name).collect();
    assert_eq!(names, RewardTerms::NAMES);
    let weights: Vec<f64> = REWARD_TERMS.iter().map(|t| t.default_weight).collect();
    assert_eq!(weights, RewardWeights::default().as_array());
    assert!(REWARD_TERMS.iter().all(|t| !t.definition.is_empty()));
}

/// Each mode's name is its configuration (serde) name, and `ALL` lists the table's modes.
#[test]
fn shield_mode_names_are_their_serde_names() {
    assert_eq!(SHIELD_MODES.len(), ShieldMode::ALL.len());
    for (&(name, mode), all) in SHIELD_MODES.iter().zip(ShieldMode::ALL) {
        assert_eq!(mode, all);
        assert_eq!(mode.name(), name);
        assert_eq!(serde_json::to_string(&mode).unwrap(), format!("\"{name}\""));
        let parsed: ShieldMode = serde_json::from_str(&format!("\"{name}\"")).unwrap();
        assert_eq!(parsed, mode);
    }
}
