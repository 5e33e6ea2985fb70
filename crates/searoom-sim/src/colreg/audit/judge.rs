//! The checks of one encounter (see the parent module's docs for each criterion).

use super::{
    AuditConfig, Check, EncounterExtent, EncounterVerdict, Figures, Kinematics, RULES, RuleVerdict,
    Verdict, applicable_rules, at_risk, relative,
};
use crate::angle::{course_difference, relative_bearing, unit, wrap_pi};
use crate::colreg::Encounter;

/// Own alteration at sample `k` from heading `h0`, starboard positive (degrees).
fn alteration(own: &Kinematics, k: usize, h0: f64) -> f64 {
    -wrap_pi(own.heading[k] - h0).to_degrees()
}

/// Slack on every threshold, so that a value equal to a threshold meets it whatever the
/// rounding of the angles and ratios it comes from.
const SLACK: f64 = 1e-9;

fn fmt_t(t: f64) -> String {
    format!("t = {t:.1} s")
}

struct Judge<'a> {
    t: &'a [f64],
    own: &'a Kinematics,
    tgt: &'a Kinematics,
    c: &'a AuditConfig,
    extent: EncounterExtent,
    fig: Figures,
    checks: Vec<Check>,
}

impl Judge<'_> {
    fn check(&mut self, name: &'static str, rules: &'static [&'static str], ok: bool, why: String) {
        self.checks.push(Check {
            name,
            rules,
            passed: ok,
            reason: why,
        });
    }

    fn give_way(&mut self, k_pass: usize) {
        let s = self.extent;
        let (own, c) = (self.own, self.c);
        let h0 = own.heading[s.k0];
        let s0 = own.speed[s.k0];
        let cut_level = 1.0 - c.min_speed_cut;
        // How far the manoeuvre has gone, 1 = substantial.
        let size = |k: usize| {
            let turn = alteration(own, k, h0).abs() / c.min_alteration_deg;
            let cut = if s0 > 0.0 {
                (1.0 - own.speed[k] / s0) / c.min_speed_cut
            } else {
                0.0
            };
            turn.max(cut)
        };
        let (mut stbd, mut port, mut ratio) = (0f64, 0f64, f64::INFINITY);
        let mut k_sub = None;
        for k in s.k0..=k_pass {
            if !own.present[k] {
                continue;
            }
            let a = alteration(own, k, h0);
            stbd = stbd.max(a);
            port = port.max(-a);
            if s0 > 0.0 {
                ratio = ratio.min(own.speed[k] / s0);
            }
            if k_sub.is_none() && size(k) >= 1.0 - SLACK {
                k_sub = Some(k);
            }
        }
        let k_begin = k_sub.map(|ks| {
            (s.k0..ks)
                .rev()
                .find(|&k| own.present[k] && size(k) <= 0.1)
                .map_or(s.k0, |k| k + 1)
        });
        let fig = &mut self.fig;
        fig.max_starboard_deg = stbd;
        fig.max_port_deg = port;
        fig.min_speed_ratio = if ratio.is_finite() { ratio } else { 1.0 };
        fig.action_t = k_sub.map(|k| self.t[k]);
        fig.action_begin_t = k_begin.map(|k| self.t[k]);
        let deadline = fig.deadline_t;
        let what = format!(
            "largest alteration {stbd:.1} deg to starboard, {port:.1} to port, least speed \
             {:.0} % of onset",
            100.0 * fig.min_speed_ratio
        );
        let min_alt = c.min_alteration_deg;
        match k_sub {
            None => {
                let why = format!(
                    "no alteration of {min_alt} deg nor speed cut to {:.0} % before the pass ({what})",
                    100.0 * cut_level
                );
                self.check("early", &["rule16"], false, why.clone());
                self.check("substantial", &["rule8", "rule16"], false, why);
            }
            Some(k) => {
                let (ta, early) = (self.t[k], self.t[k] <= deadline);
                let why = format!(
                    "substantial at {} (begun at {}), deadline {} (TCPA {:.1} s at onset fell \
                     to {:.0} %)",
                    fmt_t(ta),
                    fmt_t(self.fig.action_begin_t.unwrap_or(ta)),
                    fmt_t(deadline),
                    s.onset.tcpa,
                    100.0 * c.early_fraction
                );
                self.check("early", &["rule16"], early, why);
                self.check("substantial", &["rule8", "rule16"], true, what.clone());
            }
        }
        let f = self.fig;
        let ok = f.min_range >= s.d_pass * (1.0 - SLACK);
        let rules: &'static [&'static str] = if s.role == Encounter::Overtaking {
            &["rule8", "rule13"]
        } else {
            &["rule8"]
        };
        let why = format!(
            "least range {:.1} m at {}, passing distance {:.1} m",
            f.min_range,
            fmt_t(f.pass_t),
            s.d_pass
        );
        self.check("well_clear", rules, ok, why);
        match s.role {
            Encounter::HeadOn => {
                let why = format!("largest starboard alteration {stbd:.1} deg, needs {min_alt}");
                self.check("starboard", &["rule14"], stbd >= min_alt - SLACK, why);
                self.no_port_turn(&["rule14"], port);
                let bearing =
                    relative_bearing(own.p[k_pass], own.heading[k_pass], self.tgt.p[k_pass])
                        .to_degrees();
                let port_side = bearing >= 180.0;
                let why = format!("target at relative bearing {bearing:.1} deg at the pass");
                self.check("port_to_port", &["rule14"], port_side, why);
            }
            Encounter::CrossingGiveWay => {
                self.no_port_turn(&["rule15"], port);
                self.astern();
            }
            _ => {}
        }
    }

    fn no_port_turn(&mut self, rules: &'static [&'static str], port: f64) {
        let tol = self.c.port_tolerance_deg;
        let why =
            format!("largest alteration to port {port:.1} deg before the pass, tolerance {tol}");
        self.check("no_port_turn", rules, port <= tol + SLACK, why);
    }

    /// Rule 15: own ship must not cross the stand-on ship's course line ahead of her.
    fn astern(&mut self) {
        let s = self.extent;
        let (own, tgt) = (self.own, self.tgt);
        let frame = |k: usize| {
            let d = own.p[k] - tgt.p[k];
            let u = unit(tgt.heading[k]);
            (u.dot(&d), u.x * d.y - u.y * d.x)
        };
        let mut ahead: Option<f64> = None;
        let mut astern: Option<f64> = None;
        for k in s.k0 + 1..=s.k_end {
            if !(own.present[k] && own.present[k - 1] && tgt.present[k] && tgt.present[k - 1]) {
                continue;
            }
            let (f0, l0) = frame(k - 1);
            let (f1, l1) = frame(k);
            if l0 == 0.0 || l0.signum() == l1.signum() && l1 != 0.0 {
                continue;
            }
            let f = f0 + (f1 - f0) * (l0 / (l0 - l1));
            if f > 0.0 {
                ahead = Some(ahead.map_or(f, |a: f64| a.max(f)));
            } else {
                astern = Some(astern.map_or(f, |a: f64| a.max(f)));
            }
        }
        self.fig.bow_crossing_range = ahead.or(astern);
        let why = match (ahead, astern) {
            (Some(f), _) => format!("crossed the stand-on ship's course {f:.1} m ahead of her"),
            (None, Some(f)) => format!("crossed the stand-on ship's course {:.1} m astern", -f),
            (None, None) => "did not cross the stand-on ship's course line".to_string(),
        };
        self.check("astern", &["rule15"], ahead.is_none(), why);
    }

    fn stand_on(&mut self, k_pass: usize, excused: &[bool]) {
        let s = self.extent;
        let (own, tgt, c) = (self.own, self.tgt, self.c);
        let deadline = self.fig.deadline_t;
        let k17 = (s.k0..=s.k_end).find(|&k| {
            self.t[k] >= deadline && own.present[k] && tgt.present[k] && {
                let r = relative(own, tgt, k);
                at_risk(&r, s.d_pass, s.horizon)
            }
        });
        self.fig.rule17_t = k17.map(|k| self.t[k]);
        let k_stop = k17.map_or(k_pass, |k| k.min(k_pass));
        let (mut h_ref, mut s_ref) = (own.heading[s.k0], own.speed[s.k0]);
        let (mut course_dev, mut speed_dev) = (0f64, 0f64);
        let (mut rebase, mut n_excused) = (false, 0usize);
        let (mut t_course, mut t_speed) = (None, None);
        let window = s.k0..k_stop.max(s.k0 + 1).min(s.k_end + 1);
        for (k, &excused) in excused
            .iter()
            .enumerate()
            .take(window.end)
            .skip(window.start)
        {
            if !own.present[k] {
                continue;
            }
            if excused {
                n_excused += 1;
                rebase = true;
                continue;
            }
            if rebase {
                (h_ref, s_ref, rebase) = (own.heading[k], own.speed[k], false);
            }
            let a = alteration(own, k, h_ref).abs();
            let sd = (own.speed[k] - s_ref).abs() / s_ref.max(0.1);
            if a > c.stand_on_course_deg + SLACK && t_course.is_none() {
                t_course = Some(self.t[k]);
            }
            if sd > c.stand_on_speed + SLACK && t_speed.is_none() {
                t_speed = Some(self.t[k]);
            }
            course_dev = course_dev.max(a);
            speed_dev = speed_dev.max(sd);
        }
        self.fig.max_course_deviation_deg = Some(course_dev);
        self.fig.max_speed_deviation = Some(speed_dev);
        self.fig.excused_samples = n_excused;
        let until = match k17 {
            Some(k) if k <= k_pass => format!("the Rule 17 point at {}", fmt_t(self.t[k])),
            _ => format!("the pass at {}", fmt_t(self.t[k_pass])),
        };
        let why = match t_course {
            Some(tc) => format!(
                "course changed by {course_dev:.1} deg (beyond {} from {}) before {until}",
                c.stand_on_course_deg,
                fmt_t(tc)
            ),
            None => format!("course kept within {course_dev:.1} deg until {until}"),
        };
        self.check("kept_course", &["rule17"], t_course.is_none(), why);
        let why = match t_speed {
            Some(ts) => format!(
                "speed changed by {:.0} % (beyond {:.0} % from {}) before {until}",
                100.0 * speed_dev,
                100.0 * c.stand_on_speed,
                fmt_t(ts)
            ),
            None => format!("speed kept within {:.0} % until {until}", 100.0 * speed_dev),
        };
        self.check("kept_speed", &["rule17"], t_speed.is_none(), why);
        if s.role == Encounter::CrossingStandOn
            && let Some(k17) = k17.filter(|&k| k <= k_pass)
        {
            let h_at = own.heading[k17];
            let port = (k17..=k_pass)
                .filter(|&k| own.present[k])
                .map(|k| -alteration(own, k, h_at))
                .fold(0f64, f64::max);
            self.fig.port_after_rule17_deg = Some(port);
            let tol = c.port_tolerance_deg;
            let why = format!(
                "largest alteration to port after the Rule 17 point {port:.1} deg, tolerance {tol}"
            );
            self.check(
                "no_port_turn_after_point",
                &["rule17"],
                port <= tol + SLACK,
                why,
            );
        }
    }
}

pub(super) fn judge(
    t: &[f64],
    own: &Kinematics,
    tgt: &Kinematics,
    c: &AuditConfig,
    extent: EncounterExtent,
    excused: &[bool],
) -> EncounterVerdict {
    let s = extent;
    let collision_distance = own.radius + tgt.radius;
    let (mut k_pass, mut min_range) = (s.k0, f64::INFINITY);
    for k in s.k0..=s.k_end {
        if own.present[k] && tgt.present[k] {
            let r = (tgt.p[k] - own.p[k]).norm();
            if r < min_range {
                (k_pass, min_range) = (k, r);
            }
        }
    }
    let h0 = own.heading[s.k0];
    let fig = Figures {
        tcpa_onset: s.onset.tcpa,
        dcpa_onset: s.onset.dcpa,
        range_onset: s.onset.range,
        bearing_onset_deg: relative_bearing(own.p[s.k0], h0, tgt.p[s.k0]).to_degrees(),
        course_difference_onset_deg: course_difference(h0, tgt.heading[s.k0]).to_degrees(),
        passing_distance: s.d_pass,
        horizon: s.horizon,
        collision_distance,
        deadline_t: t[s.k0] + (1.0 - c.early_fraction) * s.onset.tcpa,
        min_range,
        pass_t: t[k_pass],
        min_speed_ratio: 1.0,
        ..Figures::default()
    };
    let mut j = Judge {
        t,
        own,
        tgt,
        c,
        extent,
        fig,
        checks: Vec::new(),
    };
    let collided = min_range < collision_distance;
    let why = format!("least range {min_range:.1} m, collision below {collision_distance:.1} m");
    j.check("no_collision", applicable_rules(s.role), !collided, why);
    if s.role.is_give_way() {
        j.give_way(k_pass);
    } else if s.role.is_stand_on() {
        j.stand_on(k_pass, excused);
    }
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
            let reasons: Vec<String> = j
                .checks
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
    EncounterVerdict {
        target: s.target,
        encounter: s.role,
        onset_t: t[s.k0],
        end_t: t[s.k_end],
        end_reason: s.end,
        compliant: rules.iter().all(|r| r.verdict != Verdict::Fail),
        checks: j.checks,
        rules,
        figures: j.fig,
    }
}
