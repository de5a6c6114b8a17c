//! The ML10 meta-tasks on a free object: the Sawyer sweeps a block along the table, carries a
//! ball to a hoop, or pushes a peg into the side hole of a box; the object's point fills the
//! observation's object slot.
//!
//! | meta-task | reset | object slot `obs[4:11]` | reward | success |
//! |---|---|---|---|---|
//! | sweep | block at the draw (2 cm up, it drops) | body origin (the bottom face), xquat (w, x, y, z) | 2g + 6·hamacher(g, in place) with sweep's caging g, 10 within 5 cm of c | ‖obj − c‖ ≤ 0.05 |
//! | peg-insert-side | peg and box at the draw | site `pegGrasp`, (0, 0, 0, 1) (the peg never turns) | hamacher(g, hamacher(in place, collision boxes)) + 1 + 5·in place once lifted, 10 within 0.07 | ‖(head − c)·(1, 2, 2)‖ ≤ 0.07 |
//! | basketball | hoop at the draw; v2's reset: ball at (0, 0.6, 0.03), arm joints j2–j4 kicked to the ball's draw | ball centre, xquat (w, x, y, z) | hamacher(g, in place) + 1 + 5·in place once lifted, 10 once d < 0.08 | d = ‖(obj − t)·(1, 1, 2)‖ ≤ 0.08, t = (c_x, c_y, 0.3) |
//!
//! Source: Meta-World v2.0.0 `sawyer_sweep_v2.py`, `sawyer_basketball_v2.py`,
//! `sawyer_peg_insertion_side_v2.py` (`reset_model`, `_get_pos_objects`, `_get_quat_objects`,
//! `compute_reward`, `evaluate_state`). peg-insert-side reads `peg_head_pos_init` before it
//! places the peg, so its margin always starts from the peg head at the XML pose,
//! [`PEG_HEAD_INIT`].
//!
//! basketball's reset is v2.0.0's as the paper's data had it: the ball body precedes the robot
//! in `sawyer_basketball.xml`, so `_set_obj_xyz` writes the draw into arm joints right_j2–j4 (and
//! zeroes their velocities) while the ball stays at its XML position; the reward's margins still
//! start from the draw (`obj_init_pos`). Meta-World fixed this in April 2024 (PR #476).

use std::sync::Arc;

use rapier3d::prelude::Vector;

use crate::robots::fixture::{FixtureSpec, ObjectSpec};
use crate::robots::sawyer::{SawyerModel, SawyerScene};
use crate::tasks::metaworld_reward::{
    CagingInput, gripper_caging, hamacher_product, rect_prism_tolerance, sweep_caging, tolerance,
};
use crate::tasks::ml1::{
    ACT_DIM, FRAME, OBS_DIM, Outcome, SawyerTask, frame, object_privileged, observation,
    sawyer_look, sawyer_step,
};
use crate::{Env, EnvError, Privileged, Scene, Step};

/// Where v2.0.0's basketball reset leaves the ball (its XML position).
const BALL_XML_POSITION: [f32; 3] = [0.0, 0.6, 0.03];

/// peg-insert-side's `peg_head_pos_init`: the peg head at the peg's XML pose after the hand
/// reset (measured in MuJoCo), whatever the task.
pub const PEG_HEAD_INIT: [f32; 3] = [-0.1, 0.6, 0.0149];

/// The corners of peg-insert-side's two collision boxes, as housing sites.
const PRISMS: [[&str; 2]; 2] = [
    [
        "bottom_right_corner_collision_box_1",
        "top_left_corner_collision_box_1",
    ],
    [
        "bottom_right_corner_collision_box_2",
        "top_left_corner_collision_box_2",
    ],
];

/// A meta-task played with a free object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectKind {
    /// sweep-v2.
    Sweep,
    /// basketball-v2.
    Basketball,
    /// peg-insert-side-v2.
    PegInsertSide,
}

/// What the free-object rewards read at one step.
#[derive(Debug, Clone, Copy)]
pub struct ObjectState {
    /// The caging quantities (the object is the observation's object point).
    pub caging: CagingInput,
    /// The gripper opening (`obs[3]`).
    pub opening: f32,
    /// The task parameter c.
    pub target: Vector,
    /// peg-insert-side: the peg head and the two collision boxes' corners (zeros elsewhere).
    pub head: Vector,
    /// peg-insert-side: `peg_head_pos_init`, the head its margin starts from ([`PEG_HEAD_INIT`]).
    pub head_init: Vector,
    /// The corners (zero, one) of each collision box.
    pub prisms: [[Vector; 2]; 2],
}

impl ObjectKind {
    /// The `[object.<name>]` of `assets/ml10/fixtures.toml`.
    pub fn object(self) -> &'static str {
        match self {
            ObjectKind::Sweep => "block",
            ObjectKind::Basketball => "ball",
            ObjectKind::PegInsertSide => "peg",
        }
    }

    /// The static `[fixture.<name>]` placed at the draw's second half, if any.
    pub fn fixture(self) -> Option<&'static str> {
        match self {
            ObjectKind::Sweep => None,
            ObjectKind::Basketball => Some("hoop"),
            ObjectKind::PegInsertSide => Some("peg_box"),
        }
    }

    /// The v2 reward and success of one step.
    pub fn evaluate(self, s: &ObjectState) -> Outcome {
        let (c, opening, target) = (&s.caging, s.opening, s.target);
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
                let reward = if d < 0.08 {
                    10.0
                } else {
                    carry_reward(c, opening, in_place, 0.035, 0.025, 0.06)
                };
                Outcome {
                    reward,
                    success: d <= 0.08,
                }
            }
            ObjectKind::PegInsertSide => {
                let scaled = |p: Vector| ((p - target) * Vector::new(1.0, 2.0, 2.0)).length();
                let d = scaled(s.head);
                let margin = scaled(s.head_init);
                let collision = hamacher_product(
                    rect_prism_tolerance(s.head, s.prisms[0][0], s.prisms[0][1]),
                    rect_prism_tolerance(s.head, s.prisms[1][0], s.prisms[1][1]),
                );
                let in_place = hamacher_product(tolerance(d, 0.0, 0.07, margin), collision);
                let reward = if d <= 0.07 {
                    10.0
                } else {
                    carry_reward(c, opening, in_place, 0.08, 0.0075, 0.03)
                };
                Outcome {
                    reward,
                    success: d <= 0.07,
                }
            }
        }
    }

    /// The object point of the observation and its quaternion.
    fn observed(self, scene: &SawyerScene, object: &ObjectSpec) -> (Vector, [f32; 4]) {
        match self {
            ObjectKind::Sweep | ObjectKind::Basketball => {
                let pose = scene.object_pose();
                let q = pose.rotation;
                (pose.translation, [q.w, q.x, q.y, q.z])
            }
            // scipy's (x, y, z, w) of the site frame, which never turns.
            ObjectKind::PegInsertSide => {
                let q = scene.object_pose().rotation;
                (scene.object_site(object, "pegGrasp"), [q.x, q.y, q.z, q.w])
            }
        }
    }
}

/// The carry reward basketball and peg-insert-side share: the base caging term g (object
/// radius `radius`, pad threshold `pad`, xz 0.005, high density), or 1 once the object is lifted
/// (within `reach` of the tool centre, fingers not shut, 1 cm above its start); then
/// hamacher(g, in place), plus 1 + 5·in place once lifted.
fn carry_reward(
    c: &CagingInput,
    opening: f32,
    in_place: f32,
    reach: f32,
    radius: f32,
    pad: f32,
) -> f32 {
    let lifted = c.obj.distance(c.tcp) < reach && opening > 0.0 && c.obj.z - 0.01 > c.obj_init.z;
    let g = if lifted {
        1.0
    } else {
        gripper_caging(c, radius, pad, 0.005, true)
    };
    let reward = hamacher_product(g, in_place);
    if lifted {
        reward + 1.0 + 5.0 * in_place
    } else {
        reward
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
    pub fn sawyer(&self) -> &SawyerScene {
        self.scene.as_ref().expect("reset before reading the scene")
    }

    /// `obj_init_pos`: the draw's object position.
    fn object_init(&self) -> Vector {
        Vector::new(self.draw[0], self.draw[1], self.draw[2])
    }

    fn current_frame(&self, scene: &SawyerScene) -> [f32; FRAME] {
        let (point, quat) = self.kind.observed(scene, &self.object);
        frame(scene, point, quat)
    }
}

impl SawyerTask for ObjectEnv {
    fn running(&mut self) -> Option<&mut SawyerScene> {
        self.scene.as_mut()
    }

    fn observe(&mut self) -> Vec<f32> {
        observation(self.current_frame(self.sawyer()), &mut self.frame)
    }

    fn evaluate(&self, action: &[f32]) -> Outcome {
        let scene = self.sawyer();
        // Live pad views: the "initial" pads are the current ones (as for pick-place).
        let [right, left] = scene.pad_positions();
        let (point, _) = self.kind.observed(scene, &self.object);
        let caging = CagingInput {
            grip: action[3],
            obj: point,
            obj_init: self.object_init(),
            tcp: scene.tcp_center(),
            tcp_init: self.tcp_init.expect("reset before stepping"),
            pads: [left, right],
            pads_init: [left, right],
        };
        let (head, prisms) = match self.kind {
            ObjectKind::PegInsertSide => (
                scene.object_site(&self.object, "pegHead"),
                PRISMS.map(|p| p.map(|corner| scene.fixture_housing_site(corner))),
            ),
            _ => (Vector::ZERO, [[Vector::ZERO; 2]; 2]),
        };
        self.kind.evaluate(&ObjectState {
            caging,
            opening: scene.gripper_opening(),
            target: self.target,
            head,
            head_init: Vector::from_array(PEG_HEAD_INIT),
            prisms,
        })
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
            ObjectKind::Sweep | ObjectKind::PegInsertSide => {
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
        self.frame = self.current_frame(&scene);
        self.scene = Some(scene);
        self.observe()
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        sawyer_step(self, action)
    }

    fn privileged(&self) -> Privileged {
        object_privileged(self.sawyer(), self.target)
    }

    fn scene(&self) -> Scene {
        sawyer_look(self.scene.as_ref(), self.target)
    }
}
