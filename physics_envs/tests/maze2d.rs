//! Maze2D-medium against MuJoCo's figures and the layout's invariants.

use physics_envs::tasks::maze_goal::Maze2d;
use physics_envs::{Env, EnvError, EnvOptions, EpisodeEnd, Problem, RewardVariant, Split, problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn maze() -> Maze2d {
    Maze2d::load().expect("embedded maze2d assets load")
}

fn env_at(maze: &Maze2d, qpos: [f32; 2]) -> physics_envs::tasks::maze_goal::MazeGoalEnv {
    let mut env = maze.goal_env(0, RewardVariant::Sparse).unwrap();
    env.reset(0);
    env.set_state(qpos, [0.0, 0.0]);
    env
}

#[test]
fn spec_matches_the_paper() {
    let p = problem("maze2d").unwrap();
    let spec = p.spec();
    assert_eq!((spec.obs_dim, spec.act_dim, spec.task_dim), (4, 2, 2));
    assert_eq!(spec.episode_len, 600);
    assert_eq!(spec.tasks.len(), 26);
    let test: Vec<Vec<f32>> = spec
        .tasks_in(Split::Test)
        .map(|t| t.param.clone())
        .collect();
    let expected = [[1.0, 2.0], [2.0, 4.0], [3.0, 3.0], [4.0, 1.0], [6.0, 6.0]];
    assert_eq!(test, expected.map(|g| g.to_vec()).to_vec());
    let test_idx: Vec<usize> = spec.tasks_in(Split::Test).map(|t| t.index).collect();
    assert_eq!(test_idx, [1, 6, 10, 12, 25]);
    assert_eq!(spec.tasks_in(Split::Train).count(), 21);
}

/// MuJoCo 4.0.1 on D4RL's point_maze model: from rest under u = (1, 0), v = 0.238 after one
/// step and 2.356 after ten (measured with the `mujoco` Python package). Allowed: 5 %.
#[test]
fn point_mass_accelerates_like_mujoco() {
    let maze = maze();
    let mut env = env_at(&maze, [1.0, 1.0]);
    let mut speeds = Vec::new();
    for _ in 0..10 {
        env.step(&[1.0, 0.0]).unwrap();
        speeds.push(env.privileged().qvel[0]);
    }
    for (step, expected) in [(1, 0.238f32), (10, 2.356)] {
        let v = speeds[step - 1];
        assert!(
            (v - expected).abs() <= 0.05 * expected,
            "v after {step} steps = {v}, MuJoCo gives {expected}"
        );
    }
    assert!(
        env.privileged().qvel[1].abs() < 1e-6,
        "no cross-axis motion"
    );
}

#[test]
fn actions_are_clipped_and_nan_is_refused() {
    let maze = maze();
    let mut a = env_at(&maze, [1.0, 1.0]);
    let mut b = env_at(&maze, [1.0, 1.0]);
    a.step(&[7.0, -3.0]).unwrap();
    b.step(&[1.0, -1.0]).unwrap();
    assert_eq!(a.privileged(), b.privileged());
    let before = a.privileged();
    let err = a.step(&[f32::NAN, 0.0]).unwrap_err();
    assert!(
        matches!(err, EnvError::NonFiniteAction { index: 0, .. }),
        "{err}"
    );
    assert_eq!(
        a.privileged(),
        before,
        "a refused action leaves the state untouched"
    );
    assert!(matches!(
        a.step(&[0.0]),
        Err(EnvError::ActionDim {
            expected: 2,
            got: 1
        })
    ));
}

#[test]
fn velocity_is_clipped_before_each_step() {
    let maze = maze();
    let mut env = env_at(&maze, [4.0, 4.0]);
    env.set_state([4.0, 4.0], [9.0, 0.0]);
    env.step(&[0.0, 0.0]).unwrap();
    let v = env.privileged().qvel[0];
    assert!(
        v <= 5.0 && v > 4.9,
        "clipped to 5 then damped slightly, got {v}"
    );
}

/// 100k uniform-random steps never put the ball's centre in a wall cell.
#[test]
fn ball_never_leaves_the_free_cells() {
    let maze = maze();
    let layout = maze.layout().clone();
    let p = problem("maze2d").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut env = p.make_env(3, EnvOptions::default()).unwrap();
    env.reset(1);
    let mut max_speed = 0.0f32;
    for i in 0..100_000u64 {
        let a = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        let step = env.step(&a).unwrap();
        assert!(step.fault.is_none(), "physics fault at step {i}");
        let q = [step.obs[0], step.obs[1]];
        let cell = layout
            .cell_of(q)
            .unwrap_or_else(|| panic!("step {i}: qpos {q:?} left the grid"));
        assert!(
            !layout.is_wall(cell[0], cell[1]),
            "step {i}: qpos {q:?} is inside wall cell {cell:?}"
        );
        max_speed = max_speed.max(step.obs[2].abs()).max(step.obs[3].abs());
        if step.done() {
            env.reset(i);
        }
    }
    assert!(max_speed < 6.0, "speed {max_speed} exceeds the clip by far");
}

#[test]
fn same_seed_same_episode_any_history() {
    let p = problem("maze2d").unwrap();
    let run = |warmup: bool| {
        // episodes run to the time limit, so every trace has the same length
        let options = EnvOptions::default()
            .reward(RewardVariant::Dense)
            .episode_end(EpisodeEnd::TimeLimit);
        let mut env = p.make_env(5, options).unwrap();
        if warmup {
            env.reset(99);
            for _ in 0..50 {
                env.step(&[1.0, 1.0]).unwrap();
            }
        }
        let mut trace = env.reset(42);
        for t in 0..600 {
            let s = env
                .step(&[(t as f32 * 0.1).sin(), (t as f32 * 0.07).cos()])
                .unwrap();
            trace.extend(s.obs.iter());
            trace.push(s.reward);
        }
        trace.into_iter().map(f32::to_bits).collect::<Vec<_>>()
    };
    assert_eq!(run(false), run(true));
}

#[test]
fn episodes_end_at_600_steps_and_refuse_more() {
    let p = problem("maze2d").unwrap();
    let mut env = p.make_env(0, EnvOptions::default()).unwrap();
    env.reset(3);
    for t in 1..=600 {
        let s = env.step(&[0.0, 0.0]).unwrap();
        assert_eq!(s.truncated, t == 600, "step {t}");
        assert!(!s.terminated);
    }
    assert_eq!(env.step(&[0.0, 0.0]), Err(EnvError::NotRunning));
}

#[test]
fn rewards_follow_the_variant() {
    let maze = maze();
    let goal = maze.spec().task(25).unwrap().param.clone();
    for (variant, expect) in [
        (RewardVariant::Sparse, 1.0f32),
        (RewardVariant::Dense, (-0.3f32).exp()),
    ] {
        let mut env = maze.goal_env(25, variant).unwrap();
        env.reset(0);
        env.set_state([goal[0] - 0.3, goal[1]], [0.0, 0.0]);
        let s = env.step(&[0.0, 0.0]).unwrap();
        assert!((s.reward - expect).abs() < 1e-3, "{variant}: {}", s.reward);
        assert!(s.success);
    }
    assert!(maze.goal_env(0, RewardVariant::Sparse).is_ok());
}

/// A VecEnv gives bit-identical trajectories on 1 and 2 threads.
#[test]
fn vec_env_is_thread_count_independent() {
    use physics_envs::VecEnv;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let p = problem("maze2d").unwrap();
            let envs = (0..8)
                .map(|i| {
                    let options = EnvOptions::default().episode_end(EpisodeEnd::TimeLimit);
                    p.make_env(i, options).unwrap()
                })
                .collect();
            let mut venv = VecEnv::new(envs);
            let mut trace: Vec<u32> = venv
                .reset(&[3, 1, 4, 1, 5, 9, 2, 6])
                .concat()
                .iter()
                .map(|x| x.to_bits())
                .collect();
            let mut rng = ChaCha8Rng::seed_from_u64(0);
            for _ in 0..200 {
                let actions: Vec<f32> = (0..16).map(|_| rng.random_range(-1.0..1.0)).collect();
                for r in venv.step(&actions, &[true; 8]) {
                    let s = r.unwrap().unwrap();
                    trace.extend(s.obs.iter().map(|x| x.to_bits()));
                    trace.push(s.reward.to_bits());
                }
            }
            trace
        })
    };
    assert_eq!(run(1), run(2));
}
