//! The `encounter` reward term against the encounter audit of the same episode's record: on
//! every step the term equals the score of the encounters the audit ends with the sample
//! before it (the last step also those it closes at the record's end).

use super::*;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::{AuditConfig, ManoeuvreConfig, Shield, ShieldConfig, Track, audit};

/// One ship's samples over an episode.
#[derive(Default)]
struct Record {
    x: Vec<f64>,
    y: Vec<f64>,
    heading: Vec<f64>,
    speed: Vec<f64>,
}

impl Record {
    fn push(&mut self, s: &searoom_sim::VesselState) {
        self.x.push(s.position.x);
        self.y.push(s.position.y);
        self.heading.push(s.heading);
        self.speed.push(s.speed);
    }

    fn track(&self, length: f64, radius: f64) -> Track<'_> {
        Track {
            length,
            radius,
            x: &self.x,
            y: &self.y,
            heading: &self.heading,
            speed: &self.speed,
        }
    }
}

fn score(v: &searoom_sim::EncounterVerdict) -> f64 {
    let binding = v
        .rules
        .iter()
        .filter(|r| r.verdict != searoom_sim::Verdict::NotApplicable)
        .count();
    let failed = v
        .rules
        .iter()
        .filter(|r| r.verdict == searoom_sim::Verdict::Fail)
        .count();
    if failed == 0 {
        1.0
    } else {
        -(failed as f64) / binding as f64
    }
}

/// Runs one episode; returns (encounters, compliant) after checking the term step by step.
fn check_episode<F: VelocityFilter>(
    env: &mut Env<F>,
    family: &str,
    seed: u64,
    hold: bool,
) -> (usize, usize) {
    let sc = generate_by_name(family, seed, &FamilyParams::default()).unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    env.reset(&sc, seed, &mut obs).unwrap();
    let world = env.world().unwrap();
    let n = world.targets().len();
    let mut records: Vec<Record> = (0..=n).map(|_| Record::default()).collect();
    let record = |records: &mut Vec<Record>, w: &searoom_sim::World| {
        for (r, s) in records.iter_mut().zip(w.ships()) {
            r.push(&s.state);
        }
    };
    record(&mut records, world);
    let mut policy = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut terms = Vec::new();
    loop {
        let a = if hold {
            [1.0, 0.0]
        } else {
            [
                policy.random_range(-1.0..=1.0),
                policy.random_range(-1.0..=1.0),
            ]
        };
        let o = env.step(Action::Continuous(a), &mut obs).unwrap();
        record(&mut records, env.world().unwrap());
        terms.push(o.raw_terms.encounter);
        if o.terminated || o.truncated {
            break;
        }
    }
    let world = env.world().unwrap();
    let ships = world.ships();
    let t: Vec<f64> = (0..records[0].x.len())
        .map(|k| k as f64 * world.dt())
        .collect();
    let own = records[0].track(ships[0].preset.length, ships[0].radius);
    let targets: Vec<Track<'_>> = records[1..]
        .iter()
        .zip(&ships[1..])
        .map(|(r, s)| r.track(s.preset.length, s.radius))
        .collect();
    let verdicts = audit(&t, &own, &targets, &AuditConfig::default()).unwrap();
    // Sample k is judged on step k + 1; the last sample on the last step.
    let last = terms.len();
    let mut expected = vec![0.0; last];
    for v in &verdicts {
        let k = (v.end_t / world.dt()).round() as usize;
        expected[(k + 1).min(last) - 1] += score(v);
    }
    for (step, (got, want)) in terms.iter().zip(&expected).enumerate() {
        assert!(
            (got - want).abs() < 1e-9,
            "{family} seed {seed} step {}: term {got}, audit {want}",
            step + 1
        );
    }
    (
        verdicts.len(),
        verdicts.iter().filter(|v| v.compliant).count(),
    )
}

#[test]
fn encounter_term_equals_the_audit_of_the_episode() {
    let colreg = Shield::new(ShieldConfig {
        colreg_manoeuvre: Some(ManoeuvreConfig::default()),
        ..ShieldConfig::default()
    })
    .unwrap();
    let mut shielded = Env::new(EnvConfig::default(), colreg).unwrap();
    let mut plain = Env::new(EnvConfig::default(), Unshielded).unwrap();
    let (mut total, mut compliant) = (0, 0);
    for family in [
        "head_on",
        "crossing_give_way",
        "crossing_stand_on",
        "overtaking",
        "multi_ship",
        "harbour",
    ] {
        for seed in 0..4 {
            for (n, c) in [
                check_episode(&mut shielded, family, seed, true),
                check_episode(&mut plain, family, seed, true),
                check_episode(&mut plain, family, seed + 100, false),
            ] {
                total += n;
                compliant += c;
            }
        }
    }
    // Both kinds of verdict occur, so the comparison covers both signs of the term.
    assert!(total >= 100, "{total} encounters");
    assert!(
        compliant > 10 && compliant + 10 < total,
        "{compliant} of {total}"
    );
}

#[test]
fn encounter_term_rewards_a_compliant_give_way_and_penalises_holding_on() {
    let run = |shielded: bool| -> f64 {
        let sc = generate_by_name("crossing_give_way", 3, &FamilyParams::default()).unwrap();
        let filter = Shield::new(ShieldConfig {
            colreg_manoeuvre: shielded.then(ManoeuvreConfig::default),
            mode: if shielded {
                searoom_sim::ShieldMode::Hivo
            } else {
                searoom_sim::ShieldMode::Off
            },
            ..ShieldConfig::default()
        })
        .unwrap();
        let mut env = Env::new(EnvConfig::default(), filter).unwrap();
        let mut obs = vec![0.0; env.observation_len()];
        env.reset(&sc, 3, &mut obs).unwrap();
        let mut sum = 0.0;
        loop {
            let o = env.step(Action::Continuous([1.0, 0.0]), &mut obs).unwrap();
            sum += o.raw_terms.encounter;
            assert_eq!(o.terms.encounter, 10.0 * o.raw_terms.encounter);
            if o.terminated || o.truncated {
                return sum;
            }
        }
    };
    assert_eq!(run(true), 1.0);
    assert!(run(false) < 0.0);
}
