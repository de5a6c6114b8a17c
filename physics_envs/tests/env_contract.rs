//! The contract every registered problem keeps, checked on each one the same way: a consistent
//! spec, observations of the stated length inside the declared bounds, one seed giving one episode bit for bit, finite
//! states and rewards under random actions, episodes that end by the stated rule within the
//! time limit, and bad actions refused without touching the state.

use physics_envs::problem::{PROBLEM_IDS, problem};
use physics_envs::seeding::derive_seed;
use physics_envs::{EnvOptions, EpisodeEnd, Problem, Split, Step};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One episode of uniform random actions in [−1, 1]: the observations and steps.
fn random_episode(p: &dyn Problem, task: usize, seed: u64) -> (Vec<Vec<f32>>, Vec<Step>) {
    let spec = p.spec();
    let mut env = p.make_env(task, EnvOptions::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, &[task as u64]));
    let mut obs = vec![env.reset(seed)];
    let mut steps = Vec::new();
    for _ in 0..spec.episode_len {
        let action: Vec<f32> = (0..spec.act_dim)
            .map(|_| rng.random_range(-1.0..=1.0))
            .collect();
        let step = env.step(&action).unwrap();
        let done = step.terminated || step.truncated;
        obs.push(step.obs.clone());
        steps.push(step);
        if done {
            break;
        }
    }
    (obs, steps)
}

fn bits(v: &[Vec<f32>]) -> Vec<u32> {
    v.iter().flatten().map(|x| x.to_bits()).collect()
}

#[test]
fn every_registered_problem_keeps_the_env_contract() {
    for id in PROBLEM_IDS {
        let p = problem(id).unwrap();
        let spec = p.spec();
        assert_eq!(spec.id, id);
        assert!(
            spec.obs_dim > 0 && spec.act_dim > 0 && spec.task_dim > 0,
            "{id}"
        );
        assert_eq!(spec.obs_bounds.dim(), spec.obs_dim, "{id}: bounds");
        assert_eq!(spec.obs_bounds.high.len(), spec.obs_dim, "{id}: bounds");
        for (i, t) in spec.tasks.iter().enumerate() {
            assert_eq!(
                (t.index, t.param.len()),
                (i, spec.task_dim),
                "{id} task {i}"
            );
            assert!(t.param.iter().all(|c| c.is_finite()), "{id} task {i}");
            assert!(
                (1..=spec.episode_len).contains(&t.episode_len),
                "{id} task {i}: limit {} outside 1..={}",
                t.episode_len,
                spec.episode_len
            );
        }
        assert!(
            spec.tasks_in(Split::Train).count() > 0,
            "{id}: no training task"
        );
        assert!(spec.tasks_in(Split::Test).count() > 0, "{id}: no test task");
        assert!(
            !spec.reward_variants.is_empty() && spec.rtg_scale > 0.0,
            "{id}"
        );
        assert!(
            spec.episode_end != EpisodeEnd::Success || spec.has_success,
            "{id}"
        );

        let test = spec.tasks_in(Split::Test).next().unwrap().index;
        // and the task with the shortest limit, where a family has its own (ML10's pick-place)
        let shortest = spec.tasks.iter().min_by_key(|t| t.episode_len).unwrap();
        let mut tasks = vec![0, test];
        if shortest.episode_len < spec.episode_len {
            tasks.push(shortest.index);
        }
        for task in tasks {
            let limit = spec.tasks[task].episode_len;
            let (obs, steps) = random_episode(p.as_ref(), task, 7);
            assert!(
                obs.iter()
                    .all(|o| o.len() == spec.obs_dim && o.iter().all(|x| x.is_finite())),
                "{id} task {task}: an observation of the wrong length or not finite"
            );
            for (t, o) in obs.iter().enumerate() {
                assert_eq!(
                    spec.obs_bounds.first_outside(o),
                    None,
                    "{id} task {task} step {t}: (coordinate, value) outside the declared bounds"
                );
            }
            assert!(
                steps
                    .iter()
                    .all(|s| s.reward.is_finite() && s.fault.is_none()),
                "{id} task {task}"
            );
            let last = steps.last().unwrap();
            assert!(
                steps.len() <= limit,
                "{id} task {task}: past the time limit"
            );
            assert!(
                steps[..steps.len() - 1]
                    .iter()
                    .all(|s| !s.terminated && !s.truncated),
                "{id}"
            );
            if last.truncated && !last.terminated {
                assert_eq!(steps.len(), limit, "{id} task {task}: truncated early");
            } else {
                assert!(last.terminated, "{id} task {task}: the episode never ended");
                assert!(
                    spec.episode_end == EpisodeEnd::Success && last.success
                        || spec.episode_end == EpisodeEnd::TimeLimit,
                    "{id} task {task}: terminated without the stated reason"
                );
            }

            // The same seed gives the same episode bit for bit.
            let (again, _) = random_episode(p.as_ref(), task, 7);
            assert_eq!(
                bits(&obs),
                bits(&again),
                "{id} task {task}: not deterministic"
            );
        }

        // A wrong-length or non-finite action is an error and leaves the episode as it was.
        let mut env = p.make_env(0, EnvOptions::default()).unwrap();
        env.reset(3);
        let zero = vec![0.0; spec.act_dim];
        assert!(env.step(&zero[1..]).is_err(), "{id}: short action accepted");
        let mut nan = zero.clone();
        nan[0] = f32::NAN;
        assert!(env.step(&nan).is_err(), "{id}: NaN action accepted");
        let mut fresh = p.make_env(0, EnvOptions::default()).unwrap();
        fresh.reset(3);
        assert_eq!(
            env.step(&zero).unwrap().obs,
            fresh.step(&zero).unwrap().obs,
            "{id}: a refused action changed the state"
        );
    }
}
