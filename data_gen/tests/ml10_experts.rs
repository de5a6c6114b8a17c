//! Meta-World's scripted experts on the ML10 meta-tasks.

use data_gen::experts::metaworld::{MetaWorldExpert, ScriptedTask};
use data_gen::policy::Policy;
use physics_envs::tasks::ml10::{MetaTask, Ml10, TASKS_PER_META_TASK};
use physics_envs::{EnvOptions, Problem};
use rayon::prelude::*;

/// Ported meta-tasks whose experts do not yet meet the bar on rapier, measured with
/// `cargo run --release -p data_gen --example ml10_experts`: sweep 17/50 (the released block
/// lands short of the goal), peg-insert-side 36/50 (the hand rests on the mocap floor 5 mm
/// higher than MuJoCo's sagging weld holds it, which stalls the policy's descent test); their
/// calibration is open (docs/environments/ml10.md).
const UNCALIBRATED: [MetaTask; 2] = [MetaTask::Sweep, MetaTask::PegInsertSide];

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

/// Every task of a ported meta-task succeeds within its episode, but pick-place's known
/// slipping grasps. The fixture experts' median first-success step lies within ±30 % of
/// Meta-World's own (MuJoCo medians over ML10(seed = 1) tasks 0-14, v2.0.0 policies:
/// door-open 82, drawer-close 79, window-open 87, basketball 118 with v2's reset;
/// button-press-topdown 66 over ML1(seed = 1) tasks 0-9 of its class); the puck scenes keep ML1's bound of 20-90 steps (mpdt's
/// push expert is the pick-and-carry variant, ML1-Push's).
#[test]
fn ported_meta_task_experts_succeed() {
    let p = Ml10::load().unwrap();
    for (m, table) in p.tables().iter().enumerate() {
        if UNCALIBRATED.contains(&table.kind) {
            continue;
        }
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
        // 101-step episodes: the puck slips out of the grasp while it is carried on this one
        // (assets/sawyer/scene.toml, [solver.ml10-pick-place]).
        let allowed: &[usize] = match table.kind {
            MetaTask::PickPlace => &[33],
            _ => &[],
        };
        assert!(
            failed.iter().all(|k| allowed.contains(k)),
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
            other => panic!("no MuJoCo reference for {}", other.id()),
        };
        assert!(
            (lo..=hi).contains(&median),
            "{id}: median first success {median}, expected {lo}-{hi}"
        );
    }
}
