//! Meta-World's scripted policies for reach, push, pick-place and the ML10 fixture tasks.
//!
//! Source: Meta-World v2 `metaworld/policies/sawyer_{reach,push,pick_place,drawer_close,
//! window_open,button_press_topdown,door_open,sweep,basketball,peg_insertion_side}_v2_policy.py`. Each policy picks a target point from the hand and object
//! positions in the observation, moves the hand towards it with a proportional gain (the env
//! clips the action to [−1, 1]) and sets the grip. The goal is hidden in ML1 observations
//! (`obs[36:39]` = 0), so the policies read it from the privileged state, as the issue demands
//! and as Meta-World's policies would from a goal-visible observation.

use physics_envs::Privileged;
use physics_envs::tasks::ml10::MetaTask;

use crate::policy::Policy;

/// Which scripted policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScriptedTask {
    /// `SawyerReachV2Policy`.
    Reach,
    /// `SawyerPushV2Policy`.
    Push,
    /// `SawyerPickPlaceV2Policy`.
    PickPlace,
    /// `SawyerDrawerCloseV2Policy`: over the open drawer, down in front of it, push it shut.
    DrawerClose,
    /// `SawyerWindowOpenV2Policy`: beside the handle, down, push it along +x.
    WindowOpen,
    /// `SawyerButtonPressTopdownV2Policy`: above the button, then straight down on it.
    ButtonPressTopdown,
    /// `SawyerDoorOpenV2Policy`: behind the handle with closed fingers, drag it round.
    DoorOpen,
    /// `SawyerSweepV2Policy`: grip the block loosely, drag it along +x, let go.
    Sweep,
    /// `SawyerBasketballV2Policy`: grasp the ball, lift it, carry it over the hoop.
    Basketball,
    /// `SawyerPegInsertionSideV2Policy`: grasp the peg, line it up with the hole, push it in.
    PegInsertSide,
}

impl ScriptedTask {
    /// The policy of an ML10 meta-task.
    pub fn for_meta_task(meta: MetaTask) -> Self {
        match meta {
            MetaTask::Reach => ScriptedTask::Reach,
            MetaTask::Push => ScriptedTask::Push,
            MetaTask::PickPlace => ScriptedTask::PickPlace,
            MetaTask::DoorOpen => ScriptedTask::DoorOpen,
            MetaTask::DrawerClose => ScriptedTask::DrawerClose,
            MetaTask::ButtonPressTopdown => ScriptedTask::ButtonPressTopdown,
            MetaTask::PegInsertSide => ScriptedTask::PegInsertSide,
            MetaTask::WindowOpen => ScriptedTask::WindowOpen,
            MetaTask::Sweep => ScriptedTask::Sweep,
            MetaTask::Basketball => ScriptedTask::Basketball,
        }
    }
}

/// The policies' "far from the object" test of their grip: more than 4 cm away in xy or more
/// than `dz` in z.
fn far(hand: [f32; 3], object: [f32; 3], dz: f32) -> bool {
    let xy = ((hand[0] - object[0]).powi(2) + (hand[1] - object[1]).powi(2)).sqrt();
    xy > 0.04 || (hand[2] - object[2]).abs() > dz
}

/// The fixture policies' proportional gain (`move(..., p=25)`).
const FIXTURE_GAIN: f32 = 25.0;

/// The policies aim 5 mm behind the puck's centre in x.
const PUCK_OFFSET_X: f32 = -0.005;

/// A Meta-World scripted expert.
pub struct MetaWorldExpert {
    task: ScriptedTask,
}

impl MetaWorldExpert {
    /// The scripted policy of `task`.
    pub fn new(task: ScriptedTask) -> Self {
        Self { task }
    }

    /// (target point, proportional gain, grip) for the current observation.
    fn plan(
        &self,
        hand: [f32; 3],
        puck: [f32; 3],
        opening: f32,
        goal: [f32; 3],
    ) -> ([f32; 3], f32, f32) {
        let aim = [puck[0] + PUCK_OFFSET_X, puck[1], puck[2]];
        let xy = ((hand[0] - aim[0]).powi(2) + (hand[1] - aim[1]).powi(2)).sqrt();
        let above = |dz: f32| [aim[0], aim[1], aim[2] + dz];
        match self.task {
            ScriptedTask::Reach => (goal, 5.0, 0.0),
            ScriptedTask::Push => {
                let target = if xy > 0.02 {
                    above(0.2)
                } else if (hand[2] - aim[2]).abs() > 0.04 {
                    above(0.03)
                } else {
                    goal
                };
                // The grip tests the puck itself, not the offset aim point.
                let xy_puck = ((hand[0] - puck[0]).powi(2) + (hand[1] - puck[1]).powi(2)).sqrt();
                let grip = if xy_puck > 0.02 || (hand[2] - puck[2]).abs() > 0.10 {
                    0.0
                } else {
                    0.6
                };
                (target, 10.0, grip)
            }
            ScriptedTask::PickPlace => {
                let target = if xy > 0.02 {
                    above(0.1)
                } else if (hand[2] - aim[2]).abs() > 0.05 && aim[2] < 0.04 {
                    above(0.03)
                } else if opening > 0.73 {
                    hand
                } else {
                    goal
                };
                let d = (0..3)
                    .map(|k| (hand[k] - puck[k]).powi(2))
                    .sum::<f32>()
                    .sqrt();
                let grip = if d < 0.07 { 1.0 } else { 0.0 };
                (target, 10.0, grip)
            }
            ScriptedTask::DrawerClose => {
                let d = [puck[0], puck[1], puck[2] - 0.02];
                let target = if hand[1] > d[1] {
                    if hand[2] < d[2] + 0.23 {
                        [hand[0], hand[1], d[2] + 0.5]
                    } else {
                        [d[0], d[1] - 0.075, d[2] + 0.23]
                    }
                } else if (hand[2] - d[2]).abs() > 0.04 {
                    [d[0], d[1] - 0.075, d[2]]
                } else {
                    d
                };
                (target, FIXTURE_GAIN, 1.0)
            }
            ScriptedTask::WindowOpen => {
                let w = [puck[0] - 0.03, puck[1] - 0.03, puck[2] - 0.08];
                let xy = ((hand[0] - w[0]).powi(2) + (hand[1] - w[1]).powi(2)).sqrt();
                let target = if xy > 0.04 {
                    [w[0], w[1], w[2] + 0.3]
                } else if (hand[2] - w[2]).abs() > 0.02 {
                    w
                } else {
                    [w[0] + 0.1, w[1], w[2]]
                };
                (target, FIXTURE_GAIN, 1.0)
            }
            ScriptedTask::ButtonPressTopdown => {
                let xy = ((hand[0] - puck[0]).powi(2) + (hand[1] - puck[1]).powi(2)).sqrt();
                let target = if xy > 0.04 {
                    [puck[0], puck[1], puck[2] + 0.1]
                } else {
                    puck
                };
                (target, FIXTURE_GAIN, 1.0)
            }
            ScriptedTask::DoorOpen => {
                let d = [puck[0] - 0.05, puck[1], puck[2]];
                let xy = ((hand[0] - d[0]).powi(2) + (hand[1] - d[1]).powi(2)).sqrt();
                let target = if xy > 0.12 {
                    [d[0] + 0.06, d[1] + 0.02, d[2] + 0.2]
                } else if (hand[2] - d[2]).abs() > 0.04 {
                    [d[0] + 0.06, d[1] + 0.02, d[2]]
                } else {
                    d
                };
                (target, FIXTURE_GAIN, 1.0)
            }
            ScriptedTask::Sweep => {
                let cube = [puck[0], puck[1], puck[2] + 0.015];
                let xy = ((hand[0] - cube[0]).powi(2) + (hand[1] - cube[1]).powi(2)).sqrt();
                let target = if hand[0] < 0.2 && xy > 0.04 {
                    [cube[0], cube[1], cube[2] + 0.3]
                } else if hand[0] < 0.2 && (hand[2] - cube[2]).abs() > 0.04 {
                    cube
                } else {
                    [goal[0], goal[1], goal[2] + 0.1]
                };
                let grip = if far(hand, puck, 0.15) {
                    -1.0
                } else if puck[0] < 0.4 {
                    0.7
                } else {
                    -1.0
                };
                (target, FIXTURE_GAIN, grip)
            }
            ScriptedTask::Basketball => {
                let ball = [puck[0], puck[1], puck[2] + 0.01];
                let xy = ((hand[0] - ball[0]).powi(2) + (hand[1] - ball[1]).powi(2)).sqrt();
                let target = if xy > 0.04 {
                    [ball[0], ball[1], ball[2] + 0.3]
                } else if (hand[2] - ball[2]).abs() > 0.025 {
                    ball
                } else if (ball[2] - 0.35).abs() > 0.025 {
                    [hand[0], hand[1], 0.35]
                } else {
                    // The policy aims at y 0.875, z 0.35, not at the reward's target.
                    [goal[0], 0.875, 0.35]
                };
                let grip = if far(hand, puck, 0.15) { -1.0 } else { 0.6 };
                (target, FIXTURE_GAIN, grip)
            }
            ScriptedTask::PegInsertSide => {
                let peg = puck;
                let hole = [-0.35, goal[1], 0.16];
                let xy = ((hand[0] - peg[0]).powi(2) + (hand[1] - peg[1]).powi(2)).sqrt();
                let yz = ((peg[1] - hole[1]).powi(2) + (peg[2] - hole[2]).powi(2)).sqrt();
                let target = if xy > 0.04 {
                    [peg[0], peg[1], peg[2] + 0.3]
                } else if (hand[2] - peg[2]).abs() > 0.025 {
                    peg
                } else if yz > 0.03 {
                    [hole[0] + 0.4, hole[1], hole[2]]
                } else {
                    hole
                };
                let grip = if far(hand, peg, 0.15) { -1.0 } else { 0.6 };
                (target, FIXTURE_GAIN, grip)
            }
        }
    }
}

impl Policy for MetaWorldExpert {
    fn reset(&mut self, _seed: u64) {}

    fn act(&mut self, obs: &[f32], state: &Privileged) -> Vec<f32> {
        let hand = [obs[0], obs[1], obs[2]];
        let puck = [obs[4], obs[5], obs[6]];
        let goal = [state.goal[0], state.goal[1], state.goal[2]];
        let (target, gain, grip) = self.plan(hand, puck, obs[3], goal);
        let mut action: Vec<f32> = (0..3)
            .map(|k| (gain * (target[k] - hand[k])).clamp(-1.0, 1.0))
            .collect();
        action.push(grip);
        action
    }
}
