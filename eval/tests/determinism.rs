//! A maze2d evaluation gives bit-identical results on 1 and 2 rayon threads and for a repeated
//! seed, and a different seed changes the episodes.

use eval::{
    BatchPolicy, EpisodeContext, EvalError, EvalTask, RolloutConfig, RolloutOutput, ScoreRefs,
};
use physics_envs::{EnvOptions, Problem, RewardVariant, Split, problem};

/// A scripted controller that reads nothing but the current state (no goal), and folds every
/// state it is shown into a checksum.
#[derive(Default)]
struct StateOnly {
    checksum: u64,
}

impl BatchPolicy for StateOnly {
    fn act(&mut self, contexts: &[EpisodeContext<'_>]) -> Result<Vec<f32>, EvalError> {
        let mut out = Vec::with_capacity(2 * contexts.len());
        for c in contexts {
            let s = c.current_state();
            for x in c.states.iter().chain(c.rtg) {
                self.checksum = self.checksum.rotate_left(5) ^ u64::from(x.to_bits());
            }
            out.push((1.3 * s[1]).sin() - 0.3 * s[2]);
            out.push((0.9 * s[0]).cos() - 0.3 * s[3]);
        }
        Ok(out)
    }
}

fn run(problem: &dyn Problem, threads: usize, seed: u64) -> (RolloutOutput, u64) {
    let tasks: Vec<EvalTask> = problem
        .spec()
        .tasks_in(Split::Test)
        .take(2)
        .map(|t| {
            EvalTask::expert(
                t.index,
                ScoreRefs {
                    random: 0.0,
                    expert: 300.0,
                },
            )
        })
        .collect();
    let config = RolloutConfig::new(seed)
        .episodes_per_task(3)
        .env_options(EnvOptions::default().reward(RewardVariant::Dense));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut policy = StateOnly::default();
    let out = pool
        .install(|| eval::rollout(problem, &tasks, &config, &mut policy))
        .unwrap();
    (out, policy.checksum)
}

fn bits(out: &RolloutOutput) -> Vec<(u32, usize)> {
    out.tasks
        .iter()
        .flat_map(|t| t.episodes.iter().map(|e| (e.ret.to_bits(), e.length)))
        .collect()
}

#[test]
fn one_and_two_threads_give_bit_identical_rollouts() {
    let maze = problem("maze2d").unwrap();
    let (one, sum_one) = run(maze.as_ref(), 1, 3);
    let (two, sum_two) = run(maze.as_ref(), 2, 3);
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(sum_one, sum_two, "the policy saw different states");
    assert_eq!(one.policy_calls, maze.spec().episode_len);
    assert!(
        one.tasks
            .iter()
            .flat_map(|t| &t.episodes)
            .all(|e| e.fault.is_none())
    );
    let (other, _) = run(maze.as_ref(), 2, 4);
    assert_ne!(bits(&one), bits(&other), "the seed must matter");
}
