//! Reward terms, their weights, the COLREG bookkeeping and the safety cost.
//!
//! Every term is computed every step and reported unweighted ([`RewardTerms`], signed: bonuses
//! `>= 0`, penalties `<= 0`); the reward is `sum(weight * term)` with the non-negative weights of
//! [`RewardWeights`]. `h` is own heading (ENU, counter-clockwise positive, so a starboard turn
//! *decreases* it), `dh = wrap(h_after - h_before)` the step's heading change, `speed_max` own
//! preset's, `dt` the decision interval. Roles and TCPA are those at the start of the step (the
//! situation the action answered), "before CPA" means `tcpa > 0`.
//!
//! | term | definition |
//! |---|---|
//! | `progress` | `(goal distance before - after) / (speed_max dt)`: about 1 at full speed straight at the goal |
//! | `goal` | 1 on the step the goal is reached |
//! | `collision` | -1 on a step with any collision (every step of an overlap when episodes continue) |
//! | `near_miss` | `-max (d_safe - d) / d_safe` over the step's near misses (eq. 4's `d_safe`), in `[-1, 0]` |
//! | `out_of_bounds` | -1 on the step own ship leaves the bounds |
//! | `give_way_starboard` | while a head-on or crossing give-way role is held before CPA: the step's starboard alteration counted towards a clear turn, `e * max(0, min(A_after, C) - max(A_before, 0)) / C`, with `A` the starboard alteration since the first such role began, `C` = [`ColregRewardConfig::clear_turn_deg`], `e = clamp(tcpa / (early_fraction t_max), 0, 1)` (smallest TCPA of those roles): an early turn earns up to 1 per manoeuvre, a late one less |
//! | `give_way_port` | under the same roles: `-max(0, dh - tol) / C` (`tol` = [`ColregRewardConfig::port_tolerance_deg`]): any turn to port |
//! | `crossing_ahead` | -1 per crossing give-way target whose bow own ship passes this step: own ship changes side of the target's heading line while ahead of it (Rule 15) |
//! | `stand_on` | while a stand-on role (crossing stand-on, overtaken) is held before CPA and before Rule 17 applies (the risk persisting with `tcpa <= stand_on_act_tcpa`, latched per target): `1 - min(dev, 2)` with `dev = abs(wrap(h - h_ref)) / keep_heading_deg + abs(speed - speed_ref) / (keep_speed_fraction speed_max)` against course and speed when the first such role began, in `[-1, 1]` |
//! | `shield` | `-correction / speed_max`: how far the filter moved the command |
//! | `smoothness` | `-abs(commanded_t - commanded_(t-1)) / speed_max` (commanded velocities over ground; the first step compares with the initial velocity) |
//! | `encounter` | on the step an encounter of own ship ends, as the encounter audit ([`crate::colreg::audit`], thresholds [`EnvConfig::audit`](super::EnvConfig::audit)) delimits and judges it: `+1` if compliant, else `-failed / binding` (rules failed over rules that bind own ship in it; a collision fails all: `-1`); summed over the encounters ending on the step; those still open when the episode ends are judged on its last step. The per-step terms above are its shaping |
//!
//! Overtaking (Rule 13) has no side preference and no term of its own: the overtaking ship
//! keeps clear either way, which the safety terms cover.
//!
//! Rule violations of a step ([`RuleViolations`]): Rule 14, a port turn beyond `tol` under a
//! head-on role before CPA; Rule 15, crossing ahead; Rule 16, a port turn beyond `tol` under a
//! crossing give-way role before CPA; Rule 17, `dev > 1` while standing on. The cost (the
//! safety-gymnasium convention) is 1 on a step with a collision, a near miss or a violation.

use serde::{Deserialize, Serialize};

use crate::bounds::{MAX_DURATION, MAX_WEIGHT, MIN_ANGLE_DEG, MIN_FRACTION};
use crate::error::{Result, within};

/// One reward term as data: its name (the key of `info["reward_terms"]`), its one-line
/// definition and its default weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardTermInfo {
    /// The term's name.
    pub name: &'static str,
    /// What the term measures, in one line.
    pub definition: &'static str,
    /// Its weight in [`RewardWeights::default`].
    pub default_weight: f64,
}

/// Declares the reward terms once: [`RewardWeights`] and [`RewardTerms`] (one field each, in
/// this order), their arrays and names, and [`REWARD_TERMS`].
macro_rules! reward_terms {
    ($($name:ident {
        term: $term_doc:literal,
        weight: $weight:literal, $weight_doc:literal,
        definition: $definition:literal,
    },)*) => {
        /// Weights of the reward terms (all finite and `>= 0`); `reward = sum(weight * term)`.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct RewardWeights {
            $(#[doc = $weight_doc] pub $name: f64,)*
        }

        impl Default for RewardWeights {
            fn default() -> Self {
                Self { $($name: $weight,)* }
            }
        }

        impl RewardWeights {
            /// Every weight, in the order of [`RewardTerms::NAMES`].
            pub fn as_array(&self) -> [f64; RewardTerms::COUNT] {
                [$(self.$name),*]
            }
        }

        /// Configuration paths of the weights, for validation errors.
        const WEIGHT_FIELDS: [&str; RewardTerms::COUNT] = [$(concat!("rewards.", stringify!($name))),*];

        /// One step's reward terms (see the module docs for each definition).
        #[derive(Debug, Clone, Copy, PartialEq, Default)]
        pub struct RewardTerms {
            $(#[doc = $term_doc] pub $name: f64,)*
        }

        impl RewardTerms {
            /// Number of terms.
            pub const COUNT: usize = [$(stringify!($name)),*].len();

            /// Term names, in the order of [`RewardTerms::as_array`].
            pub const NAMES: [&'static str; Self::COUNT] = [$(stringify!($name)),*];

            /// Every term, in the order of [`RewardTerms::NAMES`].
            pub fn as_array(&self) -> [f64; Self::COUNT] {
                [$(self.$name),*]
            }

            fn from_array(a: [f64; Self::COUNT]) -> Self {
                let [$($name),*] = a;
                Self { $($name),* }
            }
        }

        /// Every reward term, in the order of [`RewardTerms::NAMES`].
        pub const REWARD_TERMS: &[RewardTermInfo] = &[$(RewardTermInfo {
            name: stringify!($name),
            definition: $definition,
            default_weight: $weight,
        }),*];
    };
}

reward_terms! {
    progress {
        term: "Progress to the goal.",
        weight: 1.0, "Default 1: a step at full speed towards the goal earns about 1.",
        definition: "(goal distance before - after) / (speed_max dt): about +1 per step at full speed straight at the goal",
    },
    goal {
        term: "Goal bonus.",
        weight: 50.0, "Default 50: worth a sizeable detour.",
        definition: "+1 on the step the goal is reached",
    },
    collision {
        term: "Collision penalty.",
        weight: 100.0, "Default 100: worse than any detour.",
        definition: "-1 on a step with any collision",
    },
    near_miss {
        term: "Near-miss penalty.",
        weight: 5.0, "Default 5.",
        definition: "-max((d_safe - d) / d_safe) over the step's near misses (eq. 4's d_safe), in [-1, 0]",
    },
    out_of_bounds {
        term: "Leaving the bounds.",
        weight: 50.0, "Default 50: leaving must not be a way out of a collision.",
        definition: "-1 on the step own ship leaves the bounds",
    },
    give_way_starboard {
        term: "Early, clear starboard alteration as the give-way ship.",
        weight: 5.0, "Default 5: a clear, early starboard turn earns 5 per manoeuvre.",
        definition: "head-on or crossing give-way role before CPA: the step's share of a clear (30 deg) starboard alteration, times an earliness factor clamp(tcpa / (0.5 t_max), 0, 1); up to +1 per manoeuvre",
    },
    give_way_port {
        term: "Port turns as the give-way ship.",
        weight: 5.0, "Default 5: a port turn of the clear-turn size costs 5.",
        definition: "same roles: -(port heading change beyond 0.5 deg) / 30 deg",
    },
    crossing_ahead {
        term: "Passing ahead of a crossing give-way target.",
        weight: 20.0, "Default 20.",
        definition: "-1 per crossing give-way target whose bow own ship crosses this step (Rule 15)",
    },
    stand_on {
        term: "Keeping course and speed as the stand-on ship.",
        weight: 0.1, "Default 0.1 per step of standing on.",
        definition: "crossing stand-on or overtaken role before Rule 17 applies: 1 - min(dev, 2), dev = heading change / 10 deg + speed change / (0.1 speed_max), in [-1, 1]",
    },
    shield {
        term: "The filter's correction.",
        weight: 1.0, "Default 1: a correction of the full speed costs 1.",
        definition: "-correction / speed_max: how far the shield moved the command",
    },
    smoothness {
        term: "Changes of the commanded velocity.",
        weight: 0.1, "Default 0.1.",
        definition: "-norm(commanded_t - commanded_(t-1)) / speed_max (velocities over ground)",
    },
    encounter {
        term: "Own ship's encounters as the audit judges them, when they end.",
        weight: 10.0, "Default 10: a compliant encounter earns 10, one that fails every rule costs 10. At 0 the audit behind it is not run (it costs about a tenth of a step) and the term stays 0.",
        definition: "when an encounter of own ship ends, judged by the encounter audit (searoom.colregs, EnvConfig.audit): +1 if compliant, else -(rules failed / rules that bind own ship); a collision fails every rule; encounters still open when the episode ends are judged then",
    },
}

impl RewardWeights {
    /// Checks every weight; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        for (field, w) in WEIGHT_FIELDS.into_iter().zip(self.as_array()) {
            within(
                field,
                w,
                0.0,
                MAX_WEIGHT,
                "must be finite, >= 0 and at most 1e6",
            )?;
        }
        Ok(())
    }
}

/// Thresholds of the COLREG terms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ColregRewardConfig {
    /// Starboard alteration that counts as clear (degrees, > 0). Default 30: above the 20
    /// degrees at which rule monitors call a manoeuvre apparent.
    pub clear_turn_deg: f64,
    /// A give-way turn is fully early while `tcpa >= early_fraction * t_max` (in `(0, 1]`).
    /// Default 0.5.
    pub early_fraction: f64,
    /// Port heading change per step ignored as noise (degrees, >= 0). Default 0.5.
    pub port_tolerance_deg: f64,
    /// Stand-on heading tolerance (degrees, > 0). Default 10, as rule monitors use.
    pub keep_heading_deg: f64,
    /// Stand-on speed tolerance as a fraction of `speed_max` (> 0). Default 0.1.
    pub keep_speed_fraction: f64,
    /// Rule 17 trigger TCPA (s); `None`: the traffic's `stand_on_act_tcpa` (60 s by default),
    /// so own ship and the targets read Rule 17 alike.
    pub stand_on_act_tcpa: Option<f64>,
}

impl Default for ColregRewardConfig {
    fn default() -> Self {
        Self {
            clear_turn_deg: 30.0,
            early_fraction: 0.5,
            port_tolerance_deg: 0.5,
            keep_heading_deg: 10.0,
            keep_speed_fraction: 0.1,
            stand_on_act_tcpa: None,
        }
    }
}

impl ColregRewardConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        const ANGLE: &str = "must be in [1e-3, 360] degrees";
        within(
            "colreg_rewards.clear_turn_deg",
            self.clear_turn_deg,
            MIN_ANGLE_DEG,
            360.0,
            ANGLE,
        )?;
        within(
            "colreg_rewards.early_fraction",
            self.early_fraction,
            MIN_FRACTION,
            1.0,
            "must be in [1e-3, 1]",
        )?;
        within(
            "colreg_rewards.port_tolerance_deg",
            self.port_tolerance_deg,
            0.0,
            360.0,
            "must be in [0, 360] degrees",
        )?;
        within(
            "colreg_rewards.keep_heading_deg",
            self.keep_heading_deg,
            MIN_ANGLE_DEG,
            360.0,
            ANGLE,
        )?;
        within(
            "colreg_rewards.keep_speed_fraction",
            self.keep_speed_fraction,
            MIN_FRACTION,
            MAX_WEIGHT,
            "must be in [1e-3, 1e6]",
        )?;
        if let Some(t) = self.stand_on_act_tcpa {
            within(
                "colreg_rewards.stand_on_act_tcpa",
                t,
                0.0,
                MAX_DURATION,
                "must be finite, >= 0 and at most 1e6 s",
            )?;
        }
        Ok(())
    }
}

impl RewardTerms {
    /// Each term times its weight.
    pub fn weighted(&self, w: &RewardWeights) -> Self {
        let (t, w) = (self.as_array(), w.as_array());
        Self::from_array(std::array::from_fn(|i| t[i] * w[i]))
    }

    /// The sum of the terms.
    pub fn total(&self) -> f64 {
        self.as_array().iter().sum()
    }
}

/// COLREG rules broken in one step (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RuleViolations {
    /// Rule 14: a port turn in a head-on encounter.
    pub rule14: bool,
    /// Rule 15: crossing ahead of the stand-on ship.
    pub rule15: bool,
    /// Rule 16: a port turn as the give-way ship of a crossing.
    pub rule16: bool,
    /// Rule 17: course or speed not kept as the stand-on ship before Rule 17 lets it act.
    pub rule17: bool,
}

impl RuleViolations {
    /// Flag names, in the order of [`RuleViolations::as_array`].
    pub const NAMES: [&'static str; 4] = ["rule14", "rule15", "rule16", "rule17"];

    /// Every flag.
    pub fn as_array(&self) -> [bool; 4] {
        [self.rule14, self.rule15, self.rule16, self.rule17]
    }

    /// Whether any rule was broken.
    pub fn any(&self) -> bool {
        self.as_array().iter().any(|&b| b)
    }
}
