//! Cheetah-Velocity: the half-cheetah runs forward at a goal velocity it cannot observe.
//!
//! | | |
//! |---|---|
//! | observation (20) | rootz, rooty, 6 joint angles, 9 velocities (rootx, rootz, rooty, joints), torso position (x, 0, 0.7 + rootz) |
//! | action (6) | bthigh, bshin, bfoot, fthigh, fshin, ffoot torques / gear, clipped to [−1, 1] |
//! | reward | −\|v_x − v_goal\| − 0.05·Σa², v_x = Δrootx / 0.05 s |
//! | reset | qpos U(±0.1), qvel 0.1·N(0, 1) around the nominal pose |
//! | termination | never; 200-step time limit |
//!
//! Sources: MACAW / Prompt-DT `tp_envs/half_cheetah.py` (`_get_obs`, whose last three entries
//! are `get_body_com("torso")`, the body origin with its absolute x) and `half_cheetah_vel.py`
//! (`step`); gym 0.18.3 `half_cheetah.py` (`reset_model`). Robot: `assets/cheetah_vel/`.

use serde::Deserialize;

use crate::paper_defaults::PaperDefaults;

use crate::assets::{CHEETAH_VEL_TASKS, HALF_CHEETAH, parse_toml};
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
pub const OBS_DIM: usize = 20;
/// Action length.
pub const ACT_DIM: usize = 6;
/// Index of the root's forward velocity v_x (`qvel[0]`, m/s) in the observation.
pub const OBS_VX: usize = 8;
/// Index of the torso's absolute x (m) in the observation: the x the reward differentiates.
pub const OBS_TORSO_X: usize = 17;
/// Environment step, s (timestep 0.01 × frame skip 5 of `assets/cheetah_vel/`): the reward's
/// velocity is the torso's x displacement over one step divided by this.
pub const ENV_DT: f32 = 0.05;

const LAYOUT: Layout = Layout {
    id: "cheetah-vel",
    name: "Cheetah-Velocity",
    obs_dim: OBS_DIM,
    act_dim: ACT_DIM,
    nq: 9,
    nv: 9,
};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    index: usize,
    velocity: f32,
    split: Split,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFile {
    paper: PaperDefaults,
    camera: Vec<Camera>,
    episode: EpisodeParams,
    physics: PhysicsParams,
    task: Vec<Entry>,
}

/// Simulator-code revision of Cheetah-Velocity ([`crate::revision`]): raise it when a change
/// of its code (or of the locomotion code it shares) changes what a step computes.
pub const SIM_REVISION: u32 = 1;

/// The Cheetah-Velocity problem: the robot and its 40 goal velocities.
#[derive(Debug, Clone)]
pub struct CheetahVel {
    base: LocomotionProblem,
}

impl CheetahVel {
    /// Loads the embedded robot and task list.
    pub fn load() -> Result<Self, ProblemError> {
        let file: TaskFile = parse_toml(CHEETAH_VEL_TASKS)?;
        let base = LocomotionProblem::load(
            HALF_CHEETAH,
            &LAYOUT,
            SIM_REVISION,
            &(),
            CHEETAH_VEL_TASKS.0,
            file.paper,
            file.camera,
            file.episode,
            file.physics,
            file.task.into_iter().map(|e| TaskEntry {
                index: e.index,
                param: e.velocity,
                split: e.split,
            }),
        )?;
        Ok(Self { base })
    }

    /// The robot model.
    pub fn model(&self) -> &ArticulatedModel {
        self.base.model()
    }

    /// Builds the un-wrapped environment (no time limit) for `task`.
    pub fn task_env(&self, task: usize) -> Result<CheetahVelEnv, ProblemError> {
        let (body, param) = self.base.body_for(task)?;
        Ok(CheetahVelEnv { body, goal: param })
    }
}

impl Problem for CheetahVel {
    fn spec(&self) -> &ProblemSpec {
        self.base.spec()
    }

    fn make_env(&self, task: usize, options: EnvOptions) -> Result<Box<dyn Env>, ProblemError> {
        self.base.wrapped(options, task, self.task_env(task)?)
    }
}

/// The half-cheetah with a fixed goal velocity.
pub struct CheetahVelEnv {
    body: Locomotion,
    goal: f32,
}

impl CheetahVelEnv {
    /// Places the robot directly (MuJoCo `qpos`/`qvel` layouts), for tests and cross-checks.
    pub fn set_state(&mut self, qpos: &[f32], qvel: &[f32]) {
        self.body.set_state(qpos, qvel);
    }

    /// The running simulation.
    pub fn sim(&self) -> &Articulation {
        self.body.sim()
    }

    /// The reward of a transition that moved the torso from `x_before` to `x_after` under
    /// `action` (MACAW `half_cheetah_vel.step`); public so the cross-check can score MuJoCo's
    /// transitions with it.
    pub fn reward(&self, x_before: f32, x_after: f32, action: &[f32]) -> f32 {
        let velocity = (x_after - x_before) / self.body.dt();
        -(velocity - self.goal).abs() - self.body.ctrl_cost(action)
    }

    fn obs(&self) -> Vec<f32> {
        let sim = self.body.sim();
        let q = sim.qpos();
        let mut obs = Vec::with_capacity(OBS_DIM);
        obs.extend_from_slice(&q[1..]);
        obs.extend(sim.qvel());
        obs.extend(sim.root_position().to_array());
        obs
    }
}

impl Env for CheetahVelEnv {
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
        let x_before = self.body.sim().root_position().x;
        let fault = self.body.advance(action).err();
        let reward = self.reward(x_before, self.body.sim().root_position().x, action);
        Ok(locomotion_step(self.obs(), reward, false, fault))
    }

    fn privileged(&self) -> Privileged {
        self.body.privileged(vec![self.goal])
    }

    fn scene(&self) -> Scene {
        let sim = self.body.sim();
        sim.scene().with_caption(format!(
            "target {:.2} m/s, now {:.2} m/s",
            self.goal,
            sim.qvel()[0]
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `obs[OBS_VX]` is the forward velocity: it matches the torso's x displacement per step.
    #[test]
    fn observed_vx_is_the_forward_velocity() {
        let cheetah = CheetahVel::load().unwrap();
        let mut env = cheetah.task_env(0).unwrap();
        let mut qvel = vec![0.0; 9];
        qvel[0] = 1.5;
        env.set_state(&cheetah.model().qpos0(), &qvel);
        let x0 = env.sim().root_position().x;
        let step = env.step(&[0.0; ACT_DIM]).unwrap();
        let dx = env.sim().root_position().x - x0;
        assert!((step.obs[OBS_TORSO_X] - env.sim().root_position().x).abs() < 1e-6);
        // 5 × 0.01 in f32 is 0.049999997: the same step to 6e-8 relative
        assert!((env.body.dt() - ENV_DT).abs() < 1e-7);
        assert!(
            (step.obs[OBS_VX] - dx / 0.05).abs() < 0.3,
            "{} vs {}",
            step.obs[OBS_VX],
            dx / 0.05
        );
    }
}
