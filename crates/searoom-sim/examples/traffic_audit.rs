//! Judges COLREG-reactive traffic by the encounter audit: in a family's scenarios with every
//! target COLREG-reactive and own ship holding its course and speed (a stand-on or give-way
//! ship that never acts), each target's encounters with every other ship are audited with the
//! target as own ship. `traffic_audit FAMILY N_TARGETS EPISODES [FIRST_SEED]` prints the
//! compliant share per role, the most common failed checks and the collisions.

use std::collections::BTreeMap;

use searoom_sim::colreg::audit::{AuditConfig, Track, audit};
use searoom_sim::scenario::families::TargetBehaviour;
use searoom_sim::{Command, FamilyParams, World, generate_by_name};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let family = args.get(1).map_or("multi_ship", String::as_str);
    let n_ships: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(4);
    let episodes: u64 = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(50);
    let first: u64 = args.get(4).and_then(|a| a.parse().ok()).unwrap_or(0);
    let params = FamilyParams {
        n_ships,
        behaviour: TargetBehaviour::Colreg,
        ..Default::default()
    };
    let config = AuditConfig::default();
    let mut by_role: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let mut failures: BTreeMap<String, usize> = BTreeMap::new();
    let mut collisions = 0usize;
    for seed in first..first + episodes {
        let sc = generate_by_name(family, seed, &params).expect("family");
        let mut world = World::new(&sc, seed).expect("valid scenario");
        let n = world.targets().len() + 1;
        let mut t = Vec::new();
        let mut rec: Vec<[Vec<f64>; 4]> = vec![Default::default(); n];
        let steps = (sc.time_limit / sc.dt) as usize;
        for k in 0..=steps {
            t.push(k as f64 * sc.dt);
            let ships = std::iter::once(world.own()).chain(world.targets().iter());
            for (r, s) in rec.iter_mut().zip(ships) {
                r[0].push(s.state.position.x);
                r[1].push(s.state.position.y);
                r[2].push(s.state.heading);
                r[3].push(s.state.speed);
            }
            if k == steps {
                break;
            }
            let hold = Command::hold(&world.own().state);
            let ev = world.step(hold);
            collisions += ev.traffic_collisions().len();
        }
        let ships: Vec<_> = std::iter::once(world.own())
            .chain(world.targets().iter())
            .map(|s| (s.preset.length, s.radius))
            .collect();
        let track = |i: usize| Track {
            length: ships[i].0,
            radius: ships[i].1,
            x: &rec[i][0],
            y: &rec[i][1],
            heading: &rec[i][2],
            speed: &rec[i][3],
        };
        for me in 1..n {
            let others: Vec<_> = (0..n).filter(|&j| j != me).map(track).collect();
            for v in audit(&t, &track(me), &others, &config).expect("audit") {
                let e = by_role.entry(format!("{:?}", v.encounter)).or_default();
                e.0 += 1;
                e.1 += usize::from(v.compliant);
                for c in v.checks.iter().filter(|c| !c.passed) {
                    *failures.entry(c.name.to_string()).or_default() += 1;
                }
            }
        }
    }
    let (total, ok) = by_role.values().fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    println!(
        "{family}, {n_ships} COLREG targets, seeds {first}..{}: {ok}/{total} target encounters compliant ({:.1} %), {collisions} traffic collision events",
        first + episodes,
        100.0 * ok as f64 / total.max(1) as f64
    );
    for (role, (n, k)) in &by_role {
        println!("  {role}: {k}/{n}");
    }
    let mut f: Vec<_> = failures.into_iter().collect();
    f.sort_by_key(|x| std::cmp::Reverse(x.1));
    for (name, count) in f.iter().take(6) {
        println!("  failed {name}: {count}");
    }
}
