//! Seeded multi-agent episodes with goal-directed agents behind one shield mode, counting
//! agent-agent collisions, infeasible steps and path lengths (the reciprocity test and the
//! `reciprocity` example share it).

use searoom_sim::angle::wrap_pi;
use searoom_sim::world::OtherBody;
use searoom_sim::{
    Action, EnvConfig, MultiEnv, ShieldConfig, ShieldMode, StepOutcome, Vec2, generate_multi,
};

/// What a run of episodes counted.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    pub episodes: usize,
    /// Agent-agent collisions (each colliding agent counted once per episode).
    pub collisions: usize,
    /// Of those, the ones where neither agent of the pair had a step flagged infeasible
    /// before or at the collision (the pair's reciprocity held on paper, and still they met).
    pub collisions_unflagged: usize,
    /// The first unflagged collision: (episode seed, step, agent, other agent).
    pub first_unflagged: Option<(u64, u64, usize, usize)>,
    /// Steps (of all agents) whose shield found no safe velocity.
    pub infeasible_steps: usize,
    /// Episodes with at least one infeasible step.
    pub infeasible_episodes: usize,
    /// Agents that reached their goal.
    pub goals: usize,
    pub agents: usize,
    /// Sum over agents that reached their goal of path length over straight-line distance.
    pub path_ratio_sum: f64,
}

/// Heads for the goal at full speed: the action whose heading is nearest the goal bearing.
fn goal_action(env: &MultiEnv, agent: usize) -> Action {
    let e = env.agent(agent);
    let (w, vcs) = (e.world().expect("reset"), e.vcs().expect("reset"));
    let (goal, _) = w.goal();
    let d = goal - w.own().state.position;
    let off = wrap_pi(d.y.atan2(d.x) - vcs.heading());
    let hw = vcs.half_width();
    let a = if hw > 0.0 {
        (off / hw).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    Action::Continuous([1.0, a])
}

/// Runs `episodes` seeded episodes of `family` with `n_agents` agents behind `mode`.
pub fn run(family: &str, n_agents: usize, mode: ShieldMode, episodes: usize, seed0: u64) -> Tally {
    let shield = ShieldConfig {
        mode,
        ..ShieldConfig::default()
    };
    let mut env = MultiEnv::new(EnvConfig::default(), shield, n_agents).unwrap();
    let len = env.observation_len();
    let mut obs = vec![0.0f32; n_agents * len];
    let mut outcomes: Vec<Option<StepOutcome>> = vec![None; n_agents];
    let mut actions = vec![Action::Continuous([0.0, 0.0]); n_agents];
    let mut t = Tally::default();
    for e in 0..episodes {
        let seed = seed0 + e as u64;
        let scenario = generate_multi(family, seed, n_agents).unwrap();
        env.reset(&scenario, seed, &mut obs).unwrap();
        let starts: Vec<Vec2> = (0..n_agents)
            .map(|i| env.agent(i).world().unwrap().own().state.position)
            .collect();
        let mut path = vec![0.0; n_agents];
        let mut flagged = vec![false; n_agents];
        let mut any_infeasible = false;
        while !env.is_over() {
            for (i, a) in actions.iter_mut().enumerate() {
                if env.is_present(i) {
                    *a = goal_action(&env, i);
                }
            }
            let before: Vec<Vec2> = (0..n_agents)
                .map(|i| env.agent(i).world().unwrap().own().state.position)
                .collect();
            env.step(&actions, &mut obs, &mut outcomes).unwrap();
            // Flags first: a pair's collision counts as flagged by either agent's step.
            for (i, o) in outcomes.iter().enumerate() {
                if o.is_some_and(|o| o.filter.infeasible) {
                    flagged[i] = true;
                    any_infeasible = true;
                    t.infeasible_steps += 1;
                }
            }
            for (i, o) in outcomes.iter().enumerate() {
                let Some(o) = o else { continue };
                let w = env.agent(i).world().unwrap();
                path[i] += (w.own().state.position - before[i]).norm();
                // Every other ship is an agent in these families, its id its index.
                for c in w.events().collisions() {
                    let OtherBody::Target { id, .. } = c.other else {
                        continue;
                    };
                    let j = id as usize;
                    t.collisions += 1;
                    if !flagged[i] && !flagged[j] {
                        t.collisions_unflagged += 1;
                        t.first_unflagged.get_or_insert((seed, o.events.step, i, j));
                    }
                }
                if o.events.goal_reached {
                    t.goals += 1;
                    let (goal, radius) = w.goal();
                    t.path_ratio_sum += path[i] / ((goal - starts[i]).norm() - radius);
                }
            }
        }
        t.episodes += 1;
        t.agents += n_agents;
        t.infeasible_episodes += usize::from(any_infeasible);
    }
    t
}
