//! Meta-World's scripted experts on the rapier Sawyer, and their datasets.

use data_gen::experts::metaworld::{MetaWorldExpert, ScriptedTask};
use data_gen::policy::Policy;
use data_gen::{Dataset, GenConfig, Quality, generate};
use indicatif::ProgressBar;
use physics_envs::tasks::ml1::{Ml1, Ml1Kind, OBS_DIM};
use physics_envs::{Env, EnvOptions, EpisodeEnd, Split, problem};
use rayon::prelude::*;

const PROBLEMS: [(&str, ScriptedTask); 3] = [
    ("ml1-reach", ScriptedTask::Reach),
    ("ml1-push", ScriptedTask::Push),
    ("ml1-pick-place", ScriptedTask::PickPlace),
];

/// One expert episode of `task`: (first success step, the goal slot of every observation,
/// the puck's highest z). With `stop`, the problem's own episode (it ends at the first success,
/// the author's protocol); without, 500 steps of the environment without episode end or time
/// limit, however fast the task is solved.
fn run(
    id: &str,
    policy: ScriptedTask,
    task: usize,
    stop: bool,
) -> (Option<usize>, Vec<[f32; 3]>, f32) {
    let problem = problem(id).unwrap();
    let (mut env, steps): (Box<dyn Env>, usize) = if stop {
        let env = problem.make_env(task, EnvOptions::default()).unwrap();
        (env, problem.spec().episode_len)
    } else {
        let kind = Ml1Kind::ALL.into_iter().find(|k| k.id() == id).unwrap();
        (
            Box::new(Ml1::load(kind).unwrap().task_env(task).unwrap()),
            500,
        )
    };
    let mut expert = MetaWorldExpert::new(policy);
    let mut obs = env.reset(0);
    expert.reset(0);
    let mut goals = vec![[obs[36], obs[37], obs[38]]];
    let mut top = obs[6];
    let mut first = None;
    for t in 0..steps {
        let action = expert.act(&obs, &env.privileged());
        let step = env.step(&action).unwrap();
        assert!(
            step.fault.is_none(),
            "{id} task {task}: physics fault at {t}"
        );
        obs = step.obs.clone();
        goals.push([obs[36], obs[37], obs[38]]);
        top = top.max(obs[6]);
        if step.success && first.is_none() {
            first = Some(t);
        }
        if step.done() {
            assert_eq!(
                step.terminated,
                stop && step.success,
                "{id} task {task}: step {t} ended the episode"
            );
            break;
        }
    }
    (first, goals, top)
}

/// Meta-World tasks have no reset noise, so one episode per task is every episode of it: every
/// task but at most 2 of 50, none held out, must succeed within its episode (pick-place's 101
/// steps included). Also checks that
/// the goal slot is zero in every observation.
#[test]
fn scripted_experts_succeed_and_never_see_the_goal() {
    for (id, policy) in PROBLEMS {
        let results: Vec<(usize, Option<usize>)> = (0..50)
            .into_par_iter()
            .map(|task| {
                let (first, goals, _) = run(id, policy, task, true);
                assert!(
                    goals.iter().all(|g| *g == [0.0; 3]),
                    "{id} task {task}: the goal leaked into an observation"
                );
                (task, first)
            })
            .collect();
        let failed: Vec<usize> = results
            .iter()
            .filter(|(_, f)| f.is_none())
            .map(|(t, _)| *t)
            .collect();
        // Meta-World's own experts solve every task; the bar is the cross-check's 95 %, and no
        // held-out task may fail (ML1-Push's task 43 does: docs/environments/ml1.md).
        let p = problem(id).unwrap();
        let held_out: Vec<usize> = p.spec().tasks_in(Split::Test).map(|t| t.index).collect();
        assert!(
            failed.len() <= 2 && failed.iter().all(|t| !held_out.contains(t)),
            "{id}: experts failed on tasks {failed:?}"
        );
        let mut firsts: Vec<usize> = results.iter().filter_map(|(_, f)| *f).collect();
        firsts.sort_unstable();
        // Meta-World's scripted policies first succeed at step 33-72 (reach), 53-73 (push)
        // and 46-61 (pick-place) (measured with Meta-World 3.1.1's v2 policies); a hand that lags less succeeds sooner.
        let median = firsts[firsts.len() / 2];
        assert!(
            (20..=90).contains(&median),
            "{id}: median first success {median}"
        );
    }
}

/// The pick-place expert lifts the puck off the table by friction alone (no weld exists in
/// the scene): the expert brings the hand, not the puck, to the goal, and the puck hangs 3-4 cm
/// below the hand, so on tasks with a goal at least 17 cm up the puck must rise 10 cm.
#[test]
fn pick_place_expert_lifts_the_puck_ten_centimetres() {
    let p = problem("ml1-pick-place").unwrap();
    let high: Vec<usize> = p
        .spec()
        .tasks
        .iter()
        .filter(|t| t.param[2] >= 0.17)
        .map(|t| t.index)
        .collect();
    assert!(high.len() >= 20);
    let lifted = high
        .par_iter()
        .filter(|&&task| run("ml1-pick-place", ScriptedTask::PickPlace, task, false).2 >= 0.12)
        .count();
    assert!(
        lifted as f32 >= 0.95 * high.len() as f32,
        "the puck rose 10 cm on {lifted} of {} tasks",
        high.len()
    );
}

/// `generate` writes a standard dataset for an ML1 problem: 39-d observations with the goal
/// slot zero, episodes that end at the first success with `terminals` set there, and the
/// author's references: R_expert = the best stored return, R_random from uniform-random
/// episodes under the same ending (which a random reach policy never reaches, so it collects
/// reward for all 501 steps and R_random exceeds R_expert).
#[test]
fn ml1_expert_dataset_ends_at_the_first_success() {
    let root = tempfile::tempdir().unwrap();
    let cfg = GenConfig::new("ml1-reach", Quality::Expert)
        .episodes(2)
        .prompt_episodes(1)
        .random_episodes(10)
        .seed(3);
    generate(&cfg, root.path(), &ProgressBar::hidden()).unwrap();
    let data = Dataset::open(root.path()).unwrap();
    let m = data.manifest();
    assert_eq!(m.tasks.len(), 50);
    assert_eq!((m.episode_end, m.episode_len), (EpisodeEnd::Success, 501));
    for t in &m.tasks {
        let arrays = data.task(t.index).unwrap();
        assert_eq!(arrays.obs_dim, OBS_DIM);
        assert!(
            arrays
                .observations
                .chunks(OBS_DIM)
                .all(|o| o[36..39] == [0.0; 3])
        );
        let episodes = arrays.episodes();
        assert_eq!(episodes.len(), 2);
        for e in &episodes {
            assert!(
                e.terminated && e.len() < 100,
                "task {}: {} steps",
                t.index,
                e.len()
            );
        }
        assert!(arrays.timeouts.iter().all(|&x| !x));
        assert_eq!(t.success_rate, 1.0, "task {}", t.index);
        let best = episodes.iter().map(|e| e.ret()).fold(f32::MIN, f32::max);
        assert_eq!(t.return_max, best);
        assert!(t.random_return > t.return_max, "task {}", t.index);
    }
}
