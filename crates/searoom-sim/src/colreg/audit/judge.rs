//! The checks of one encounter from its figures (see the parent module's docs for each
//! criterion); the figures are gathered sample by sample in [`super::stream`].

use super::running::Onset;
use super::stream::SLACK;
use super::{
    AuditConfig, Check, EncounterVerdict, EndReason, Figures, RULES, RuleVerdict, Verdict,
    applicable_rules,
};
use crate::colreg::Encounter;

/// Give-way figures over the samples from onset (to the pass, once the encounter is over).
#[derive(Debug, Clone, Copy)]
pub(super) struct GiveWayFigures {
    pub(super) max_starboard_deg: f64,
    pub(super) max_port_deg: f64,
    /// Infinite while own speed at onset is zero.
    pub(super) min_speed_ratio: f64,
    /// When the alteration (or speed cut) first reached its substantial size, and when that
    /// manoeuvre began.
    pub(super) action_t: Option<f64>,
    pub(super) action_begin_t: Option<f64>,
}

impl Default for GiveWayFigures {
    fn default() -> Self {
        Self {
            max_starboard_deg: 0.0,
            max_port_deg: 0.0,
            min_speed_ratio: f64::INFINITY,
            action_t: None,
            action_begin_t: None,
        }
    }
}

/// Stand-on figures over the samples from onset to the Rule 17 point or the pass.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct StandOnFigures {
    pub(super) max_course_deviation_deg: f64,
    pub(super) max_speed_deviation: f64,
    pub(super) excused_samples: usize,
    /// When the course (speed) first left its tolerance.
    pub(super) course_t: Option<f64>,
    pub(super) speed_t: Option<f64>,
}

/// An ended encounter's figures, before the verdict is written out.
#[derive(Debug, Clone, Copy)]
pub(super) struct Outcome {
    pub(super) onset: Onset,
    pub(super) end_t: f64,
    pub(super) end: EndReason,
    pub(super) min_range: f64,
    pub(super) pass_t: f64,
    /// Head-on: the target's relative bearing at the pass.
    pub(super) pass_bearing_deg: f64,
    pub(super) give_way: GiveWayFigures,
    /// Crossing give-way: the largest distances ahead of the stand-on ship (positive) and
    /// astern (negative) at which own ship crossed her course line.
    pub(super) bow_crossing: (Option<f64>, Option<f64>),
    pub(super) rule17_t: Option<f64>,
    pub(super) stand_on: StandOnFigures,
    /// Crossing stand-on with the Rule 17 point before the pass: the largest port alteration
    /// after it.
    pub(super) port_after_rule17: Option<f64>,
}

fn fmt_t(t: f64) -> String {
    format!("t = {t:.1} s")
}

/// A check's name, its rules, whether it passed, and its reason (written only when asked).
type Visit<'a> = dyn FnMut(&'static str, &'static [&'static str], bool, &dyn Fn() -> String) + 'a;

impl Outcome {
    fn min_speed_ratio(&self) -> f64 {
        let r = self.give_way.min_speed_ratio;
        if r.is_finite() { r } else { 1.0 }
    }

    /// Every check in report order.
    fn visit(&self, c: &AuditConfig, f: &mut Visit<'_>) {
        let s = &self.onset;
        let (min_range, collision) = (self.min_range, s.collision_distance);
        f(
            "no_collision",
            applicable_rules(s.role),
            min_range >= collision,
            &|| format!("least range {min_range:.1} m, collision below {collision:.1} m"),
        );
        if s.role.is_give_way() {
            self.give_way(c, f);
        } else if s.role.is_stand_on() {
            self.stand_on(c, f);
        }
    }

    fn give_way(&self, c: &AuditConfig, f: &mut Visit<'_>) {
        let s = &self.onset;
        let g = &self.give_way;
        let (stbd, port) = (g.max_starboard_deg, g.max_port_deg);
        let ratio = self.min_speed_ratio();
        let what = || {
            format!(
                "largest alteration {stbd:.1} deg to starboard, {port:.1} to port, least speed \
                 {:.0} % of onset",
                100.0 * ratio
            )
        };
        let min_alt = c.min_alteration_deg;
        match g.action_t {
            None => {
                let why = || {
                    format!(
                        "no alteration of {min_alt} deg nor speed cut to {:.0} % before the pass ({})",
                        100.0 * (1.0 - c.min_speed_cut),
                        what()
                    )
                };
                f("early", &["rule16"], false, &why);
                f("substantial", &["rule8", "rule16"], false, &why);
            }
            Some(ta) => {
                let deadline = s.deadline_t;
                let why = || {
                    format!(
                        "substantial at {} (begun at {}), deadline {} (TCPA {:.1} s at onset fell \
                         to {:.0} %)",
                        fmt_t(ta),
                        fmt_t(g.action_begin_t.unwrap_or(ta)),
                        fmt_t(deadline),
                        s.relative.tcpa,
                        100.0 * c.early_fraction
                    )
                };
                f("early", &["rule16"], ta <= deadline, &why);
                f("substantial", &["rule8", "rule16"], true, &what);
            }
        }
        let rules: &'static [&'static str] = if s.role == Encounter::Overtaking {
            &["rule8", "rule13"]
        } else {
            &["rule8"]
        };
        let (min_range, pass_t, d_pass) = (self.min_range, self.pass_t, s.d_pass);
        f(
            "well_clear",
            rules,
            min_range >= d_pass * (1.0 - SLACK),
            &|| {
                format!(
                    "least range {min_range:.1} m at {}, passing distance {d_pass:.1} m",
                    fmt_t(pass_t)
                )
            },
        );
        let tol = c.port_tolerance_deg;
        let no_port_turn = |f: &mut Visit<'_>, rules: &'static [&'static str]| {
            f("no_port_turn", rules, port <= tol + SLACK, &|| {
                format!("largest alteration to port {port:.1} deg before the pass, tolerance {tol}")
            });
        };
        match s.role {
            Encounter::HeadOn => {
                f("starboard", &["rule14"], stbd >= min_alt - SLACK, &|| {
                    format!("largest starboard alteration {stbd:.1} deg, needs {min_alt}")
                });
                no_port_turn(f, &["rule14"]);
                let bearing = self.pass_bearing_deg;
                f("port_to_port", &["rule14"], bearing >= 180.0, &|| {
                    format!("target at relative bearing {bearing:.1} deg at the pass")
                });
            }
            Encounter::CrossingGiveWay => {
                no_port_turn(f, &["rule15"]);
                let (ahead, astern) = self.bow_crossing;
                f(
                    "astern",
                    &["rule15"],
                    ahead.is_none(),
                    &|| match (ahead, astern) {
                        (Some(d), _) => {
                            format!("crossed the stand-on ship's course {d:.1} m ahead of her")
                        }
                        (None, Some(d)) => {
                            format!("crossed the stand-on ship's course {:.1} m astern", -d)
                        }
                        (None, None) => "did not cross the stand-on ship's course line".to_string(),
                    },
                );
            }
            _ => {}
        }
    }

    fn stand_on(&self, c: &AuditConfig, f: &mut Visit<'_>) {
        let st = &self.stand_on;
        let until = || match self.rule17_t {
            Some(t17) if t17 <= self.pass_t => format!("the Rule 17 point at {}", fmt_t(t17)),
            _ => format!("the pass at {}", fmt_t(self.pass_t)),
        };
        let course_dev = st.max_course_deviation_deg;
        f(
            "kept_course",
            &["rule17"],
            st.course_t.is_none(),
            &|| match st.course_t {
                Some(tc) => format!(
                    "course changed by {course_dev:.1} deg (beyond {} from {}) before {}",
                    c.stand_on_course_deg,
                    fmt_t(tc),
                    until()
                ),
                None => format!("course kept within {course_dev:.1} deg until {}", until()),
            },
        );
        let speed_dev = st.max_speed_deviation;
        f(
            "kept_speed",
            &["rule17"],
            st.speed_t.is_none(),
            &|| match st.speed_t {
                Some(ts) => format!(
                    "speed changed by {:.0} % (beyond {:.0} % from {}) before {}",
                    100.0 * speed_dev,
                    100.0 * c.stand_on_speed,
                    fmt_t(ts),
                    until()
                ),
                None => format!(
                    "speed kept within {:.0} % until {}",
                    100.0 * speed_dev,
                    until()
                ),
            },
        );
        if self.onset.role == Encounter::CrossingStandOn
            && let Some(port) = self.port_after_rule17
        {
            let tol = c.port_tolerance_deg;
            f(
                "no_port_turn_after_point",
                &["rule17"],
                port <= tol + SLACK,
                &|| {
                    format!(
                        "largest alteration to port after the Rule 17 point {port:.1} deg, \
                         tolerance {tol}"
                    )
                },
            );
        }
    }

    /// The number of rules failed and the number that bind own ship; writes no words.
    pub(super) fn rule_counts(&self, c: &AuditConfig) -> (usize, usize) {
        let applicable = applicable_rules(self.onset.role);
        let mut failed = [false; RULES.len()];
        self.visit(c, &mut |_, rules, passed, _| {
            if !passed {
                for (i, rule) in RULES.iter().enumerate() {
                    failed[i] |= rules.contains(rule);
                }
            }
        });
        (failed.iter().filter(|&&x| x).count(), applicable.len())
    }

    /// The verdict with its reasons and figures.
    pub(super) fn verdict(&self, c: &AuditConfig) -> EncounterVerdict {
        let s = &self.onset;
        let mut checks = Vec::new();
        self.visit(c, &mut |name, rules, passed, reason| {
            checks.push(Check {
                name,
                rules,
                passed,
                reason: reason(),
            });
        });
        let applicable = applicable_rules(s.role);
        let rules: Vec<RuleVerdict> = RULES
            .iter()
            .map(|&rule| {
                if !applicable.contains(&rule) {
                    return RuleVerdict {
                        rule,
                        verdict: Verdict::NotApplicable,
                        reasons: Vec::new(),
                    };
                }
                let reasons: Vec<String> = checks
                    .iter()
                    .filter(|ch| !ch.passed && ch.rules.contains(&rule))
                    .map(|ch| format!("{}: {}", ch.name, ch.reason))
                    .collect();
                RuleVerdict {
                    rule,
                    verdict: if reasons.is_empty() {
                        Verdict::Pass
                    } else {
                        Verdict::Fail
                    },
                    reasons,
                }
            })
            .collect();
        let g = &self.give_way;
        let st = &self.stand_on;
        let (give_way, stand_on) = (s.role.is_give_way(), s.role.is_stand_on());
        let figures = Figures {
            tcpa_onset: s.relative.tcpa,
            dcpa_onset: s.relative.dcpa,
            range_onset: s.relative.range,
            bearing_onset_deg: s.bearing_deg,
            course_difference_onset_deg: s.course_difference_deg,
            passing_distance: s.d_pass,
            horizon: s.horizon,
            collision_distance: s.collision_distance,
            deadline_t: s.deadline_t,
            min_range: self.min_range,
            pass_t: self.pass_t,
            max_starboard_deg: if give_way { g.max_starboard_deg } else { 0.0 },
            max_port_deg: if give_way { g.max_port_deg } else { 0.0 },
            min_speed_ratio: if give_way {
                self.min_speed_ratio()
            } else {
                1.0
            },
            action_t: g.action_t.filter(|_| give_way),
            action_begin_t: g.action_begin_t.filter(|_| give_way),
            bow_crossing_range: if s.role == Encounter::CrossingGiveWay {
                self.bow_crossing.0.or(self.bow_crossing.1)
            } else {
                None
            },
            rule17_t: self.rule17_t.filter(|_| stand_on),
            max_course_deviation_deg: stand_on.then_some(st.max_course_deviation_deg),
            max_speed_deviation: stand_on.then_some(st.max_speed_deviation),
            port_after_rule17_deg: self
                .port_after_rule17
                .filter(|_| s.role == Encounter::CrossingStandOn),
            excused_samples: if stand_on { st.excused_samples } else { 0 },
        };
        EncounterVerdict {
            target: s.target,
            encounter: s.role,
            onset_t: s.t,
            end_t: self.end_t,
            end_reason: self.end,
            compliant: rules.iter().all(|r| r.verdict != Verdict::Fail),
            checks,
            rules,
            figures,
        }
    }
}
