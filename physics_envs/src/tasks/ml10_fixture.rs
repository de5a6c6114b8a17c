//! The ML10 meta-tasks on an articulated fixture: the Sawyer pushes a drawer shut, slides a
//! window open, presses a button from the top or pulls a door open; the fixture's handle point
//! fills the observation's object slot.
//!
//! | meta-task | reset | object slot `obs[4:7]`, `obs[7:11]` | reward | success |
//! |---|---|---|---|---|
//! | door-open | safe at the draw, door shut | the handle mesh's centroid and principal frame (x, y, z, w) | 2·hamacher(ready, grab) + 8·opened, 10 once \|obj_x − c_x\| ≤ 0.08 | \|obj_x − c_x\| ≤ 0.08 (θ ≲ −1.39 rad) |
//! | button-press-topdown | box at the draw, button out | the cap face (button + 0.193 m up), the button's quaternion (w, x, y, z) | 5·hamacher(1 − opening, near) + 5·pressed when the tool centre is within 3 cm | \|obj_z − c_z\| ≤ 0.02 (7.35 cm of travel) |
//! | drawer-close | drawer at the draw, slide at −0.15 (15 cm out) | `drawer_link` + (0, −0.16, 0.05), quaternion zeros | 10·hamacher(hamacher(gaussian reach, grip), in place), 10 once ‖obj − c‖ ≤ 0.065 | ‖obj − c‖ ≤ 0.065 (slide ≳ −0.031) |
//! | window-open | window at the draw, slide at 0 | site `handleOpenStart`, quaternion zeros | 10·hamacher(reach, in place along x) | \|obj_x − c_x\| ≤ 0.05 (slide ≥ 0.19) |
//!
//! Source: Meta-World v2.0.0 `sawyer_drawer_close_v2.py`, `sawyer_window_open_v2.py`,
//! `sawyer_button_press_topdown_v2.py`, `sawyer_door_v2.py` (`reset_model`,
//! `_get_pos_objects`, `_get_quat_objects`, `compute_reward`, `evaluate_state`); drawer-close's
//! reward reads the base class's `TARGET_RADIUS` (0.05), not its own `_TARGET_RADIUS` (0.04).
//! The window's `window_handle_pos_init` is read fresh after the reset (v2 reads the site
//! before the scene is updated, which only matters on a task's first reset).

use std::sync::Arc;

use rapier3d::prelude::Vector;

use crate::robots::fixture::FixtureSpec;
use crate::robots::sawyer::{SawyerModel, SawyerScene};
use crate::tasks::metaworld_reward::{hamacher_product, tolerance, tolerance_gaussian};
use crate::tasks::ml1::{
    ACT_DIM, FRAME, OBS_DIM, Outcome, SawyerTask, arm_qpos, frame, observation, sawyer_look,
    sawyer_step,
};
use crate::{Env, EnvError, Privileged, Scene, Step};

/// A meta-task played on a fixture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixtureKind {
    /// drawer-close-v2.
    DrawerClose,
    /// window-open-v2.
    WindowOpen,
    /// button-press-topdown-v2 (the top-down class).
    ButtonPressTopdown,
    /// door-open-v2.
    DoorOpen,
}

impl FixtureKind {
    /// The `[fixture.<name>]` of `assets/ml10/fixtures.toml` it plays on.
    pub fn fixture(self) -> &'static str {
        match self {
            FixtureKind::DrawerClose => "drawer",
            FixtureKind::WindowOpen => "window",
            FixtureKind::ButtonPressTopdown => "buttonbox_topdown",
            FixtureKind::DoorOpen => "door",
        }
    }

    /// The joint coordinate the reset sets.
    fn reset_q(self) -> f32 {
        match self {
            FixtureKind::DrawerClose => -0.15,
            FixtureKind::WindowOpen | FixtureKind::ButtonPressTopdown | FixtureKind::DoorOpen => {
                0.0
            }
        }
    }

    /// The object point of the observation (`_get_pos_objects`).
    fn object(self, scene: &SawyerScene) -> Vector {
        match self {
            FixtureKind::DrawerClose => {
                scene.fixture_link_position() + Vector::new(0.0, -0.16, 0.05)
            }
            FixtureKind::WindowOpen => scene.fixture_site("handleOpenStart"),
            FixtureKind::ButtonPressTopdown => scene.fixture_site("top"),
            FixtureKind::DoorOpen => scene.fixture_frame("handle").translation,
        }
    }

    /// The object quaternion of the observation (`_get_quat_objects`): zeros, a body's
    /// `xquat` (w, x, y, z) or scipy's `as_quat` of a geom frame (x, y, z, w).
    fn quaternion(self, scene: &SawyerScene) -> [f32; 4] {
        match self {
            FixtureKind::DrawerClose | FixtureKind::WindowOpen => [0.0; 4],
            FixtureKind::ButtonPressTopdown => {
                let q = scene.fixture_link_pose().rotation;
                [q.w, q.x, q.y, q.z]
            }
            FixtureKind::DoorOpen => {
                let q = scene.fixture_frame("handle").rotation;
                [q.x, q.y, q.z, q.w]
            }
        }
    }

    /// The reset's constant of button-press-topdown: |hole_z − buttonStart_z|.
    fn press_depth(scene: &SawyerScene, target: Vector) -> f32 {
        (target.z - scene.fixture_housing_site("buttonStart").z).abs()
    }

    /// The v2 reward and success of one step.
    pub fn evaluate(self, s: &FixtureState) -> Outcome {
        let tcp_to_obj = s.obj.distance(s.tcp);
        match self {
            FixtureKind::DrawerClose => {
                const RADIUS: f32 = 0.05;
                let d = s.obj.distance(s.target);
                let margin = (s.obj_init.distance(s.target) - RADIUS).abs();
                let in_place = tolerance(d, 0.0, RADIUS, margin);
                let reach_margin = (s.obj_init.distance(s.tcp_init) - 0.005).abs();
                let reach = tolerance_gaussian(tcp_to_obj, 0.0, 0.005, reach_margin);
                let reach = hamacher_product(reach, s.grip.clamp(0.0, 1.0));
                let success = d <= RADIUS + 0.015;
                let reward = if success {
                    1.0
                } else {
                    hamacher_product(reach, in_place)
                };
                Outcome {
                    reward: 10.0 * reward,
                    success,
                }
            }
            FixtureKind::WindowOpen => {
                const RADIUS: f32 = 0.05;
                let d = (s.obj.x - s.target.x).abs();
                let margin = (s.anchor.x - s.target.x).abs() - RADIUS;
                let in_place = tolerance(d, 0.0, RADIUS, margin);
                let reach_margin = (s.obj_init.distance(s.tcp_init) - 0.02).abs();
                let reach = tolerance(tcp_to_obj, 0.0, 0.02, reach_margin);
                Outcome {
                    reward: 10.0 * hamacher_product(reach, in_place),
                    success: d <= RADIUS,
                }
            }
            FixtureKind::ButtonPressTopdown => {
                let d = (s.target.z - s.obj.z).abs();
                let near = tolerance(tcp_to_obj, 0.0, 0.01, s.obj.distance(s.tcp_init));
                let pressed = tolerance(d, 0.0, 0.005, s.press_depth);
                let mut reward = 5.0 * hamacher_product(1.0 - s.opening, near);
                if tcp_to_obj <= 0.03 {
                    reward += 5.0 * pressed;
                }
                Outcome {
                    reward,
                    success: d <= 0.02,
                }
            }
            FixtureKind::DoorOpen => {
                use std::f32::consts::PI;
                let door = s.obj - Vector::new(0.05, 0.0, 0.0);
                let hand = s.hand;
                let r = ((hand.x - door.x).powi(2) + (hand.y - door.y).powi(2)).sqrt();
                let floor = if r <= 0.12 {
                    0.0
                } else {
                    0.04 * (r - 0.12).ln() + 0.4
                };
                let above_floor = if hand.z >= floor {
                    1.0
                } else {
                    tolerance(floor - hand.z, 0.0, 0.01, floor / 2.0)
                };
                let in_place = tolerance(
                    (hand - door - Vector::new(0.05, 0.03, -0.01)).length(),
                    0.0,
                    0.06,
                    0.5,
                );
                let ready = hamacher_product(above_floor, in_place);
                let opened = 0.2 * f32::from(u8::from(s.q < -PI / 90.0))
                    + 0.8 * tolerance(PI / 2.0 + PI / 6.0 + s.q, 0.0, 0.5, PI / 3.0);
                let grab = (s.grip.clamp(-1.0, 1.0) + 1.0) / 2.0;
                let success = (s.obj.x - s.target.x).abs() <= 0.08;
                let reward = if success {
                    10.0
                } else {
                    2.0 * hamacher_product(ready, grab) + 8.0 * opened
                };
                Outcome { reward, success }
            }
        }
    }
}

/// What the fixture rewards read at one step.
#[derive(Debug, Clone, Copy)]
pub struct FixtureState {
    /// The object point now.
    pub obj: Vector,
    /// The object point after the reset.
    pub obj_init: Vector,
    /// The tool centre now.
    pub tcp: Vector,
    /// The tool centre after the reset.
    pub tcp_init: Vector,
    /// The task parameter c.
    pub target: Vector,
    /// The fixture's anchor position.
    pub anchor: Vector,
    /// The action's grip `a[3]`.
    pub grip: f32,
    /// The hand (`obs[0:3]`).
    pub hand: Vector,
    /// The gripper opening (`obs[3]`).
    pub opening: f32,
    /// The fixture joint's coordinate.
    pub q: f32,
    /// button-press-topdown's |hole_z − buttonStart_z| at reset (0 elsewhere).
    pub press_depth: f32,
}

/// An environment for one fixture task.
pub struct FixtureEnv {
    kind: FixtureKind,
    model: Arc<SawyerModel>,
    fixture: FixtureSpec,
    anchor: [f32; 3],
    target: Vector,
    scene: Option<SawyerScene>,
    /// The object point, the tool centre and the press depth at reset.
    init: Option<(Vector, Vector, f32)>,
    frame: [f32; FRAME],
}

impl FixtureEnv {
    /// The environment of `kind` with `fixture` at `anchor`, the task parameter `target`.
    pub fn new(
        kind: FixtureKind,
        model: Arc<SawyerModel>,
        fixture: FixtureSpec,
        anchor: [f32; 3],
        target: Vector,
    ) -> Self {
        Self {
            kind,
            model,
            fixture,
            anchor,
            target,
            scene: None,
            init: None,
            frame: [0.0; FRAME],
        }
    }

    /// The running scene (after `reset`).
    pub fn sawyer(&self) -> &SawyerScene {
        self.scene.as_ref().expect("reset before reading the scene")
    }

    fn current_frame(&self, scene: &SawyerScene) -> [f32; FRAME] {
        frame(scene, self.kind.object(scene), self.kind.quaternion(scene))
    }
}

impl SawyerTask for FixtureEnv {
    fn running(&mut self) -> Option<&mut SawyerScene> {
        self.scene.as_mut()
    }

    fn observe(&mut self) -> Vec<f32> {
        observation(self.current_frame(self.sawyer()), &mut self.frame)
    }

    fn evaluate(&self, action: &[f32]) -> Outcome {
        let scene = self.sawyer();
        let (obj_init, tcp_init, press_depth) = self.init.expect("reset before stepping");
        self.kind.evaluate(&FixtureState {
            obj: self.kind.object(scene),
            obj_init,
            tcp: scene.tcp_center(),
            tcp_init,
            target: self.target,
            anchor: Vector::from_array(self.anchor),
            grip: action[3],
            hand: scene.hand_position(),
            opening: scene.gripper_opening(),
            q: scene.fixture_q(),
            press_depth,
        })
    }
}

impl Env for FixtureEnv {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn act_dim(&self) -> usize {
        ACT_DIM
    }

    /// No reset noise (Meta-World's tasks are frozen): `seed` changes nothing.
    fn reset(&mut self, _seed: u64) -> Vec<f32> {
        let mut scene = self.model.build_fixture(&self.fixture, self.anchor);
        scene.set_fixture_q(self.kind.reset_q());
        let depth = match self.kind {
            FixtureKind::ButtonPressTopdown => FixtureKind::press_depth(&scene, self.target),
            _ => 0.0,
        };
        self.init = Some((self.kind.object(&scene), scene.tcp_center(), depth));
        self.frame = self.current_frame(&scene);
        self.scene = Some(scene);
        self.observe()
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        sawyer_step(self, action)
    }

    fn privileged(&self) -> Privileged {
        let scene = self.sawyer();
        let mut qpos = arm_qpos(scene);
        qpos.push(scene.fixture_q());
        Privileged {
            qpos,
            qvel: vec![scene.fixture_qdot()],
            goal: self.target.to_array().to_vec(),
        }
    }

    fn scene(&self) -> Scene {
        sawyer_look(self.scene.as_ref(), self.target)
    }
}
