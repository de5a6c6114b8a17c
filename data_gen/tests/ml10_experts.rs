//! Meta-World's scripted experts on the ML10 meta-tasks.

use data_gen::experts::metaworld::{MetaWorldExpert, ScriptedTask};
use data_gen::policy::Policy;
use physics_envs::tasks::ml10::{MetaTask, Ml10, TASKS_PER_META_TASK};
use physics_envs::{EnvOptions, Problem};
use rayon::prelude::*;

/// The first success step of task `k` of meta-task position `m` (the episode ends there), and
/// whether the goal slot stayed zero.
fn first_success(p: &Ml10, m: usize, policy: ScriptedTask, k: usize) -> (Option<usize>, bool) {
    let task = m * TASKS_PER_META_TASK + k;
    let mut env = p.make_env(task, EnvOptions::default()).unwrap();
    let mut expert = MetaWorldExpert::new(policy);
    let mut obs = env.reset(0);
    let mut hidden = true;
    for t in 0..p.spec().episode_len {
        let step = env.step(&expert.act(&obs, &env.privileged())).unwrap();
        assert!(step.fault.is_none(), "task {task}: physics fault at {t}");
        hidden &= step.obs[36..39] == [0.0; 3];
        if step.success {
            assert!(
                step.terminated,
                "task {task}: success did not end the episode"
            );
            return (Some(t), hidden);
        }
        let done = step.done();
        obs = step.obs;
        if done {
            break;
        }
    }
    (None, hidden)
}

/// Every task of every meta-task succeeds within its episode, and the fixture experts' median first-success step lies within ±30 % of
/// Meta-World's own (MuJoCo medians over ML10(seed = 1) tasks 0-14, v2.0.0 policies:
/// door-open 82, drawer-close 79, window-open 87, sweep 86, peg-insert-side 92 (13 of 15
/// succeed), basketball 118 with v2's reset;
/// button-press-topdown 66 over ML1(seed = 1) tasks 0-9 of its class); the puck scenes keep ML1's bound of 20-90 steps (mpdt's
/// push expert is the pick-and-carry variant, ML1-Push's).
#[test]
fn every_meta_task_expert_succeeds() {
    let p = Ml10::load().unwrap();
    for (m, table) in p.tables().iter().enumerate() {
        let policy = ScriptedTask::for_meta_task(table.kind);
        let results: Vec<(usize, Option<usize>, bool)> = (0..TASKS_PER_META_TASK)
            .into_par_iter()
            .map(|k| {
                let (first, hidden) = first_success(&p, m, policy, k);
                (k, first, hidden)
            })
            .collect();
        let id = table.kind.id();
        assert!(results.iter().all(|r| r.2), "{id}: the goal leaked");
        let failed: Vec<usize> = results
            .iter()
            .filter(|r| r.1.is_none())
            .map(|r| r.0)
            .collect();
        assert!(
            failed.is_empty(),
            "{id}: experts failed on tasks {failed:?}"
        );
        let mut firsts: Vec<usize> = results.iter().filter_map(|r| r.1).collect();
        firsts.sort_unstable();
        let median = firsts[firsts.len() / 2] as f32;
        let (lo, hi) = match table.kind {
            MetaTask::Reach | MetaTask::Push | MetaTask::PickPlace => (20.0, 90.0),
            MetaTask::DoorOpen => (0.7 * 82.0, 1.3 * 82.0),
            MetaTask::DrawerClose => (0.7 * 79.0, 1.3 * 79.0),
            MetaTask::ButtonPressTopdown => (0.7 * 66.0, 1.3 * 66.0),
            MetaTask::Basketball => (0.7 * 118.0, 1.3 * 118.0),
            MetaTask::WindowOpen => (0.7 * 87.0, 1.3 * 87.0),
            MetaTask::Sweep => (0.7 * 86.0, 1.3 * 86.0),
            MetaTask::PegInsertSide => (0.7 * 92.0, 1.3 * 92.0),
        };
        assert!(
            (lo..=hi).contains(&median),
            "{id}: median first success {median}, expected {lo}-{hi}"
        );
    }
}
