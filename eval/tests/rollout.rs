//! The rollout protocol on a scripted mock problem whose every number can be computed by hand:
//! one `act` call per step holding exactly the live episodes, full histories, RTG decrement,
//! reset seeds, fault flagging, overrun and policy-error reporting, and the scores.

use physics_envs::seeding::derive_seed;
use physics_envs::time_limit::TimeLimit;
use physics_envs::{
    Camera, DataSource, Env, EnvError, EnvOptions, EpisodeEnd, Fault, ObsBounds, PaperDefaults,
    Plane, Privileged, Problem, ProblemError, ProblemSpec, RewardVariant, Scene, Split, Step, Task,
};

use eval::{
    BatchPolicy, EpisodeContext, EpisodeOutcome, EvalError, EvalResults, EvalTask, RolloutConfig,
    RolloutObserver, ScoreRefs, rollout, rollout_observed,
};

/// Task i's episodes last `2 + 2i` steps (2, 4, 6); reward = 1 + action[0]; the observation is
/// `[seed % 1000, t]`; success holds at t = 3; optionally episodes with an even reset seed fault
/// at their third step, or no episode ever ends.
struct MockProblem {
    spec: ProblemSpec,
    faults: bool,
    endless: bool,
}

impl MockProblem {
    fn new() -> Self {
        let task = |index: usize, split| Task {
            index,
            param: vec![index as f32, -1.0],
            split,
            episode_len: 10,
        };
        Self {
            spec: ProblemSpec {
                id: "mock".into(),
                name: "Mock".into(),
                obs_dim: 2,
                obs_bounds: ObsBounds::unbounded(2),
                act_dim: 1,
                task_dim: 2,
                episode_len: 10,
                episode_end: EpisodeEnd::TimeLimit,
                tasks: vec![
                    task(0, Split::Train),
                    task(1, Split::Test),
                    task(2, Split::Test),
                ],
                reward_variants: vec![RewardVariant::Dense],
                rtg_scale: 1.0,
                has_success: true,
                paper: PaperDefaults {
                    learned_prompt_len: 3,
                    trajectory_episodes: 1,
                    trajectory_steps: 2,
                    iterations: 1,
                    data: DataSource::Scripted,
                    trajectories: 2,
                    prompt_trajectories: 1,
                },
                physics_revision: "mock-s1-000000000000".into(),
                cameras: vec![Camera::fixed(Plane::Xy, 1.0, 1.0, [0.0; 3])],
            },
            faults: false,
            endless: false,
        }
    }
}

struct MockEnv {
    len: usize,
    t: usize,
    tag: f32,
    fault_at: Option<usize>,
    endless: bool,
}

impl Env for MockEnv {
    fn obs_dim(&self) -> usize {
        2
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.t = 0;
        self.tag = (seed % 1000) as f32;
        vec![self.tag, 0.0]
    }
    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        physics_envs::env::validate_action(action, 1)?;
        self.t += 1;
        let fault = (self.fault_at == Some(self.t) && (self.tag as u64).is_multiple_of(2))
            .then_some(Fault::NonFiniteState);
        Ok(Step {
            obs: vec![self.tag, self.t as f32],
            reward: 1.0 + action[0],
            terminated: !self.endless && self.t == self.len,
            truncated: false,
            success: self.t == 3,
            fault,
        })
    }
    fn privileged(&self) -> Privileged {
        Privileged {
            qpos: vec![],
            qvel: vec![],
            goal: vec![],
        }
    }
    /// The step count as the caption: what an observer can check it was shown.
    fn scene(&self) -> Scene {
        Scene::default().with_caption(self.t.to_string())
    }
}

impl Problem for MockProblem {
    fn spec(&self) -> &ProblemSpec {
        &self.spec
    }
    fn make_env(&self, task: usize, _: EnvOptions) -> Result<Box<dyn Env>, ProblemError> {
        let env = MockEnv {
            len: 2 + 2 * self.spec.task(task)?.index,
            t: 0,
            tag: 0.0,
            fault_at: self.faults.then_some(3),
            endless: self.endless,
        };
        if self.endless {
            return Ok(Box::new(env));
        }
        Ok(Box::new(TimeLimit::new(env, self.spec.episode_len)))
    }
}

/// What one context looked like when the policy saw it.
#[derive(Debug, Clone, PartialEq)]
struct Seen {
    task: usize,
    episode: usize,
    states: Vec<f32>,
    actions: Vec<f32>,
    rtg: Vec<f32>,
    timesteps: Vec<u32>,
}

/// Acts 0.25·t at step t and records every call.
#[derive(Default)]
struct Recorder {
    calls: Vec<Vec<Seen>>,
}

impl BatchPolicy for Recorder {
    fn act(&mut self, contexts: &[EpisodeContext<'_>]) -> Result<Vec<f32>, EvalError> {
        self.calls.push(
            contexts
                .iter()
                .map(|c| Seen {
                    task: c.task,
                    episode: c.episode,
                    states: c.states.to_vec(),
                    actions: c.actions.to_vec(),
                    rtg: c.rtg.to_vec(),
                    timesteps: c.timesteps.to_vec(),
                })
                .collect(),
        );
        Ok(contexts
            .iter()
            .map(|c| 0.25 * (c.len() - 1) as f32)
            .collect())
    }
}

fn refs(random: f32, expert: f32) -> ScoreRefs {
    ScoreRefs { random, expert }
}

const SEED: u64 = 7;

#[test]
fn one_act_call_per_step_with_exactly_the_live_episodes_and_their_full_history() {
    let problem = MockProblem::new();
    let tasks =
        [0, 1, 2].map(|i| EvalTask::expert(i, refs(0.0, 10.0)).target_return(10.0 + i as f32));
    let mut policy = Recorder::default();
    let out = rollout(
        &problem,
        &tasks,
        &RolloutConfig::new(SEED).episodes_per_task(2),
        &mut policy,
    )
    .unwrap();

    assert_eq!(policy.calls.len(), 6, "the longest episode has 6 steps");
    assert_eq!(out.policy_calls, 6);
    assert_eq!(out.env_steps, 2 * (2 + 4 + 6));
    for (k, call) in policy.calls.iter().enumerate() {
        let live: Vec<(usize, usize)> = call.iter().map(|s| (s.task, s.episode)).collect();
        let expected: Vec<(usize, usize)> = (0..3)
            .filter(|&task| 2 + 2 * task > k)
            .flat_map(|task| [(task, 0), (task, 1)])
            .collect();
        assert_eq!(live, expected, "call {k}");
        for s in call {
            let tag = (derive_seed(SEED, &[s.task as u64, s.episode as u64]) % 1000) as f32;
            let states: Vec<f32> = (0..=k).flat_map(|t| [tag, t as f32]).collect();
            assert_eq!(
                s.states, states,
                "call {k}: states, oldest first, current last"
            );
            let actions: Vec<f32> = (0..k).map(|t| 0.25 * t as f32).collect();
            assert_eq!(s.actions, actions, "call {k}: the actions taken so far");
            assert_eq!(s.timesteps, (0..=k as u32).collect::<Vec<_>>());
            // rtg_0 = target, rtg_{t+1} = rtg_t − reward_t with reward_t = 1 + 0.25·t.
            let mut rtg = vec![10.0 + s.task as f32];
            for t in 0..k {
                rtg.push(rtg[t] - (1.0 + 0.25 * t as f32));
            }
            assert_eq!(s.rtg, rtg, "call {k}: returns-to-go");
        }
    }
    for (task, outcome) in out.tasks.iter().enumerate() {
        assert_eq!(outcome.index, task);
        assert_eq!(outcome.param, [task as f32, -1.0]);
        let len = 2 + 2 * task;
        let ret: f32 = (0..len).map(|t| 1.0 + 0.25 * t as f32).sum();
        for e in &outcome.episodes {
            assert_eq!((e.length, e.ret, e.fault), (len, ret, None));
            assert_eq!(e.success, len > 3, "success at t = 3 needs 4 steps");
        }
    }
}

/// Logs what a rollout shows it of the episodes it watches.
#[derive(Default)]
struct Watcher {
    seen: Vec<(usize, usize, usize, String, Option<f32>)>,
    finished: Vec<(usize, usize, EpisodeOutcome)>,
}

impl RolloutObserver for Watcher {
    fn watches(&self, task: usize, episode: usize) -> bool {
        (task, episode) == (1, 0) || (task, episode) == (2, 1)
    }
    fn observe(
        &mut self,
        task: usize,
        episode: usize,
        t: usize,
        env: &dyn Env,
        step: Option<&Step>,
    ) {
        let caption = env.scene().caption;
        self.seen
            .push((task, episode, t, caption, step.map(|s| s.reward)));
    }
    fn finish(&mut self, task: usize, episode: usize, o: &EpisodeOutcome) -> Result<(), EvalError> {
        self.finished.push((task, episode, *o));
        Ok(())
    }
}

#[test]
fn an_observer_sees_its_episodes_reset_then_every_step_then_their_end() {
    let problem = MockProblem::new();
    let tasks = [0, 1, 2].map(|i| EvalTask::expert(i, refs(0.0, 10.0)));
    let config = RolloutConfig::new(SEED).episodes_per_task(2);
    let mut watcher = Watcher::default();
    let out = rollout_observed(
        &problem,
        &tasks,
        &config,
        &mut Recorder::default(),
        &mut watcher,
    )
    .unwrap();
    assert_eq!(
        out,
        rollout(&problem, &tasks, &config, &mut Recorder::default()).unwrap()
    );
    for (task, episode) in [(1, 0), (2, 1)] {
        let len = 2 + 2 * task;
        let seen: Vec<_> = watcher
            .seen
            .iter()
            .filter(|s| (s.0, s.1) == (task, episode))
            .cloned()
            .collect();
        let expected: Vec<_> = (0..=len)
            .map(|t| {
                let reward = (t > 0).then(|| 1.0 + 0.25 * (t - 1) as f32);
                (task, episode, t, t.to_string(), reward)
            })
            .collect();
        assert_eq!(seen, expected, "task {task} episode {episode}");
    }
    assert_eq!(watcher.seen.len(), 5 + 7, "only the watched episodes");
    let finished: Vec<_> = watcher.finished.iter().map(|f| (f.0, f.1)).collect();
    assert_eq!(finished, [(1, 0), (2, 1)], "in the order they ended");
    assert_eq!(watcher.finished[0].2, out.tasks[1].episodes[0]);
    assert_eq!(watcher.finished[1].2, out.tasks[2].episodes[1]);
}

#[test]
fn scores_match_a_hand_computation() {
    let problem = MockProblem::new();
    // Task 1: 4 steps, R = 4 + 0.25·(0+1+2+3) = 5.5 → 100·(5.5 − 1.5)/(9.5 − 1.5) = 50.
    // Task 2: 6 steps, R = 6 + 0.25·15 = 9.75 → 100·(9.75 − 0)/13 = 75.
    let tasks = [
        EvalTask::expert(1, refs(1.5, 9.5)),
        EvalTask::expert(2, refs(0.0, 13.0)),
    ];
    let config = RolloutConfig::new(SEED).episodes_per_task(3);
    let out = rollout(&problem, &tasks, &config, &mut Recorder::default()).unwrap();
    let res = EvalResults::new(&out, &tasks).unwrap();
    assert_eq!(res.split, Split::Test);
    let t1 = &res.per_task[0];
    assert_eq!((t1.index, t1.return_mean, t1.return_std), (1, 5.5, 0.0));
    assert!((t1.normalized_score - 50.0).abs() < 1e-4);
    assert!((res.per_task[1].normalized_score - 75.0).abs() < 1e-4);
    assert!((res.normalized_score_mean - 62.5).abs() < 1e-4);
    assert!((res.normalized_score_std - 12.5).abs() < 1e-4);
    assert_eq!((t1.success_rate, t1.episodes, t1.faults), (1.0, 3, 0));
    assert_eq!(t1.target_return, 9.5, "the expert target is R_expert");

    let mixed = [
        EvalTask::expert(0, refs(0.0, 1.0)),
        EvalTask::expert(1, refs(0.0, 1.0)),
    ];
    let out = rollout(&problem, &mixed, &config, &mut Recorder::default()).unwrap();
    let err = EvalResults::new(&out, &mixed).unwrap_err().to_string();
    assert!(err.contains("one split per results file"), "{err}");
    let undefined = [EvalTask::expert(1, refs(2.0, 2.0))];
    let out = rollout(&problem, &undefined, &config, &mut Recorder::default()).unwrap();
    assert!(matches!(
        EvalResults::new(&out, &undefined),
        Err(EvalError::UndefinedScore { task: 1, .. })
    ));
}

#[test]
fn physics_faults_are_flagged_and_left_out_of_the_scores() {
    let problem = MockProblem {
        faults: true,
        ..MockProblem::new()
    };
    let tasks = [EvalTask::expert(2, refs(0.0, 13.0))];
    let episodes = 8;
    let faulty: Vec<bool> = (0..episodes)
        .map(|e| (derive_seed(SEED, &[2, e]) % 1000).is_multiple_of(2))
        .collect();
    assert!(
        faulty.contains(&true) && faulty.contains(&false),
        "the seed must give both kinds of episode: {faulty:?}"
    );
    let config = RolloutConfig::new(SEED).episodes_per_task(episodes as usize);
    let out = rollout(&problem, &tasks, &config, &mut Recorder::default()).unwrap();
    for (e, bad) in out.tasks[0].episodes.iter().zip(&faulty) {
        if *bad {
            assert_eq!((e.fault, e.length), (Some(Fault::NonFiniteState), 3));
        } else {
            assert_eq!((e.fault, e.length, e.ret), (None, 6, 9.75));
        }
    }
    let res = EvalResults::new(&out, &tasks).unwrap();
    let n_bad = faulty.iter().filter(|&&b| b).count();
    assert_eq!((res.faults, res.per_task[0].faults), (n_bad, n_bad));
    assert_eq!(
        res.per_task[0].return_mean, 9.75,
        "faulted returns are excluded"
    );
}

#[test]
fn endless_episodes_and_bad_policies_are_errors_naming_the_episode() {
    let endless = MockProblem {
        endless: true,
        ..MockProblem::new()
    };
    let tasks = [EvalTask::expert(1, refs(0.0, 1.0))];
    let config = RolloutConfig::new(SEED).episodes_per_task(2);
    let err = rollout(&endless, &tasks, &config, &mut Recorder::default()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "task 1, episode 0 is still running after 10 steps (episode_len)"
    );

    struct Constant(Vec<f32>);
    impl BatchPolicy for Constant {
        fn act(&mut self, contexts: &[EpisodeContext<'_>]) -> Result<Vec<f32>, EvalError> {
            Ok(contexts.iter().flat_map(|_| self.0.clone()).collect())
        }
    }
    let problem = MockProblem::new();
    let err = rollout(&problem, &tasks, &config, &mut Constant(vec![0.0, 0.0])).unwrap_err();
    assert!(
        matches!(
            err,
            EvalError::PolicyOutput {
                got: 4,
                contexts: 2,
                act_dim: 1
            }
        ),
        "{err}"
    );
    let err = rollout(&problem, &tasks, &config, &mut Constant(vec![f32::NAN])).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("task 1, episode 0, step 0: action[0] = NaN"),
        "{err}"
    );
    let err = rollout(
        &problem,
        &[EvalTask::expert(9, refs(0.0, 1.0))],
        &config,
        &mut Constant(vec![0.0]),
    )
    .unwrap_err();
    assert!(err.to_string().contains("task 9 does not exist"), "{err}");
}
