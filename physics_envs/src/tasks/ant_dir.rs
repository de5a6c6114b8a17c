//! Ant-Direction: the ant walks along a goal direction θ it cannot observe.
//!
//! | | |
//! |---|---|
//! | observation (27) | torso z, orientation (w, x, y, z), 8 hinge angles (hip_1, ankle_1, ..., ankle_4), root linear velocity (world) and angular velocity (body frame), 8 hinge velocities |
//! | action (8) | torques / 150 in the reference's actuator order hip_4, ankle_4, hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3, clipped to [−1, 1] |
//! | reward | (Δxy / 0.05 s)·(cos θ, sin θ) − 0.5·Σa² + 1 (the contact cost is 0 in the reference stack); xy is the torso's MuJoCo `xpos`, one physics step stale as in the reference |
//! | reset | qpos U(±0.1) on all 15 entries (quaternion normalised), qvel 0.1·N(0, 1) |
//! | termination | state not finite or torso z ∉ [0.2, 1.0]; 200-step time limit |
//!
//! Sources: MACAW / Prompt-DT `tp_envs/ant.py` (`_get_obs`, `reset_model`) and
//! `tp_envs/ant_dir.py` (`step`); the contact cost is dropped because `cfrc_ext` is all zeros
//! under MuJoCo 2.0 (gym issues #1541, #1711). Robot: `assets/ant_dir/`.

use serde::Deserialize;

use crate::paper_defaults::PaperDefaults;

use crate::assets::{ANT, ANT_DIR_TASKS, parse_toml};
use crate::env::validate_action;
use crate::robots::articulated::{ArticulatedModel, Articulation, PhysicsParams};
use crate::tasks::locomotion::{
    EpisodeParams, Layout, Locomotion, LocomotionProblem, TaskEntry, locomotion_step,
};
use crate::{
    Camera, Env, EnvError, EnvOptions, Privileged, Problem, ProblemError, ProblemSpec, Scene,
    Split, Step,
};

/// Observation length.
pub const OBS_DIM: usize = 27;
/// Action length.
pub const ACT_DIM: usize = 8;
/// Index of the root's linear velocity (x, y, z; world frame, m/s: MuJoCo's free-joint
/// `qvel[0..3]`) in the observation.
pub const OBS_LINEAR_VELOCITY: usize = 13;

const LAYOUT: Layout = Layout {
    id: "ant-dir",
    name: "Ant-Direction",
    obs_dim: OBS_DIM,
    act_dim: ACT_DIM,
    nq: 15,
    nv: 14,
};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    index: usize,
    theta: f32,
    split: Split,
}

/// The ant's health rule and survival bonus (`[health]` in the task file).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HealthParams {
    /// Reward for every step.
    pub survive_reward: f32,
    /// The torso height range [lo, hi] outside which the episode terminates.
    pub healthy_z: [f32; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFile {
    paper: PaperDefaults,
    camera: Vec<Camera>,
    episode: EpisodeParams,
    physics: PhysicsParams,
    health: HealthParams,
    task: Vec<Entry>,
}

/// Simulator-code revision of Ant-Direction ([`crate::revision`]): raise it when a change of
/// its code (or of the locomotion code it shares) changes what a step computes.
pub const SIM_REVISION: u32 = 1;

/// The Ant-Direction problem: the robot and its 50 goal directions.
#[derive(Debug, Clone)]
pub struct AntDir {
    base: LocomotionProblem,
    health: HealthParams,
}

impl AntDir {
    /// Loads the embedded robot and task list.
    pub fn load() -> Result<Self, ProblemError> {
        let file: TaskFile = parse_toml(ANT_DIR_TASKS)?;
        let base = LocomotionProblem::load(
            ANT,
            &LAYOUT,
            SIM_REVISION,
            &file.health,
            ANT_DIR_TASKS.0,
            file.paper,
            file.camera,
            file.episode,
            file.physics,
            file.task.into_iter().map(|e| TaskEntry {
                index: e.index,
                param: e.theta,
                split: e.split,
            }),
        )?;
        Ok(Self {
            base,
            health: file.health,
        })
    }

    /// The robot model.
    pub fn model(&self) -> &ArticulatedModel {
        self.base.model()
    }

    /// Builds the un-wrapped environment (no time limit) for `task`.
    pub fn task_env(&self, task: usize) -> Result<AntDirEnv, ProblemError> {
        let (body, param) = self.base.body_for(task)?;
        Ok(AntDirEnv {
            body,
            direction: [param.cos(), param.sin()],
            health: self.health.clone(),
            theta: param,
        })
    }
}

impl Problem for AntDir {
    fn spec(&self) -> &ProblemSpec {
        self.base.spec()
    }

    fn make_env(&self, task: usize, options: EnvOptions) -> Result<Box<dyn Env>, ProblemError> {
        self.base.wrapped(options, task, self.task_env(task)?)
    }
}

/// The ant with a fixed goal direction.
pub struct AntDirEnv {
    body: Locomotion,
    direction: [f32; 2],
    health: HealthParams,
    theta: f32,
}

impl AntDirEnv {
    /// Places the robot directly (MuJoCo `qpos`/`qvel` layouts), for tests and cross-checks.
    pub fn set_state(&mut self, qpos: &[f32], qvel: &[f32]) {
        self.body.set_state(qpos, qvel);
    }

    /// The running simulation.
    pub fn sim(&self) -> &Articulation {
        self.body.sim()
    }

    /// The reward of a transition that moved the torso from `before` to `after` (x, y) under
    /// `action`, alive (MACAW `ant_dir.step`); public so the cross-check can score MuJoCo's
    /// transitions with it.
    pub fn reward(&self, before: [f32; 2], after: [f32; 2], action: &[f32]) -> f32 {
        let progress = ((after[0] - before[0]) * self.direction[0]
            + (after[1] - before[1]) * self.direction[1])
            / self.body.dt();
        progress - self.body.ctrl_cost(action) + self.health.survive_reward
    }

    fn obs(&self) -> Vec<f32> {
        let sim = self.body.sim();
        let mut obs = Vec::with_capacity(OBS_DIM);
        obs.extend_from_slice(&sim.qpos()[2..]);
        obs.extend(sim.qvel());
        obs
    }
}

impl Env for AntDirEnv {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn act_dim(&self) -> usize {
        ACT_DIM
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.body.reset(seed);
        self.obs()
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        validate_action(action, ACT_DIM)?;
        // The reference reads the torso's MuJoCo `xpos`, one physics step stale (Locomotion::
        // mujoco_xpos); the termination test reads the true height.
        let before = self.body.mujoco_xpos();
        let fault = self.body.advance(action).err();
        let after = self.body.mujoco_xpos();
        let z = self.body.sim().root_position().z;
        let reward = self.reward([before.x, before.y], [after.x, after.y], action);
        let [lo, hi] = self.health.healthy_z;
        let obs = self.obs();
        let finite = obs.iter().all(|x| x.is_finite());
        let terminated = fault.is_none() && !(finite && (lo..=hi).contains(&z));
        Ok(locomotion_step(obs, reward, terminated, fault))
    }

    fn privileged(&self) -> Privileged {
        self.body.privileged(vec![self.theta])
    }

    /// The ant and a marker 1 m from its torso in the goal direction.
    fn scene(&self) -> Scene {
        let sim = self.body.sim();
        let p = sim.root_position();
        let [dx, dy] = self.direction;
        sim.scene()
            .with_marker([p.x + dx, p.y + dy, p.z], 0.1)
            .with_caption(format!("direction {:.0}°", self.theta.to_degrees()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The observation's root linear velocity is in the world frame: an ant turned 90° about
    /// z and thrown along world x shows (v, 0) there, and its torso moves along world x.
    #[test]
    fn observed_linear_velocity_is_world_frame() {
        let ant = AntDir::load().unwrap();
        let mut env = ant.task_env(0).unwrap();
        let mut qpos = ant.model().qpos0();
        let half = std::f32::consts::FRAC_PI_4;
        qpos[3..7].copy_from_slice(&[half.cos(), 0.0, 0.0, half.sin()]);
        let mut qvel = vec![0.0; 14];
        qvel[0] = 2.0;
        env.set_state(&qpos, &qvel);
        let x0 = env.sim().root_position();
        let step = env.step(&[0.0; ACT_DIM]).unwrap();
        let v = &step.obs[OBS_LINEAR_VELOCITY..OBS_LINEAR_VELOCITY + 2];
        let moved = env.sim().root_position() - x0;
        assert!((v[0] - 2.0).abs() < 0.1 && v[1].abs() < 0.1, "{v:?}");
        assert!(moved.x > 0.08 && moved.y.abs() < 0.01, "{moved:?}");
    }
}
