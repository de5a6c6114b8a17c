//! Meta-World ML10 as the minimalist-prompt paper uses it: the ten training meta-tasks of ML10,
//! 50 frozen tasks each (task index = 50·m + k), 5 of each held out, the 3-d goal `_target_pos`
//! as the task parameter and no meta-task id: the skill has to be read off the observation.
//!
//! | | |
//! |---|---|
//! | meta-tasks | reach, push, pick-place (the ML1 scenes on ML10's task draws), door-open, drawer-close, button-press-topdown (the true top-down class, as the author's copy has it), peg-insert-side, window-open, sweep, basketball |
//! | observation, action | as ML1 (39 and 4); the object slot holds each scene's object point (see [`crate::tasks::ml10_fixture`]) |
//! | task parameter c | per meta-task from the task's draw ([`MetaTask::target`]) |
//! | episode | ends at the first success, else after `max_path_length + 1` steps (pick-place 101, the others 501) |
//!
//! Source: Meta-World v2 `metaworld/__init__.py` (`ML10`, `_make_tasks`), `env_dict.py`
//! (`ML10_V2`), the v2 env files; the split and the success termination from the author's
//! repository (mengsong16/prompt_dt). Tables in `assets/ml10/tasks.toml`.

use std::sync::Arc;

use rapier3d::prelude::Vector;
use serde::Deserialize;

use crate::assets::{ML1_TASKS, ML10_TASKS, SAWYER_SCENE, SAWYER_URDF, parse_toml};
use crate::paper_defaults::PaperDefaults;
use crate::revision::physics_revision;
use crate::robots::fixture::{BuiltFixture, SceneParts, load_fixtures};
use crate::robots::sawyer::{ContactSpring, SawyerModel, SawyerScene, SceneParams};
use crate::scene::checked_cameras;
use crate::tasks::ml1::{Ml1Env, Ml1Kind, RANGE_SLACK, task_draws};
use crate::tasks::ml10_fixture::{FixtureEnv, FixtureKind};
use crate::tasks::ml10_object::{ObjectEnv, ObjectKind};
use crate::{
    Camera, Env, EnvOptions, EpisodeEnd, Problem, ProblemError, ProblemSpec, RewardVariant, Split,
    Task,
};

/// Tasks per meta-task.
pub const TASKS_PER_META_TASK: usize = 50;

/// One of ML10's ten training meta-tasks, in `ML10(seed = 1).train_classes` order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetaTask {
    /// reach-v2.
    Reach,
    /// push-v2.
    Push,
    /// pick-place-v2.
    PickPlace,
    /// door-open-v2.
    DoorOpen,
    /// drawer-close-v2.
    DrawerClose,
    /// button-press-topdown-v2.
    ButtonPressTopdown,
    /// peg-insert-side-v2.
    PegInsertSide,
    /// window-open-v2.
    WindowOpen,
    /// sweep-v2.
    Sweep,
    /// basketball-v2.
    Basketball,
}

impl MetaTask {
    /// The ten, in table order.
    pub const ALL: [MetaTask; 10] = [
        MetaTask::Reach,
        MetaTask::Push,
        MetaTask::PickPlace,
        MetaTask::DoorOpen,
        MetaTask::DrawerClose,
        MetaTask::ButtonPressTopdown,
        MetaTask::PegInsertSide,
        MetaTask::WindowOpen,
        MetaTask::Sweep,
        MetaTask::Basketball,
    ];

    /// The meta-task of ML10 task `index` (index = 50·m + k), if there is such a task.
    pub fn of_task(index: usize) -> Option<MetaTask> {
        MetaTask::ALL.get(index / TASKS_PER_META_TASK).copied()
    }

    /// The id in `assets/ml10/tasks.toml` (Meta-World's name without `-v2`).
    pub fn id(self) -> &'static str {
        match self {
            MetaTask::Reach => "reach",
            MetaTask::Push => "push",
            MetaTask::PickPlace => "pick-place",
            MetaTask::DoorOpen => "door-open",
            MetaTask::DrawerClose => "drawer-close",
            MetaTask::ButtonPressTopdown => "button-press-topdown",
            MetaTask::PegInsertSide => "peg-insert-side",
            MetaTask::WindowOpen => "window-open",
            MetaTask::Sweep => "sweep",
            MetaTask::Basketball => "basketball",
        }
    }

    /// The key of its `[solver.<id>]` table in `assets/sawyer/scene.toml`, if it has one.
    pub fn solver_id(self) -> String {
        format!("ml10-{}", self.id())
    }

    /// How the scene is built: on the ML1 puck scene, or on a fixture.
    pub fn scene(self) -> MetaTaskScene {
        match self {
            MetaTask::Reach => MetaTaskScene::Puck(Ml1Kind::Reach),
            MetaTask::Push => MetaTaskScene::Puck(Ml1Kind::Push),
            MetaTask::PickPlace => MetaTaskScene::Puck(Ml1Kind::PickPlace),
            MetaTask::DrawerClose => MetaTaskScene::Fixture(FixtureKind::DrawerClose),
            MetaTask::WindowOpen => MetaTaskScene::Fixture(FixtureKind::WindowOpen),
            MetaTask::ButtonPressTopdown => MetaTaskScene::Fixture(FixtureKind::ButtonPressTopdown),
            MetaTask::DoorOpen => MetaTaskScene::Fixture(FixtureKind::DoorOpen),
            MetaTask::Sweep => MetaTaskScene::Object(ObjectKind::Sweep),
            MetaTask::Basketball => MetaTaskScene::Object(ObjectKind::Basketball),
            MetaTask::PegInsertSide => MetaTaskScene::Object(ObjectKind::PegInsertSide),
        }
    }

    /// The task parameter c = Meta-World's `_target_pos` from the task's draw `v` (each class's
    /// `reset_model`).
    pub fn target(self, v: &[f32]) -> [f32; 3] {
        let add = |o: [f32; 3]| [v[0] + o[0], v[1] + o[1], v[2] + o[2]];
        match self {
            MetaTask::Reach | MetaTask::PickPlace => [v[3], v[4], v[5]],
            // push-v2: the goal at the puck's initial height (`obj_init_pos[2]`, 0.02).
            MetaTask::Push => [v[3], v[4], v[2]],
            MetaTask::DoorOpen => add([-0.3, -0.45, 0.0]),
            MetaTask::DrawerClose => add([0.0, -0.16, 0.09]),
            // The `hole` site, 0.1 above the box origin once the box is turned upright.
            MetaTask::ButtonPressTopdown => add([0.0, 0.0, 0.1]),
            MetaTask::PegInsertSide => [v[3] + 0.03, v[4], v[5] + 0.13],
            MetaTask::WindowOpen => add([0.2, 0.0, 0.0]),
            MetaTask::Sweep => [0.5, v[1], 0.01],
            MetaTask::Basketball => [v[3], v[4] - 0.083, v[5] + 0.25],
        }
    }
}

/// What a meta-task's scene is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetaTaskScene {
    /// The ML1 scene with the puck (reach, push, pick-place).
    Puck(Ml1Kind),
    /// A scene with an articulated fixture.
    Fixture(FixtureKind),
    /// A scene with a free object (and a static fixture where the meta-task has one).
    Object(ObjectKind),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MetaTaskEntry {
    id: String,
    class: String,
    hand_init: [f32; 3],
    max_path_length: usize,
    test: Vec<usize>,
    low: Vec<f32>,
    high: Vec<f32>,
    min_xy_distance: Option<f32>,
    /// The spring of contacts with fixed bodies, where the meta-task needs its own.
    static_contact: Option<ContactSpring>,
    tasks: Vec<Vec<f32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EpisodeSection {
    rtg_scale: f32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFile {
    paper: PaperDefaults,
    episode: EpisodeSection,
    camera: Vec<Camera>,
    meta_task: Vec<MetaTaskEntry>,
}

/// One meta-task as loaded: its draws, split and scene settings.
#[derive(Debug, Clone)]
pub struct MetaTaskTable {
    /// Which meta-task.
    pub kind: MetaTask,
    /// Meta-World's class name.
    pub class: String,
    /// Where the hand reset puts the hand.
    pub hand_init: [f32; 3],
    /// Meta-World's `max_path_length`.
    pub max_path_length: usize,
    /// The meta-task's own spring of contacts with fixed bodies.
    pub static_contact: Option<ContactSpring>,
    /// Held-out task positions within the meta-task.
    pub test: Vec<usize>,
    /// The 50 draws (`_last_rand_vec`).
    pub draws: Vec<Vec<f32>>,
}

fn check_entry(kind: MetaTask, e: &MetaTaskEntry) -> Result<(), String> {
    if e.id != kind.id() {
        return Err(format!(
            "expected meta-task '{}', found '{}'",
            kind.id(),
            e.id
        ));
    }
    if e.tasks.len() != TASKS_PER_META_TASK {
        return Err(format!(
            "{} tasks, expected {TASKS_PER_META_TASK}",
            e.tasks.len()
        ));
    }
    if e.low.len() != e.high.len() || ![3, 6].contains(&e.low.len()) {
        return Err("low and high must both have 3 or 6 entries".into());
    }
    for (i, v) in e.tasks.iter().enumerate() {
        if v.len() != e.low.len() {
            return Err(format!(
                "task {i} has {} numbers, expected {}",
                v.len(),
                e.low.len()
            ));
        }
        if (0..v.len()).any(|k| v[k] < e.low[k] - RANGE_SLACK || v[k] > e.high[k] + RANGE_SLACK) {
            return Err(format!("task {i} = {v:?} lies outside low/high"));
        }
        if let Some(d) = e.min_xy_distance {
            let xy = ((v[0] - v[3]).powi(2) + (v[1] - v[4]).powi(2)).sqrt();
            if xy < d - RANGE_SLACK {
                return Err(format!(
                    "task {i}: xy distance {xy:.4} < min_xy_distance {d}"
                ));
            }
        }
    }
    let mut test = e.test.clone();
    test.sort_unstable();
    test.dedup();
    if test.len() != e.test.len() || test.iter().any(|&i| i >= TASKS_PER_META_TASK) {
        return Err(format!(
            "test = {:?} must be distinct indices below 50",
            e.test
        ));
    }
    Ok(())
}

/// Reads and checks `assets/ml10/tasks.toml`, including that its reach draws are ML1's.
fn load_tables() -> Result<(TaskFile, Vec<MetaTaskTable>), ProblemError> {
    let file: TaskFile = parse_toml(ML10_TASKS)?;
    let bad = |message: String| ProblemError::Asset {
        file: ML10_TASKS.0.to_string(),
        message,
    };
    if file.meta_task.len() != MetaTask::ALL.len() {
        return Err(bad(format!(
            "{} [[meta_task]] entries, expected {}",
            file.meta_task.len(),
            MetaTask::ALL.len()
        )));
    }
    let mut tables = Vec::new();
    for (m, (kind, e)) in MetaTask::ALL.iter().zip(&file.meta_task).enumerate() {
        check_entry(*kind, e).map_err(|msg| bad(format!("meta_task[{m}] ({}): {msg}", e.id)))?;
        tables.push(MetaTaskTable {
            kind: *kind,
            class: e.class.clone(),
            hand_init: e.hand_init,
            max_path_length: e.max_path_length,
            static_contact: e.static_contact,
            test: e.test.clone(),
            draws: e.tasks.clone(),
        });
    }
    for (i, (row, v)) in task_draws()?.iter().zip(&tables[0].draws).enumerate() {
        if row.iter().zip(v).any(|(a, b)| (a - b).abs() > RANGE_SLACK) {
            return Err(bad(format!(
                "reach task {i} = {v:?} differs from {}'s task {i}: both are ML1(reach-v2, seed = 1)'s stream",
                ML1_TASKS.0
            )));
        }
    }
    Ok((file, tables))
}

/// Simulator-code revision of ML10 ([`crate::revision`]).
pub const SIM_REVISION: u32 = 1;

/// The ML10 problem.
pub struct Ml10 {
    spec: ProblemSpec,
    tables: Vec<MetaTaskTable>,
    parts: SceneParts,
    /// One Sawyer model per (hand_init, solver) a meta-task needs, by meta-task position.
    models: Vec<Arc<SawyerModel>>,
}

impl Ml10 {
    /// Loads the task tables, the fixtures and one Sawyer model per hand start.
    pub fn load() -> Result<Self, ProblemError> {
        let (file, tables) = load_tables()?;
        let parts = load_fixtures()?;
        let base = SceneParams::load()?;
        crate::tasks::ml1::check_solver_keys(&base)?;
        let mut models: Vec<Arc<SawyerModel>> = Vec::new();
        let mut settings = Vec::new();
        for t in &tables {
            let mut params = base.clone().for_problem(&t.kind.solver_id());
            params.mocap.hand_init = t.hand_init;
            let shared = tables
                .iter()
                .zip(&models)
                .find(|(o, m)| *m.params() == params && o.static_contact == t.static_contact)
                .map(|(_, m)| Arc::clone(m));
            let model = match (shared, t.static_contact) {
                (Some(m), _) => m,
                (None, None) => Arc::new(SawyerModel::with_params(params.clone())?),
                (None, Some(spring)) => {
                    Arc::new(SawyerModel::with_static_contact(params.clone(), spring)?)
                }
            };
            settings.push((params, t.max_path_length, t.static_contact));
            models.push(model);
        }
        let mut tasks = Vec::new();
        for (m, t) in tables.iter().enumerate() {
            for (k, v) in t.draws.iter().enumerate() {
                tasks.push(Task {
                    index: m * TASKS_PER_META_TASK + k,
                    param: t.kind.target(v).to_vec(),
                    split: if t.test.contains(&k) {
                        Split::Test
                    } else {
                        Split::Train
                    },
                    episode_len: t.max_path_length + 1,
                });
            }
        }
        let longest = tables.iter().map(|t| t.max_path_length).max().unwrap_or(0);
        let spec = ProblemSpec {
            id: "ml10".into(),
            name: "ML10".into(),
            obs_dim: crate::tasks::ml1::OBS_DIM,
            obs_bounds: crate::tasks::ml1::observation_bounds(),
            act_dim: crate::tasks::ml1::ACT_DIM,
            task_dim: 3,
            episode_len: longest + 1,
            episode_end: EpisodeEnd::Success,
            tasks,
            reward_variants: vec![RewardVariant::Dense, RewardVariant::Delayed],
            rtg_scale: file.episode.rtg_scale,
            has_success: true,
            paper: file.paper.checked(ML10_TASKS.0, "paper")?,
            physics_revision: physics_revision(
                "ml10",
                SIM_REVISION,
                SAWYER_URDF.1,
                &(SAWYER_SCENE.1, &settings, &parts),
            ),
            cameras: checked_cameras(ML10_TASKS.0, file.camera)?,
        };
        Ok(Self {
            spec,
            tables,
            parts,
            models,
        })
    }

    /// The meta-tasks' tables, in order.
    pub fn tables(&self) -> &[MetaTaskTable] {
        &self.tables
    }

    /// The meta-task and position within it of task `index`.
    pub fn locate(&self, index: usize) -> Result<(MetaTask, usize), ProblemError> {
        self.spec.task(index)?;
        let kind = MetaTask::of_task(index).expect("a task of the spec has a meta-task");
        Ok((kind, index % TASKS_PER_META_TASK))
    }

    /// The un-wrapped environment (no time limit) of task `index`.
    pub fn task_env(&self, index: usize) -> Result<Box<dyn crate::Env>, ProblemError> {
        Ok(match self.env_of(index)? {
            TaskEnv::Puck(e) => Box::new(e),
            TaskEnv::Fixture(e) => Box::new(e),
            TaskEnv::Object(e) => Box::new(e),
        })
    }

    /// Task `index`'s fixture as its reset leaves it (None for a scene without one): what the
    /// cross-check compares with Meta-World's compiled model.
    pub fn fixture_at_reset(&self, index: usize) -> Result<Option<FixtureAtReset>, ProblemError> {
        let at_reset = |scene: &SawyerScene| {
            scene.built_fixture().map(|f| FixtureAtReset {
                fixture: f.clone(),
                q: f.spec().link.as_ref().map(|_| scene.fixture_q()),
            })
        };
        Ok(match self.env_of(index)? {
            TaskEnv::Puck(_) => None,
            TaskEnv::Fixture(mut e) => {
                e.reset(0);
                at_reset(e.sawyer())
            }
            TaskEnv::Object(mut e) => {
                e.reset(0);
                at_reset(e.sawyer())
            }
        })
    }

    /// Task `index`'s environment, of the kind its meta-task's scene needs.
    fn env_of(&self, index: usize) -> Result<TaskEnv, ProblemError> {
        let (kind, k) = self.locate(index)?;
        let m = index / TASKS_PER_META_TASK;
        let table = &self.tables[m];
        let v = &table.draws[k];
        let model = Arc::clone(&self.models[m]);
        let target = Vector::from_array(kind.target(v));
        Ok(match kind.scene() {
            MetaTaskScene::Puck(ml1) => TaskEnv::Puck(Ml1Env::new(
                ml1,
                model,
                Vector::new(v[0], v[1], v[2]),
                target,
            )),
            MetaTaskScene::Fixture(f) => TaskEnv::Fixture(FixtureEnv::new(
                f,
                model,
                self.part(&self.parts.fixture, "fixture", f.fixture(), kind)?,
                [v[0], v[1], v[2]],
                target,
            )),
            MetaTaskScene::Object(o) => {
                let fixture = o
                    .fixture()
                    .map(|name| self.part(&self.parts.fixture, "fixture", name, kind))
                    .transpose()?;
                TaskEnv::Object(ObjectEnv::new(
                    o,
                    model,
                    self.part(&self.parts.object, "object", o.object(), kind)?,
                    fixture,
                    v.clone(),
                    target,
                ))
            }
        })
    }
}

/// One ML10 task's environment.
enum TaskEnv {
    Puck(Ml1Env),
    Fixture(FixtureEnv),
    Object(ObjectEnv),
}

/// A fixture where a task's reset puts it.
#[derive(Debug, Clone)]
pub struct FixtureAtReset {
    /// The fixture: its description, anchor and joint kinematics.
    pub fixture: BuiltFixture,
    /// The joint coordinate the reset left, if it has a link.
    pub q: Option<f32>,
}

impl Ml10 {
    /// The `[section.name]` entry of the fixtures file that meta-task `kind` needs.
    fn part<T: Clone>(
        &self,
        table: &std::collections::BTreeMap<String, T>,
        section: &str,
        name: &str,
        kind: MetaTask,
    ) -> Result<T, ProblemError> {
        table.get(name).cloned().ok_or_else(|| ProblemError::Asset {
            file: crate::assets::ML10_FIXTURES.0.to_string(),
            message: format!("no [{section}.{name}], which {} needs", kind.id()),
        })
    }
}

impl Problem for Ml10 {
    fn spec(&self) -> &ProblemSpec {
        &self.spec
    }

    fn make_env(
        &self,
        task: usize,
        options: EnvOptions,
    ) -> Result<Box<dyn crate::Env>, ProblemError> {
        self.spec.wrap(options, task, self.task_env(task)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_give_the_paper_s_450_and_50_tasks_and_its_example_parameter() {
        let p = Ml10::load().unwrap();
        let s = p.spec();
        assert_eq!(s.tasks.len(), 500);
        assert_eq!(s.tasks_in(Split::Test).count(), 50);
        // The paper's example c [-0.30, 0.53, 0.13] is peg-insert-side task 0.
        let peg = &s.tasks[6 * TASKS_PER_META_TASK].param;
        assert!(
            (peg[0] + 0.304).abs() < 1e-3 && (peg[1] - 0.5333).abs() < 1e-3,
            "{peg:?}"
        );
        assert!((peg[2] - 0.1292).abs() < 1e-3, "{peg:?}");
        // push's goal sits at the puck height; the drawer's c at y 0.74, z 0.09.
        assert_eq!(s.tasks[TASKS_PER_META_TASK].param[2], 0.02);
        let drawer = &s.tasks[4 * TASKS_PER_META_TASK].param;
        assert!((drawer[1] - 0.74).abs() < 1e-6 && (drawer[2] - 0.09).abs() < 1e-6);
        assert_eq!(p.locate(7).unwrap(), (MetaTask::Reach, 7));
        assert_eq!(p.locate(499).unwrap(), (MetaTask::Basketball, 49));
        assert_eq!(s.tasks[7].split, Split::Test);
    }

    #[test]
    fn a_bad_table_entry_is_named() {
        let (file, _) = load_tables().unwrap();
        let mut e = file.meta_task.into_iter().nth(4).unwrap();
        e.tasks[3][1] = 0.95;
        let msg = check_entry(MetaTask::DrawerClose, &e).unwrap_err();
        assert!(msg.contains("task 3") && msg.contains("outside"), "{msg}");
        e.tasks[3][1] = 0.9;
        e.test = vec![1, 1, 2, 3, 4];
        assert!(check_entry(MetaTask::DrawerClose, &e).is_err());
        assert!(
            check_entry(MetaTask::WindowOpen, &e)
                .unwrap_err()
                .contains("expected meta-task")
        );
    }
}
