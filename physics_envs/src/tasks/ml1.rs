//! Meta-World ML1 Reach, Push and Pick-Place on the Sawyer scene: 50 frozen object/goal
//! positions per problem, the goal hidden from the agent, the v2 rewards.
//!
//! | | |
//! |---|---|
//! | observation (39) | hand xyz, gripper opening, puck xyz, puck quaternion (x, y, z, w), 7 zeros; the same 18 of the previous step; goal zeros (ML1 is partially observable) |
//! | action (4) | Δmocap = clip(`a[:3]`, −1, 1)/100, gripper `a[3]` (+1 closes) |
//! | reward | reach: 10·tolerance(‖tcp − goal‖, 0.05); push and pick-place: caging, in-place and grasp terms, 10 in the goal region |
//! | success | reach, push: distance ≤ 0.05; pick-place: ‖puck − goal‖ ≤ 0.07; the first success ends the episode |
//! | reset | the home state of [`SawyerModel::home`], puck at the task's object position; no noise |
//! | termination | at the first success (the author's copy), else after `max_path_length + 1` steps: 501 for reach and push, 101 for pick-place (`assets/ml1/tasks.toml`) |
//! | physics | the Sawyer scene with the problem's `[solver.<id>]` settings where `scene.toml` has them (reach: one substep of 16 sweeps; it never grasps) |
//!
//! Source: Meta-World v2 `sawyer_xyz_env.py` (`_get_obs`, `step`), `sawyer_reach_v2.py`,
//! `sawyer_push_v2.py`, `sawyer_pick_place_v2.py`; the episode end and the splits from the
//! minimalist-prompt author's repository (mengsong16/prompt_dt). The reset
//! follows v3 (the previous frame equals the current one): v2 left the last episode's frame
//! there (Meta-World PR #385), which would make an episode depend on its predecessor.

use std::collections::BTreeMap;
use std::sync::Arc;

use rapier3d::prelude::Vector;
use serde::Deserialize;

use crate::paper_defaults::PaperDefaults;

use crate::assets::{ML1_TASKS, SAWYER_SCENE, SAWYER_URDF, parse_toml};
use crate::env::validate_action;
use crate::revision::physics_revision;
use crate::robots::sawyer::{SawyerModel, SawyerScene, SceneParams};
use crate::scene::checked_cameras;
use crate::tasks::metaworld_reward::{
    CagingInput, gripper_caging, hamacher_product, pick_place_caging, tolerance,
};
use crate::tasks::ml10::MetaTask;
use crate::{
    Camera, Env, EnvError, EnvOptions, EpisodeEnd, ObsBounds, Privileged, Problem, ProblemError,
    ProblemSpec, RewardVariant, Scene, Split, Step, Task,
};

/// Observation length.
pub const OBS_DIM: usize = 39;
/// Action length.
pub const ACT_DIM: usize = 4;
/// One frame of the observation: hand, opening, puck position and quaternion, padding.
pub(crate) const FRAME: usize = 18;

/// The box the hand position is declared to stay in (`SawyerXYZEnv._HAND_SPACE`, Meta-World v2
/// `sawyer_xyz_env.py`, the same in the author's vendored copy); every meta-task's mocap range
/// lies inside it.
const HAND_SPACE: ([f32; 3], [f32; 3]) = ([-0.525, 0.348, -0.0525], [0.525, 1.025, 0.7]);

/// Meta-World's declared observation space (`SawyerXYZEnv.observation_space`): per frame the
/// hand in [`HAND_SPACE`], the gripper opening in [−1, 1] and 14 unbounded object coordinates;
/// the hidden goal's three zeros bounded by [0, 0].
pub(crate) fn observation_bounds() -> ObsBounds {
    let (hand_low, hand_high) = HAND_SPACE;
    let mut bounds = ObsBounds {
        low: Vec::with_capacity(OBS_DIM),
        high: Vec::with_capacity(OBS_DIM),
    };
    for _ in 0..2 {
        bounds.low.extend(hand_low);
        bounds.low.push(-1.0);
        bounds.low.extend([f32::NEG_INFINITY; FRAME - 4]);
        bounds.high.extend(hand_high);
        bounds.high.push(1.0);
        bounds.high.extend([f32::INFINITY; FRAME - 4]);
    }
    bounds.low.extend([0.0; 3]);
    bounds.high.extend([0.0; 3]);
    bounds
}

/// Which ML1 problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ml1Kind {
    /// reach-v2: bring the tool centre to the goal.
    Reach,
    /// push-v2: push the puck to the goal on the table.
    Push,
    /// pick-place-v2: grasp the puck and carry it to the goal in the air.
    PickPlace,
}

impl Ml1Kind {
    /// Every ML1 problem.
    pub const ALL: [Ml1Kind; 3] = [Ml1Kind::Reach, Ml1Kind::Push, Ml1Kind::PickPlace];

    /// The registry id.
    pub fn id(self) -> &'static str {
        match self {
            Ml1Kind::Reach => "ml1-reach",
            Ml1Kind::Push => "ml1-push",
            Ml1Kind::PickPlace => "ml1-pick-place",
        }
    }

    fn name(self) -> &'static str {
        match self {
            Ml1Kind::Reach => "ML1-Reach",
            Ml1Kind::Push => "ML1-Push",
            Ml1Kind::PickPlace => "ML1-Pick-Place",
        }
    }

    /// Success radius (reach-v2 / push-v2 0.05, pick-place-v2 0.07).
    pub fn success_radius(self) -> f32 {
        match self {
            Ml1Kind::Reach | Ml1Kind::Push => 0.05,
            Ml1Kind::PickPlace => 0.07,
        }
    }
}

/// Radius inside which push and pick-place pay the full reward of 10 (`TARGET_RADIUS`).
const TARGET_RADIUS: f32 = 0.05;

/// Everything Meta-World's v2 rewards read at one step: the state after the step, what the
/// reset recorded, the task and the action's grip. [`Ml1Env`] fills it from its scene; the
/// cross-check fills it from Meta-World's own transitions.
#[derive(Debug, Clone, Copy)]
pub struct RewardInput {
    /// The caging quantities: `a[3]`, the object, the tool centre and the pads (left, right),
    /// now and at reset.
    pub caging: CagingInput,
    /// `obs[3]`, the gripper opening.
    pub opening: f32,
    /// The goal.
    pub target: Vector,
    /// Where the hand reset puts the hand (`hand_init_pos`): reach's margin is measured from it.
    pub hand_init: Vector,
}

impl Ml1Kind {
    /// The v2 reward and success of one step (reach-v2, push-v2, pick-place-v2
    /// `compute_reward` and `evaluate_state`).
    pub fn evaluate(self, input: &RewardInput) -> Outcome {
        let c = &input.caging;
        let (obj, tcp, target) = (c.obj, c.tcp, input.target);
        let obj_to_target = obj.distance(target);
        let in_place = tolerance(
            obj_to_target,
            0.0,
            TARGET_RADIUS,
            c.obj_init.distance(target),
        );
        let tcp_to_obj = obj.distance(tcp);
        match self {
            Ml1Kind::Reach => {
                let d = tcp.distance(target);
                Outcome {
                    reward: 10.0 * tolerance(d, 0.0, 0.05, input.hand_init.distance(target)),
                    success: d <= self.success_radius(),
                }
            }
            Ml1Kind::Push => {
                let grasped = gripper_caging(c, 0.015, 0.05, 0.005, true);
                let mut reward = 2.0 * grasped;
                if tcp_to_obj < 0.02 && input.opening > 0.0 {
                    reward += 1.0 + reward + 5.0 * in_place;
                }
                if obj_to_target < TARGET_RADIUS {
                    reward = 10.0;
                }
                Outcome {
                    reward,
                    success: obj_to_target <= self.success_radius(),
                }
            }
            Ml1Kind::PickPlace => {
                let grasped = pick_place_caging(c);
                let mut reward = hamacher_product(grasped, in_place);
                if tcp_to_obj < 0.02 && input.opening > 0.0 && obj.z - 0.01 > c.obj_init.z {
                    reward += 1.0 + 5.0 * in_place;
                }
                if obj_to_target < TARGET_RADIUS {
                    reward = 10.0;
                }
                Outcome {
                    reward,
                    success: obj_to_target <= self.success_radius(),
                }
            }
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Ranges {
    object_low: [f32; 3],
    object_high: [f32; 3],
    goal_low: [f32; 3],
    goal_high: [f32; 3],
    min_xy_distance: f32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EpisodeSection {
    rtg_scale: f32,
    /// Meta-World's `max_path_length` per problem id.
    max_path_length: BTreeMap<String, usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskEntry {
    index: usize,
    object: [f32; 3],
    goal: [f32; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFile {
    /// The test task indices per problem id.
    split: BTreeMap<String, Vec<usize>>,
    /// The paper's settings per problem id.
    paper: BTreeMap<String, PaperDefaults>,
    ranges: Ranges,
    episode: EpisodeSection,
    camera: Vec<Camera>,
    task: Vec<TaskEntry>,
}

/// Rounding slack of the 4-decimal task tables when checking them.
pub(crate) const RANGE_SLACK: f32 = 1e-4;

/// ML1's 50 draws (object ‖ goal), as `assets/ml1/tasks.toml` stores them: ML10's reach
/// meta-task draws the same stream.
pub(crate) fn task_draws() -> Result<Vec<[f32; 6]>, ProblemError> {
    let file: TaskFile = parse_toml(ML1_TASKS)?;
    Ok(file
        .task
        .iter()
        .map(|t| {
            let [a, b, c] = t.object;
            let [d, e, f] = t.goal;
            [a, b, c, d, e, f]
        })
        .collect())
}

fn within(p: [f32; 3], lo: [f32; 3], hi: [f32; 3]) -> bool {
    (0..3).all(|k| p[k] >= lo[k] - RANGE_SLACK && p[k] <= hi[k] + RANGE_SLACK)
}

/// Every `[solver.<id>]` of the scene file names an ML1 problem or an ML10 meta-task
/// (`ml10-<meta-task>`).
pub(crate) fn check_solver_keys(params: &SceneParams) -> Result<(), ProblemError> {
    let known: Vec<String> = Ml1Kind::ALL
        .iter()
        .map(|k| k.id().to_string())
        .chain(MetaTask::ALL.iter().map(|m| m.solver_id()))
        .collect();
    match params.solver.keys().find(|id| !known.contains(id)) {
        Some(id) => Err(ProblemError::Asset {
            file: SAWYER_SCENE.0.to_string(),
            message: format!(
                "[solver.{id}] names no ML1 problem or ML10 meta-task (expected one of {})",
                known.join(", ")
            ),
        }),
        None => Ok(()),
    }
}

/// Simulator-code revision of the ML1 problems ([`crate::revision`]): raise it when a change
/// of the Sawyer, scene, reward or success code changes what a step computes.
pub const SIM_REVISION: u32 = 1;

/// One ML1 problem: the Sawyer scene, its 50 tasks and the reward of its kind.
pub struct Ml1 {
    kind: Ml1Kind,
    spec: ProblemSpec,
    model: Arc<SawyerModel>,
    objects: Vec<[f32; 3]>,
    goals: Vec<[f32; 3]>,
}

impl Ml1 {
    /// Loads the scene and the task table, checking indices, ranges, the object-goal distance
    /// rule and the test split.
    pub fn load(kind: Ml1Kind) -> Result<Self, ProblemError> {
        let file: TaskFile = parse_toml(ML1_TASKS)?;
        let bad = |message: String| ProblemError::Asset {
            file: ML1_TASKS.0.to_string(),
            message,
        };
        let params = SceneParams::load()?;
        check_solver_keys(&params)?;
        let params = params.for_problem(kind.id());
        // The revision covers the ML1 solver tables only: ML10's `[solver.ml10-*]` tables do
        // not change what an ML1 step computes, and its datasets keep their revision.
        let mut scene = params.clone();
        scene
            .solver
            .retain(|id, _| Ml1Kind::ALL.iter().any(|k| k.id() == id));
        let model = Arc::new(SawyerModel::with_params(params)?);
        let r = &file.ranges;
        let mut objects = Vec::new();
        let mut goals = Vec::new();
        for (i, t) in file.task.iter().enumerate() {
            if t.index != i {
                return Err(bad(format!("task[{i}].index = {}, expected {i}", t.index)));
            }
            if !within(t.object, r.object_low, r.object_high) {
                return Err(bad(format!(
                    "task[{i}].object = {:?} outside the ranges",
                    t.object
                )));
            }
            if !within(t.goal, r.goal_low, r.goal_high) {
                return Err(bad(format!(
                    "task[{i}].goal = {:?} outside the ranges",
                    t.goal
                )));
            }
            let xy = ((t.object[0] - t.goal[0]).powi(2) + (t.object[1] - t.goal[1]).powi(2)).sqrt();
            if xy < r.min_xy_distance - RANGE_SLACK {
                return Err(bad(format!(
                    "task[{i}]: object-goal xy distance {xy:.4} < {}",
                    r.min_xy_distance
                )));
            }
            objects.push(t.object);
            // push-v2 replaces the sampled goal z by the puck's rest height.
            let goal = match kind {
                Ml1Kind::Push => [t.goal[0], t.goal[1], model.params().puck.position[2]],
                Ml1Kind::Reach | Ml1Kind::PickPlace => t.goal,
            };
            goals.push(goal);
        }
        let id = kind.id();
        let test = file
            .split
            .get(id)
            .ok_or_else(|| bad(format!("[split] has no test list for {id}")))?;
        if let Some(&i) = test.iter().find(|&&i| i >= goals.len()) {
            return Err(bad(format!(
                "split.{id} names task {i}, there are {}",
                goals.len()
            )));
        }
        let max_path_length = *file
            .episode
            .max_path_length
            .get(id)
            .ok_or_else(|| bad(format!("[episode.max_path_length] has no entry for {id}")))?;
        let paper = file
            .paper
            .get(id)
            .ok_or_else(|| bad(format!("[paper.{id}] is missing")))?
            .checked(ML1_TASKS.0, &format!("paper.{id}"))?;
        let tasks = goals
            .iter()
            .enumerate()
            .map(|(i, g)| Task {
                index: i,
                param: g.to_vec(),
                split: if test.contains(&i) {
                    Split::Test
                } else {
                    Split::Train
                },
                episode_len: max_path_length + 1,
            })
            .collect();
        let spec = ProblemSpec {
            id: kind.id().into(),
            name: kind.name().into(),
            obs_dim: OBS_DIM,
            obs_bounds: observation_bounds(),
            act_dim: ACT_DIM,
            task_dim: 3,
            episode_len: max_path_length + 1,
            episode_end: EpisodeEnd::Success,
            tasks,
            reward_variants: vec![RewardVariant::Dense, RewardVariant::Delayed],
            rtg_scale: file.episode.rtg_scale,
            has_success: true,
            paper,
            physics_revision: physics_revision(
                kind.id(),
                SIM_REVISION,
                SAWYER_URDF.1,
                &(scene, max_path_length),
            ),
            cameras: checked_cameras(ML1_TASKS.0, file.camera)?,
        };
        Ok(Self {
            kind,
            spec,
            model,
            objects,
            goals,
        })
    }

    /// The problem's kind.
    pub fn kind(&self) -> Ml1Kind {
        self.kind
    }

    /// The Sawyer model shared by every environment of the problem.
    pub fn model(&self) -> &SawyerModel {
        &self.model
    }

    /// The un-wrapped environment (no time limit) of `task`.
    pub fn task_env(&self, task: usize) -> Result<Ml1Env, ProblemError> {
        self.spec.task(task)?;
        Ok(Ml1Env::new(
            self.kind,
            Arc::clone(&self.model),
            Vector::from_array(self.objects[task]),
            Vector::from_array(self.goals[task]),
        ))
    }
}

impl Problem for Ml1 {
    fn spec(&self) -> &ProblemSpec {
        &self.spec
    }

    fn make_env(&self, task: usize, options: EnvOptions) -> Result<Box<dyn Env>, ProblemError> {
        self.spec.wrap(options, task, self.task_env(task)?)
    }
}

/// One observation frame: the hand position, the gripper opening, then the meta-task's object
/// point and quaternion (in the order its `_get_quat_objects` gives).
pub(crate) fn frame(scene: &SawyerScene, point: Vector, quat: [f32; 4]) -> [f32; FRAME] {
    let mut f = [0.0; FRAME];
    f[..3].copy_from_slice(&scene.hand_position().to_array());
    f[3] = scene.gripper_opening();
    f[4..7].copy_from_slice(&point.to_array());
    f[7..11].copy_from_slice(&quat);
    f
}

/// Meta-World's 39-d observation: this step's frame, the previous step's, and the goal slot
/// (zeros: the ML benchmarks hide the goal); `previous` becomes `current`.
pub(crate) fn observation(current: [f32; FRAME], previous: &mut [f32; FRAME]) -> Vec<f32> {
    let mut obs = Vec::with_capacity(OBS_DIM);
    obs.extend_from_slice(&current);
    obs.extend_from_slice(previous);
    obs.extend_from_slice(&[0.0; 3]);
    *previous = current;
    obs
}

/// What the Meta-World environments (ML1's and ML10's) share: a Sawyer scene moved by the
/// mocap and the gripper, the observation, and the v2 reward of the state a step reaches.
pub(crate) trait SawyerTask {
    /// The running scene, if reset.
    fn running(&mut self) -> Option<&mut SawyerScene>;
    /// The observation of the current state (the previous frame advances).
    fn observe(&mut self) -> Vec<f32>;
    /// The reward and success of the current state after `action`.
    fn evaluate(&self, action: &[f32]) -> Outcome;
}

/// Meta-World's `step`: the mocap moves by `action[..3]`, the gripper tracks `action[3]`, then
/// the observation and the reward; a physics fault scores nothing and is reported.
pub(crate) fn sawyer_step(env: &mut impl SawyerTask, action: &[f32]) -> Result<Step, EnvError> {
    validate_action(action, ACT_DIM)?;
    let scene = env.running().ok_or(EnvError::NotRunning)?;
    scene.move_mocap([action[0], action[1], action[2]]);
    let fault = scene.step(action[3]).err();
    let obs = env.observe();
    let outcome = match fault {
        Some(_) => Outcome {
            reward: 0.0,
            success: false,
        },
        None => env.evaluate(action),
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

/// The arm angles and finger slides (MuJoCo's qpos order).
pub(crate) fn arm_qpos(scene: &SawyerScene) -> Vec<f32> {
    let mut qpos = scene.arm_qpos().to_vec();
    qpos.extend(scene.finger_qpos());
    qpos
}

/// The privileged state of a scene with a free object: arm, fingers, the object's position
/// and quaternion (w, x, y, z); its velocity; the goal.
/// A Sawyer task's look: its scene with the goal marked (Meta-World's goal site, a 2 cm
/// sphere), empty before the first reset.
pub(crate) fn sawyer_look(scene: Option<&SawyerScene>, goal: Vector) -> Scene {
    scene.map_or_else(Scene::default, |s| {
        let g = goal.to_array();
        s.scene()
            .with_marker(g, 0.02)
            .with_caption(format!("goal ({:.2}, {:.2}, {:.2}) m", g[0], g[1], g[2]))
    })
}

pub(crate) fn object_privileged(scene: &SawyerScene, goal: Vector) -> Privileged {
    let mut qpos = arm_qpos(scene);
    let pose = scene.object_pose();
    qpos.extend(pose.translation.to_array());
    let q = pose.rotation;
    qpos.extend([q.w, q.x, q.y, q.z]);
    Privileged {
        qpos,
        qvel: scene.object_velocity().to_array().to_vec(),
        goal: goal.to_array().to_vec(),
    }
}

/// An ML1 environment for one task.
pub struct Ml1Env {
    kind: Ml1Kind,
    model: Arc<SawyerModel>,
    obj_init: Vector,
    target: Vector,
    scene: Option<SawyerScene>,
    /// The tool centre at reset (`init_tcp`), the one state the rewards remember.
    tcp_init: Option<Vector>,
    frame: [f32; FRAME],
}

/// The reward and the success test of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The v2 reward.
    pub reward: f32,
    /// The success test.
    pub success: bool,
}

impl Ml1Env {
    /// The environment of `kind` on `model`, the puck reset to `object`, the goal `target`
    /// (ML10 builds its reach, push and pick-place tasks with it).
    pub fn new(kind: Ml1Kind, model: Arc<SawyerModel>, object: Vector, target: Vector) -> Self {
        Self {
            kind,
            model,
            obj_init: object,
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

    /// The hidden goal.
    pub fn target(&self) -> Vector {
        self.target
    }

    /// Where the reset places the object (the task's object position).
    pub fn object_init(&self) -> Vector {
        self.obj_init
    }

    fn left_right_pads(scene: &SawyerScene) -> [Vector; 2] {
        let [right, left] = scene.pad_positions();
        [left, right]
    }

    fn current_frame(scene: &SawyerScene) -> [f32; FRAME] {
        let puck = scene.object_pose();
        let q = puck.rotation;
        frame(scene, puck.translation, [q.x, q.y, q.z, q.w])
    }
}

impl SawyerTask for Ml1Env {
    fn running(&mut self) -> Option<&mut SawyerScene> {
        self.scene.as_mut()
    }

    fn observe(&mut self) -> Vec<f32> {
        observation(Self::current_frame(self.sawyer()), &mut self.frame)
    }

    /// The v2 reward and success of the state the scene is in after action `action`.
    fn evaluate(&self, action: &[f32]) -> Outcome {
        let scene = self.sawyer();
        let tcp_init = self.tcp_init.expect("reset before evaluating");
        // Meta-World's `init_left_pad` / `init_right_pad` are views of MuJoCo's live body
        // positions, so its pick-place reward reads the current pads as the "initial" ones
        // (measured by the cross-check, docs/xcheck.md); mpdt passes them the same way.
        let pads = Self::left_right_pads(scene);
        self.kind.evaluate(&RewardInput {
            caging: CagingInput {
                grip: action[3],
                obj: scene.object_pose().translation,
                obj_init: self.obj_init,
                tcp: scene.tcp_center(),
                tcp_init,
                pads,
                pads_init: pads,
            },
            opening: scene.gripper_opening(),
            target: self.target,
            hand_init: Vector::from_array(self.model.params().mocap.hand_init),
        })
    }
}

impl Env for Ml1Env {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn act_dim(&self) -> usize {
        ACT_DIM
    }

    /// Meta-World tasks have no reset noise: every episode of a task starts from the same
    /// state and `seed` changes nothing.
    fn reset(&mut self, _seed: u64) -> Vec<f32> {
        let scene = self.model.build(self.obj_init.to_array());
        self.tcp_init = Some(scene.tcp_center());
        self.frame = Self::current_frame(&scene);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_solver_table_must_name_an_ml1_problem() {
        let mut params = SceneParams::load().unwrap();
        check_solver_keys(&params).unwrap();
        let reach = params.solver["ml1-reach"];
        params.solver.insert("ml1-reech".into(), reach);
        let message = check_solver_keys(&params).unwrap_err().to_string();
        assert!(
            message.contains("scene.toml") && message.contains("[solver.ml1-reech]"),
            "{message}"
        );
    }
}
