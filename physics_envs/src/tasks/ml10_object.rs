//! The ML10 meta-tasks on a free object: the Sawyer sweeps a block along the table, or carries
//! a ball to a hoop; the object's body frame fills the observation's object slot.
//!
//! | meta-task | reset | object slot `obs[4:11]` | reward | success |
//! |---|---|---|---|---|
//! | sweep | block at the draw (2 cm up, it drops) | body origin (the bottom face), xquat (w, x, y, z) | 2g + 6·hamacher(g, in place) with sweep's caging g, 10 within 5 cm of c | ‖obj − c‖ ≤ 0.05 |
//! | basketball | hoop at the draw; v2's reset: ball at (0, 0.6, 0.03), arm joints j2–j4 kicked to the ball's draw | ball centre, xquat (w, x, y, z) | hamacher(g, in place) + 1 + 5·in place once lifted, 10 once d < 0.08 | d = ‖(obj − t)·(1, 1, 2)‖ ≤ 0.08, t = (c_x, c_y, 0.3) |
//!
//! Source: Meta-World v2.0.0 `sawyer_sweep_v2.py`, `sawyer_basketball_v2.py` (`reset_model`,
//! `_get_pos_objects`, `_get_quat_objects`, `compute_reward`, `evaluate_state`).
//!
//! basketball's reset is v2.0.0's as the paper's data had it: the ball body precedes the robot
//! in `sawyer_basketball.xml`, so `_set_obj_xyz` writes the draw into arm joints right_j2–j4 (and
//! zeroes their velocities) while the ball stays at its XML position; the reward's margins still
//! start from the draw (`obj_init_pos`). Meta-World fixed this in April 2024 (PR #476).

use std::sync::Arc;

use rapier3d::prelude::Vector;

use crate::env::validate_action;
use crate::robots::fixture::{FixtureSpec, ObjectSpec};
use crate::robots::sawyer::{SawyerModel, SawyerScene};
use crate::tasks::metaworld_reward::{
    CagingInput, gripper_caging, hamacher_product, sweep_caging, tolerance,
};
use crate::tasks::ml1::{ACT_DIM, FRAME, OBS_DIM, Outcome, observation};
use crate::{Env, EnvError, Privileged, Step};

/// Where v2.0.0's basketball reset leaves the ball (its XML position).
const BALL_XML_POSITION: [f32; 3] = [0.0, 0.6, 0.03];

/// A meta-task played with a free object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectKind {
    /// sweep-v2.
    Sweep,
    /// basketball-v2.
    Basketball,
}

impl ObjectKind {
    /// The `[object.<name>]` of `assets/ml10/fixtures.toml`.
    pub fn object(self) -> &'static str {
        match self {
            ObjectKind::Sweep => "block",
            ObjectKind::Basketball => "ball",
        }
    }

    /// The static `[fixture.<name>]` placed at the draw's second half, if any.
    pub fn fixture(self) -> Option<&'static str> {
        match self {
            ObjectKind::Sweep => None,
            ObjectKind::Basketball => Some("hoop"),
        }
    }

    /// The v2 reward and success of one step.
    pub fn evaluate(self, c: &CagingInput, opening: f32, target: Vector) -> Outcome {
        match self {
            ObjectKind::Sweep => {
                let d = c.obj.distance(target);
                let in_place = tolerance(d, 0.0, 0.05, c.obj_init.distance(target));
                let g = sweep_caging(c);
                let reward = if d < 0.05 {
                    10.0
                } else {
                    2.0 * g + 6.0 * hamacher_product(g, in_place)
                };
                Outcome {
                    reward,
                    success: d <= 0.05,
                }
            }
            ObjectKind::Basketball => {
                let t = Vector::new(target.x, target.y, 0.3);
                let scaled = |p: Vector| ((p - t) * Vector::new(1.0, 1.0, 2.0)).length();
                let d = scaled(c.obj);
                let in_place = tolerance(d, 0.0, 0.08, scaled(c.obj_init));
                let lifted =
                    c.obj.distance(c.tcp) < 0.035 && opening > 0.0 && c.obj.z - 0.01 > c.obj_init.z;
                let g = if lifted {
                    1.0
                } else {
                    gripper_caging(c, 0.025, 0.06, 0.005, true)
                };
                let mut reward = hamacher_product(g, in_place);
                if lifted {
                    reward += 1.0 + 5.0 * in_place;
                }
                if d < 0.08 {
                    reward = 10.0;
                }
                Outcome {
                    reward,
                    success: d <= 0.08,
                }
            }
        }
    }
}

/// An environment for one free-object task.
pub struct ObjectEnv {
    kind: ObjectKind,
    model: Arc<SawyerModel>,
    object: ObjectSpec,
    fixture: Option<FixtureSpec>,
    /// The task's draw.
    draw: Vec<f32>,
    target: Vector,
    scene: Option<SawyerScene>,
    tcp_init: Option<Vector>,
    frame: [f32; FRAME],
}

impl ObjectEnv {
    /// The environment of `kind` for the task drawn as `draw`, with the task parameter
    /// `target`.
    pub fn new(
        kind: ObjectKind,
        model: Arc<SawyerModel>,
        object: ObjectSpec,
        fixture: Option<FixtureSpec>,
        draw: Vec<f32>,
        target: Vector,
    ) -> Self {
        Self {
            kind,
            model,
            object,
            fixture,
            draw,
            target,
            scene: None,
            tcp_init: None,
            frame: [0.0; FRAME],
        }
    }

    /// The running scene (after `reset`).
    pub fn scene(&self) -> &SawyerScene {
        self.scene.as_ref().expect("reset before reading the scene")
    }

    /// `obj_init_pos`: the draw's object position.
    fn object_init(&self) -> Vector {
        Vector::new(self.draw[0], self.draw[1], self.draw[2])
    }

    fn current_frame(scene: &SawyerScene) -> [f32; FRAME] {
        let mut f = [0.0; FRAME];
        f[..3].copy_from_slice(&scene.hand_position().to_array());
        f[3] = scene.gripper_opening();
        let pose = scene.object_pose();
        f[4..7].copy_from_slice(&pose.translation.to_array());
        let q = pose.rotation;
        f[7..11].copy_from_slice(&[q.w, q.x, q.y, q.z]);
        f
    }
}

impl Env for ObjectEnv {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn act_dim(&self) -> usize {
        ACT_DIM
    }

    /// No reset noise: `seed` changes nothing.
    fn reset(&mut self, _seed: u64) -> Vec<f32> {
        let fixture = self
            .fixture
            .as_ref()
            .map(|f| (f, [self.draw[3], self.draw[4], self.draw[5]]));
        let scene = match self.kind {
            ObjectKind::Sweep => {
                let at = self.object_init().to_array();
                self.model.build_object(&self.object, at, fixture)
            }
            ObjectKind::Basketball => {
                let mut scene = self
                    .model
                    .build_object(&self.object, BALL_XML_POSITION, fixture);
                let mut q = scene.arm_qpos();
                q[2..5].copy_from_slice(&self.draw[..3]);
                scene.set_arm_qpos(&q);
                scene
            }
        };
        self.tcp_init = Some(scene.tcp_center());
        self.frame = Self::current_frame(&scene);
        self.scene = Some(scene);
        observation(Self::current_frame(self.scene()), &mut self.frame)
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        validate_action(action, ACT_DIM)?;
        let scene = self.scene.as_mut().ok_or(EnvError::NotRunning)?;
        scene.move_mocap([action[0], action[1], action[2]]);
        let fault = scene.step(action[3]).err();
        let obs = observation(Self::current_frame(self.scene()), &mut self.frame);
        let outcome = match fault {
            Some(_) => Outcome {
                reward: 0.0,
                success: false,
            },
            None => {
                let scene = self.scene();
                // Live pad views: the "initial" pads are the current ones (as for pick-place).
                let [right, left] = scene.pad_positions();
                let caging = CagingInput {
                    grip: action[3],
                    obj: scene.object_pose().translation,
                    obj_init: self.object_init(),
                    tcp: scene.tcp_center(),
                    tcp_init: self.tcp_init.expect("reset before stepping"),
                    pads: [left, right],
                    pads_init: [left, right],
                };
                self.kind
                    .evaluate(&caging, scene.gripper_opening(), self.target)
            }
        };
        Ok(Step {
            obs,
            reward: outcome.reward,
            terminated: false,
            truncated: false,
            success: outcome.success,
            fault,
        })
    }

    fn privileged(&self) -> Privileged {
        let scene = self.scene();
        let mut qpos = scene.arm_qpos().to_vec();
        qpos.extend(scene.finger_qpos());
        let pose = scene.object_pose();
        qpos.extend(pose.translation.to_array());
        let q = pose.rotation;
        qpos.extend([q.w, q.x, q.y, q.z]);
        Privileged {
            qpos,
            qvel: scene.object_velocity().to_array().to_vec(),
            goal: self.target.to_array().to_vec(),
        }
    }
}
