//! Maze2D-medium goal reaching: the task parameter is the goal cell, hidden from the agent.
//!
//! | | |
//! |---|---|
//! | observation (4) | `[qpos_row, qpos_col, qvel_row, qvel_col]`; the goal is not observed |
//! | action (2) | forces / 100 per axis, clipped to [−1, 1] |
//! | reward, sparse | 1 if ‖qpos − goal‖ ≤ 0.5 else 0 (maze2d-medium-v1) |
//! | reward, dense | exp(−‖qpos − goal‖) (maze2d-medium-dense-v1) |
//! | success | ‖qpos − goal‖ ≤ 0.5 at this step |
//! | reset | a uniformly chosen free cell + U(−0.1, 0.1) per axis, qvel = 0.1·N(0, 1) |
//! | termination | at the first success (default; `assets/maze2d/medium.toml` says why), else the 600-step time limit |
//!
//! Source: D4RL `d4rl/pointmaze/maze_model.py` (`MazeEnv.step`, `reset_model`) and
//! `d4rl/pointmaze/__init__.py` (episode length); task list and split from the paper's
//! appendix, stored in `assets/maze2d/tasks.toml`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Deserialize;

use crate::obs_bounds::ObsBounds;
use crate::paper_defaults::PaperDefaults;
use crate::revision::physics_revision;

use crate::assets::{MAZE2D_MEDIUM, MAZE2D_TASKS, parse_toml};
use crate::env::validate_action;
use crate::robots::point_maze::{PointMassParams, PointMaze};
use crate::scene::checked_cameras;
use crate::{
    Camera, Env, EnvError, EnvOptions, EpisodeEnd, MazeLayout, Privileged, Problem, ProblemError,
    ProblemSpec, RewardVariant, Scene, Split, Step, Task,
};

/// Observation length.
pub const OBS_DIM: usize = 4;
/// Action length.
pub const ACT_DIM: usize = 2;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LayoutSection {
    rows: Vec<String>,
    wall_offset: f32,
    wall_half_extents: [f32; 3],
}

/// Episode settings (`[episode]` in the asset).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeParams {
    /// Time limit in steps.
    pub length: usize,
    /// Half-width of the uniform position noise at reset.
    pub reset_position_noise: f32,
    /// Standard deviation of the initial velocity.
    pub reset_velocity_std: f32,
    /// Radius of the sparse-reward (and success) region.
    pub sparse_radius: f32,
    /// The default episode-end rule.
    pub end: EpisodeEnd,
    /// The default reward variant.
    pub reward: RewardVariant,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MazeAsset {
    layout: LayoutSection,
    point_mass: PointMassParams,
    episode: EpisodeParams,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskEntry {
    index: usize,
    goal: [usize; 2],
    split: Split,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFile {
    paper: PaperDefaults,
    camera: Vec<Camera>,
    task: Vec<TaskEntry>,
}

/// Return-to-go scale for maze2d. The references give none for this problem. Under the default
/// sparse reward with episodes ending at the goal every stored return is 1, so a scale of 1
/// keeps returns-to-go of order 1.
pub const RTG_SCALE: f32 = 1.0;

/// Simulator-code revision of Maze2D ([`crate::revision`]): raise it when a change of its
/// code changes what a step computes.
pub const SIM_REVISION: u32 = 1;

/// The Maze2D-medium problem: the layout, the point mass and the 26 goal tasks.
#[derive(Debug, Clone)]
pub struct Maze2d {
    spec: ProblemSpec,
    layout: MazeLayout,
    params: PointMassParams,
    episode: EpisodeParams,
    wall_half_z: f32,
}

impl Maze2d {
    /// Loads the embedded assets, checking that every task goal is a free cell and that task
    /// indices run 0, 1, 2, ...
    pub fn load() -> Result<Self, ProblemError> {
        let asset: MazeAsset = parse_toml(MAZE2D_MEDIUM)?;
        let revision = physics_revision("maze2d", SIM_REVISION, "", &asset);
        let layout = MazeLayout::parse(
            &asset.layout.rows,
            asset.layout.wall_offset,
            MAZE2D_MEDIUM.0,
        )?;
        if asset.episode.reward == RewardVariant::Delayed {
            return Err(ProblemError::Asset {
                file: MAZE2D_MEDIUM.0.to_string(),
                message: "episode.reward = \"delayed\": maze2d offers sparse and dense".into(),
            });
        }
        let file: TaskFile = parse_toml(MAZE2D_TASKS)?;
        let bad = |message: String| ProblemError::Asset {
            file: MAZE2D_TASKS.0.to_string(),
            message,
        };
        let mut tasks = Vec::with_capacity(file.task.len());
        for (i, t) in file.task.iter().enumerate() {
            if t.index != i {
                return Err(bad(format!("task[{i}].index = {}, expected {i}", t.index)));
            }
            if layout.is_wall(t.goal[0], t.goal[1]) {
                return Err(bad(format!("task[{i}].goal = {:?} is a wall cell", t.goal)));
            }
            tasks.push(Task {
                index: i,
                param: vec![t.goal[0] as f32, t.goal[1] as f32],
                split: t.split,
                episode_len: asset.episode.length,
            });
        }
        let spec = ProblemSpec {
            id: "maze2d".into(),
            name: "Maze2D".into(),
            obs_dim: OBS_DIM,
            obs_bounds: ObsBounds::unbounded(OBS_DIM),
            act_dim: ACT_DIM,
            task_dim: 2,
            episode_len: asset.episode.length,
            episode_end: asset.episode.end,
            tasks,
            reward_variants: match asset.episode.reward {
                RewardVariant::Sparse => vec![RewardVariant::Sparse, RewardVariant::Dense],
                _ => vec![RewardVariant::Dense, RewardVariant::Sparse],
            },
            rtg_scale: RTG_SCALE,
            has_success: true,
            paper: file.paper.checked(MAZE2D_TASKS.0, "paper")?,
            physics_revision: revision,
            cameras: checked_cameras(MAZE2D_TASKS.0, file.camera)?,
        };
        Ok(Self {
            spec,
            layout,
            params: asset.point_mass,
            episode: asset.episode,
            wall_half_z: asset.layout.wall_half_extents[2],
        })
    }

    /// The maze grid (for planners such as the waypoint expert).
    pub fn layout(&self) -> &MazeLayout {
        &self.layout
    }

    /// The point mass's parameters.
    pub fn params(&self) -> &PointMassParams {
        &self.params
    }

    /// Builds the un-wrapped goal environment (no time limit) for `task`.
    pub fn goal_env(
        &self,
        task: usize,
        reward: RewardVariant,
    ) -> Result<MazeGoalEnv, ProblemError> {
        let goal = self.spec.task(task)?.param.clone();
        self.spec.check_reward(reward)?;
        Ok(MazeGoalEnv {
            sim: PointMaze::new(&self.layout, &self.params, self.wall_half_z),
            starts: self.layout.free_cells(),
            goal: [goal[0], goal[1]],
            reward,
            episode: self.episode.clone(),
        })
    }
}

impl Problem for Maze2d {
    fn spec(&self) -> &ProblemSpec {
        &self.spec
    }

    fn make_env(&self, task: usize, options: EnvOptions) -> Result<Box<dyn Env>, ProblemError> {
        let reward = options.reward.unwrap_or(self.spec.default_reward());
        self.spec.wrap(options, task, self.goal_env(task, reward)?)
    }
}

/// The point mass with a fixed hidden goal cell.
pub struct MazeGoalEnv {
    sim: PointMaze,
    starts: Vec<[usize; 2]>,
    goal: [f32; 2],
    reward: RewardVariant,
    episode: EpisodeParams,
}

impl MazeGoalEnv {
    /// Places the ball directly (for tests and cross-checks against MuJoCo).
    pub fn set_state(&mut self, qpos: [f32; 2], qvel: [f32; 2]) {
        self.sim.set_state(qpos, qvel);
    }

    fn obs(&self) -> Vec<f32> {
        let (q, v) = (self.sim.qpos(), self.sim.qvel());
        vec![q[0], q[1], v[0], v[1]]
    }

    fn goal_distance(&self) -> f32 {
        let q = self.sim.qpos();
        ((q[0] - self.goal[0]).powi(2) + (q[1] - self.goal[1]).powi(2)).sqrt()
    }
}

impl Env for MazeGoalEnv {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn act_dim(&self) -> usize {
        ACT_DIM
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let cell = self.starts[rng.random_range(0..self.starts.len())];
        let noise = self.episode.reset_position_noise;
        let std = self.episode.reset_velocity_std;
        let mut q = [0.0f32; 2];
        let mut v = [0.0f32; 2];
        for i in 0..2 {
            q[i] = cell[i] as f32 + rng.random_range(-noise..noise);
        }
        for vi in &mut v {
            let z: f32 = rng.sample(StandardNormal);
            *vi = std * z;
        }
        self.sim.set_state(q, v);
        self.obs()
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        validate_action(action, ACT_DIM)?;
        let fault = self.sim.step([action[0], action[1]]).err();
        let dist = self.goal_distance();
        let reward = match self.reward {
            RewardVariant::Sparse => f32::from(u8::from(dist <= self.episode.sparse_radius)),
            RewardVariant::Dense => (-dist).exp(),
            RewardVariant::Delayed => unreachable!("maze2d offers no delayed reward (goal_env)"),
        };
        Ok(Step {
            obs: self.obs(),
            reward: if fault.is_some() { 0.0 } else { reward },
            terminated: false,
            truncated: false,
            success: fault.is_none() && dist <= self.episode.sparse_radius,
            fault,
        })
    }

    fn privileged(&self) -> Privileged {
        let (q, v) = (self.sim.qpos(), self.sim.qvel());
        Privileged {
            qpos: q.to_vec(),
            qvel: v.to_vec(),
            goal: self.goal.to_vec(),
        }
    }

    /// The walls, the ball and the goal cell's centre (marked the size of the ball).
    fn scene(&self) -> Scene {
        let [x, y] = self.goal;
        self.sim
            .scene()
            .with_marker([x, y, 0.0], 0.1)
            .with_caption(format!("goal ({x:.1}, {y:.1})"))
    }
}
