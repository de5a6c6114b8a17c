//! A new task family in one file plus its task file: Cheetah-Direction, the half-cheetah
//! rewarded for its velocity along a signed direction weight d ∈ [−1, 1] (MAML's
//! HalfCheetahDir, whose d is ±1), registered at run time and studied by the same library
//! functions as the built-in problems (`docs/extending.md`):
//!
//! ```text
//! cargo run --release --example cheetah_dir -- runs/cheetah-dir-quick quick
//! ```
//!
//! The family reuses the locomotion building blocks of `physics_envs` (the MJCF half-cheetah,
//! its reset, frame skip and control cost); what is its own is the task list
//! (`examples/cheetah_dir/tasks.toml`), the reward and the caption. Its `[paper]` table says
//! `data = "sac"`, so the study trains SAC learners on it for its data, then the five
//! methods, and writes the report (without paper rows: the paper has no such problem).

use mpdt::study::{Study, StudyOptions};
use physics_envs::assets::{HALF_CHEETAH, parse_toml};
use physics_envs::env::validate_action;
use physics_envs::robots::articulated::PhysicsParams;
use physics_envs::tasks::locomotion::{
    EpisodeParams, Layout, Locomotion, LocomotionProblem, TaskEntry, locomotion_step,
};
use physics_envs::{
    Camera, Env, EnvError, EnvOptions, PaperDefaults, Privileged, Problem, ProblemEntry,
    ProblemError, ProblemSpec, Scene, Split, Step,
};
use serde::Deserialize;

/// The family's id.
const ID: &str = "cheetah-dir";

/// The task file, embedded as the built-in problems embed theirs.
const TASKS: (&str, &str) = (
    "examples/cheetah_dir/tasks.toml",
    include_str!("cheetah_dir/tasks.toml"),
);

/// Cheetah-Velocity's observation and robot: joint angles, velocities and the torso position.
const LAYOUT: Layout = Layout {
    id: ID,
    name: "Cheetah-Direction",
    obs_dim: 20,
    act_dim: 6,
    nq: 9,
    nv: 9,
};

/// Raise when a change of this file changes what a step computes: datasets of the old
/// simulation are then refused by name.
const SIM_REVISION: u32 = 1;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    index: usize,
    direction: f32,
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

/// The problem: the robot and its direction weights.
struct CheetahDir {
    base: LocomotionProblem,
}

impl CheetahDir {
    fn load() -> Result<Self, ProblemError> {
        let file: TaskFile = parse_toml(TASKS)?;
        let base = LocomotionProblem::load(
            HALF_CHEETAH,
            &LAYOUT,
            SIM_REVISION,
            &(),
            TASKS.0,
            file.paper,
            file.camera,
            file.episode,
            file.physics,
            file.task.into_iter().map(|e| TaskEntry {
                index: e.index,
                param: e.direction,
                split: e.split,
            }),
        )?;
        Ok(Self { base })
    }
}

impl Problem for CheetahDir {
    fn spec(&self) -> &ProblemSpec {
        self.base.spec()
    }

    fn make_env(&self, task: usize, options: EnvOptions) -> Result<Box<dyn Env>, ProblemError> {
        let (body, direction) = self.base.body_for(task)?;
        self.base
            .wrapped(options, task, CheetahDirEnv { body, direction })
    }
}

/// The half-cheetah with a fixed direction weight d.
struct CheetahDirEnv {
    body: Locomotion,
    direction: f32,
}

impl CheetahDirEnv {
    fn obs(&self) -> Vec<f32> {
        let sim = self.body.sim();
        let mut obs = sim.qpos()[1..].to_vec();
        obs.extend(sim.qvel());
        obs.extend(sim.root_position().to_array());
        obs
    }
}

impl Env for CheetahDirEnv {
    fn obs_dim(&self) -> usize {
        LAYOUT.obs_dim
    }

    fn act_dim(&self) -> usize {
        LAYOUT.act_dim
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.body.reset(seed);
        self.obs()
    }

    /// d·v_x − 0.05·Σa², v_x the torso's displacement over the step divided by its duration
    /// (maml_rl `half_cheetah_env_rand_direc.py`): a negative d rewards running backward.
    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        validate_action(action, LAYOUT.act_dim)?;
        let x_before = self.body.sim().root_position().x;
        let fault = self.body.advance(action).err();
        let velocity = (self.body.sim().root_position().x - x_before) / self.body.dt();
        let reward = self.direction * velocity - self.body.ctrl_cost(action);
        Ok(locomotion_step(self.obs(), reward, false, fault))
    }

    fn privileged(&self) -> Privileged {
        self.body.privileged(vec![self.direction])
    }

    fn scene(&self) -> Scene {
        let sim = self.body.sim();
        sim.scene().with_caption(format!(
            "direction {:+.2}, v_x {:+.2} m/s",
            self.direction,
            sim.qvel()[0]
        ))
    }
}

/// The one registry line: from here on `physics_envs::problem("cheetah-dir")` finds it.
fn register() -> Result<(), ProblemError> {
    physics_envs::register_problem(ProblemEntry {
        id: ID,
        load: || Ok(Box::new(CheetahDir::load()?)),
    })
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = args
        .next()
        .unwrap_or_else(|| "runs/cheetah-dir-quick".into());
    let preset = args.next().unwrap_or_else(|| "quick".into());
    register()?;
    let options = StudyOptions {
        preset,
        ..StudyOptions::new(ID, &out)
    };
    Study::new(options)?.run_all()?;
    println!("report: {out}/report.md");
    Ok(())
}

#[cfg(test)]
mod tests {
    use eval::{Method, StudyResults};

    use super::*;

    /// The family passes through the whole study on the smoke budget: SAC data, two methods
    /// trained, evaluated zero-shot on the held-out velocities, the report written.
    #[test]
    fn cheetah_dir_study_runs_through_the_library() {
        register().unwrap();
        let spec = physics_envs::problem(ID).unwrap().spec().clone();
        assert_eq!(spec.tasks.len(), 10);
        let test: Vec<f32> = spec
            .tasks
            .iter()
            .filter(|t| t.split == Split::Test)
            .map(|t| t.param[0])
            .collect();
        assert_eq!(test, [-0.75, 0.75]);

        let out = tempfile::tempdir().unwrap();
        let options =
            StudyOptions::smoke(ID, out.path(), vec![Method::TaskLearnedDt, Method::TaskDt]);
        Study::new(options).unwrap().run_all().unwrap();
        let results = StudyResults::load(&out.path().join("results.json")).unwrap();
        let problem = &results.problems[0];
        assert_eq!(problem.id, ID);
        let report = std::fs::read_to_string(out.path().join("report.md")).unwrap();
        assert!(report.contains("Cheetah-Direction"), "{report}");
    }

    /// A backward direction rewards running backward: the same backward push earns a
    /// positive reward on task 0 (d = −1) and exactly its negative on the last (d = +1).
    #[test]
    fn backward_direction_rewards_backward_motion() {
        let problem = CheetahDir::load().unwrap();
        let returns: Vec<f32> = [0, 9]
            .into_iter()
            .map(|task| {
                let (mut body, direction) = problem.base.body_for(task).unwrap();
                let nv = problem.base.model().nv();
                let mut qvel = vec![0.0; nv];
                qvel[0] = -1.5;
                body.set_state(&problem.base.model().qpos0(), &qvel);
                let mut env = CheetahDirEnv { body, direction };
                env.step(&[0.0; 6]).unwrap().reward
            })
            .collect();
        assert!(returns[0] > 0.5, "{returns:?}");
        assert_eq!(returns[1], -returns[0]);
    }
}
