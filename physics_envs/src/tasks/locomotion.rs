//! What Cheetah-Velocity and Ant-Direction share: an MJCF robot advanced with a frame skip,
//! reset to its nominal pose plus noise, and a task list read from `assets/`.

use std::fmt::Debug;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rapier3d::math::Vector;
use serde::Deserialize;

use crate::obs_bounds::ObsBounds;
use crate::paper_defaults::PaperDefaults;
use crate::revision::physics_revision;
use crate::robots::articulated::{ArticulatedModel, Articulation, PhysicsParams};
use crate::scene::checked_cameras;
use crate::{
    Camera, Env, EnvOptions, EpisodeEnd, Fault, Privileged, ProblemError, ProblemSpec,
    RewardVariant, Split, Step, Task,
};

/// Episode settings (`[episode]` in a locomotion task file).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeParams {
    /// Time limit in steps.
    pub length: usize,
    /// Physics steps per environment step.
    pub frame_skip: usize,
    /// Half-width of the uniform noise added to every `qpos` entry at reset.
    pub reset_qpos_noise: f32,
    /// Standard deviation of the Gaussian initial `qvel`.
    pub reset_qvel_std: f32,
    /// Coefficient of the control cost Σ a².
    pub ctrl_cost: f32,
    /// Returns-to-go are divided by this before they enter the model.
    pub rtg_scale: f32,
}

/// One `[[task]]` entry: its index, parameter value and split.
pub struct TaskEntry {
    /// Position in the task list (0, 1, 2, ...).
    pub index: usize,
    /// The task parameter c (one number for every locomotion family).
    pub param: f32,
    /// Train or test.
    pub split: Split,
}

/// Checks that task indices run 0, 1, 2, ... and turns the entries into [`Task`]s.
pub fn tasks_from(
    file: &str,
    episode_len: usize,
    entries: impl IntoIterator<Item = TaskEntry>,
) -> Result<Vec<Task>, ProblemError> {
    entries
        .into_iter()
        .enumerate()
        .map(|(i, e)| {
            if e.index != i {
                return Err(ProblemError::Asset {
                    file: file.to_string(),
                    message: format!("task[{i}].index = {}, expected {i}", e.index),
                });
            }
            Ok(Task {
                index: i,
                param: vec![e.param],
                split: e.split,
                episode_len,
            })
        })
        .collect()
}

/// What a locomotion problem declares about itself, checked against its robot at load time.
pub struct Layout {
    /// Problem id (`--env`).
    pub id: &'static str,
    /// Display name.
    pub name: &'static str,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length (the robot's actuators).
    pub act_dim: usize,
    /// MuJoCo `qpos` length of the robot.
    pub nq: usize,
    /// MuJoCo `qvel` length of the robot.
    pub nv: usize,
}

/// What every locomotion problem holds: its spec, its robot and its episode settings.
#[derive(Debug, Clone)]
pub struct LocomotionProblem {
    spec: ProblemSpec,
    model: Arc<ArticulatedModel>,
    episode: EpisodeParams,
}

impl LocomotionProblem {
    /// Parses the robot, checks it against `layout`, checks the task file `file`'s `[paper]`,
    /// `[[camera]]` and task entries, and builds the problem's spec; its physics revision covers
    /// simulator code revision `sim_revision`, the robot, the episode and physics settings and
    /// `extra` (the family's own settings).
    #[allow(clippy::too_many_arguments)]
    pub fn load(
        robot: (&str, &str),
        layout: &Layout,
        sim_revision: u32,
        extra: &dyn Debug,
        file: &str,
        paper: PaperDefaults,
        cameras: Vec<Camera>,
        episode: EpisodeParams,
        physics: PhysicsParams,
        entries: impl IntoIterator<Item = TaskEntry>,
    ) -> Result<Self, ProblemError> {
        let paper = paper.checked(file, "paper")?;
        let cameras = checked_cameras(file, cameras)?;
        let tasks = tasks_from(file, episode.length, entries)?;
        let revision = physics_revision(
            layout.id,
            sim_revision,
            robot.1,
            &(&episode, &physics, extra),
        );
        let model = ArticulatedModel::from_mjcf(robot.0, robot.1, physics)?;
        let found = (model.actuators().len(), model.nq(), model.nv());
        if found != (layout.act_dim, layout.nq, layout.nv) {
            return Err(ProblemError::Asset {
                file: robot.0.into(),
                message: format!(
                    "{} needs (actuators, nq, nv) = {:?}, the model has {found:?}",
                    layout.id,
                    (layout.act_dim, layout.nq, layout.nv)
                ),
            });
        }
        let spec = ProblemSpec {
            id: layout.id.into(),
            name: layout.name.into(),
            obs_dim: layout.obs_dim,
            obs_bounds: ObsBounds::unbounded(layout.obs_dim),
            act_dim: layout.act_dim,
            task_dim: 1,
            episode_len: episode.length,
            episode_end: EpisodeEnd::TimeLimit,
            tasks,
            reward_variants: vec![RewardVariant::Dense, RewardVariant::Delayed],
            rtg_scale: episode.rtg_scale,
            has_success: false,
            paper,
            physics_revision: revision,
            cameras,
        };
        Ok(Self {
            spec,
            model: Arc::new(model),
            episode,
        })
    }

    /// The problem's spec.
    pub fn spec(&self) -> &ProblemSpec {
        &self.spec
    }

    /// The robot model.
    pub fn model(&self) -> &ArticulatedModel {
        &self.model
    }

    /// A fresh robot for one environment and the parameter of task `task`.
    pub fn body_for(&self, task: usize) -> Result<(Locomotion, f32), ProblemError> {
        let param = self.spec.task(task)?.param[0];
        let body = Locomotion::new(self.model.clone(), self.episode.clone());
        Ok((body, param))
    }

    /// Checks `options` and wraps `env`, task `task`'s environment, in the problem's time
    /// limit, and that in the delayed reward when `options` asks for it.
    pub fn wrapped<E: Env + 'static>(
        &self,
        options: EnvOptions,
        task: usize,
        env: E,
    ) -> Result<Box<dyn Env>, ProblemError> {
        self.spec.wrap(options, task, env)
    }
}

/// A robot, its episode settings and the running simulation.
pub struct Locomotion {
    model: Arc<ArticulatedModel>,
    params: EpisodeParams,
    sim: Articulation,
    xpos: Vector,
}

impl Locomotion {
    /// A robot at rest in its nominal pose.
    pub fn new(model: Arc<ArticulatedModel>, params: EpisodeParams) -> Self {
        let sim = model.build(&model.qpos0(), &vec![0.0; model.nv()]);
        let xpos = sim.root_position();
        Self {
            model,
            params,
            sim,
            xpos,
        }
    }

    /// The episode settings.
    pub fn params(&self) -> &EpisodeParams {
        &self.params
    }

    /// The simulation.
    pub fn sim(&self) -> &Articulation {
        &self.sim
    }

    /// Environment timestep: frame skip × physics timestep, s.
    pub fn dt(&self) -> f32 {
        self.params.frame_skip as f32 * self.model.timestep()
    }

    /// A new episode from `qpos0 + U(−noise, noise)` and `qvel = std·N(0, 1)` (gym's
    /// `reset_model`), drawn from a generator seeded by `seed` alone.
    pub fn reset(&mut self, seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = self.params.reset_qpos_noise;
        let mut qpos = self.model.qpos0();
        for q in &mut qpos {
            *q += rng.random_range(-noise..noise);
        }
        let qvel: Vec<f32> = (0..self.model.nv())
            .map(|_| self.params.reset_qvel_std * rng.sample::<f32, _>(StandardNormal))
            .collect();
        self.set_state(&qpos, &qvel);
    }

    /// Places the robot in state (`qpos`, `qvel`), MuJoCo layouts.
    pub fn set_state(&mut self, qpos: &[f32], qvel: &[f32]) {
        self.sim = self.model.build(qpos, qvel);
        self.xpos = self.sim.root_position();
    }

    /// The root position as MuJoCo's `data.xpos` shows it after a step: `mj_step` computes the
    /// kinematics before it integrates, so after a frame skip `xpos` is the position before its
    /// last physics step (exact after a reset, which runs `mj_forward`). gym's
    /// `get_body_com`, which the ant's reference reward uses, reads it.
    pub fn mujoco_xpos(&self) -> Vector {
        self.xpos
    }

    /// One environment step: `frame_skip` physics steps under `action`.
    pub fn advance(&mut self, action: &[f32]) -> Result<(), Fault> {
        for _ in 0..self.params.frame_skip {
            self.xpos = self.sim.root_position();
            self.sim.step(action)?;
        }
        Ok(())
    }

    /// The control cost of the raw action (the reference uses the unclipped action).
    pub fn ctrl_cost(&self, action: &[f32]) -> f32 {
        self.params.ctrl_cost * action.iter().map(|a| a * a).sum::<f32>()
    }

    /// The robot's state and the task's `goal`, for the cross-checks.
    pub fn privileged(&self, goal: Vec<f32>) -> Privileged {
        Privileged {
            qpos: self.sim.qpos(),
            qvel: self.sim.qvel(),
            goal,
        }
    }
}

/// A locomotion step (no success test): a step whose physics faulted earns no reward, so a
/// blow-up never enters the data as a return.
pub fn locomotion_step(obs: Vec<f32>, reward: f32, terminated: bool, fault: Option<Fault>) -> Step {
    Step {
        obs,
        reward: if fault.is_some() { 0.0 } else { reward },
        terminated,
        truncated: false,
        success: false,
        fault,
    }
}
