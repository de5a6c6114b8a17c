//! Paper-size locomotion datasets: rollouts of the SAC learners' policy snapshots.
//!
//! The paper's Cheetah-Velocity and Ant-Direction datasets hold 999 and 1000 episodes per task
//! and quality (appendix table "Number of trajectories per task"). The reference cut them from
//! MACAW's per-task SAC replay buffers (eric-mitchell/macaw), split in thirds at episode ends:
//! random the first 1000 episodes, medium 1000 around the middle, expert the last 1000
//! (`gen_macaw.py` in mengsong16/prompt_dt). A stream of 3000 episodes per task is 600 000
//! learner steps per task, about 25 times what mpdt's goal-conditioned learners need to pass
//! the expert criteria, and far beyond a 3-hour budget at one update per step.
//!
//! So the datasets follow D4RL's convention instead (Fu et al. 2020, §5): fixed policies are
//! rolled out with their own stochastic actions. The learners train as for the stream windows
//! ([`crate::sac_stream`]) and save their actor after every round ([`snapshot_path`]); then,
//! per task:
//!
//! - **random**: uniform-random episodes, the distribution of the learners' warm-up, which is
//!   where the stream window puts the random data;
//! - **medium**: the snapshot taken at the middle episode of the task's medium stream window
//!   (the `episodes + prompt_episodes` window whose mean return is closest to half-way between
//!   the first and last windows, [`crate::sac_stream::quality_slice`]);
//! - **expert**: the snapshot after the learner's last round, its final policy.
//!
//! Each episode samples π(·|s) with its own seed, as the learner explored; the prompt set is
//! further episodes of the same policy, so it never overlaps the main data. R_random of every
//! quality is the mean return of `random_episodes` further uniform-random episodes, the same
//! episodes for all three. Episodes are simulated and written by [`crate::generate`]'s engine,
//! so a killed rollout resumes task by task. What differs from the reference, and is measured in
//! the datasets' summaries: one policy per quality instead of 1000 episodes of a learner that
//! keeps changing, so the returns within a quality spread less; and the medium policy is a
//! snapshot of a goal-conditioned learner, not of a per-task one. `ROOT/rollouts.json` records
//! which snapshot played which task.

use std::collections::BTreeMap;
use std::collections::btree_map::Entry;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use indicatif::ProgressBar;
use model::sac::{ActorCache, ActorSnapshot, StateFile};
use physics_envs::{Privileged, Problem, RewardVariant};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::dataset::{sha256_hex, write_atomic};
use crate::generate::{Source, WallClock, generate_from, policy_for};
use crate::policy::Policy;
use crate::sac_stream::{LearnerStream, quality_slice};
use crate::{DataError, Episode, GenConfig, GenReport, Quality};

/// Dataset sizes per task of a rollout generation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RolloutSizes {
    /// Main episodes per task and quality.
    pub episodes: usize,
    /// Prompt-set episodes per task and quality.
    pub prompt_episodes: usize,
    /// Uniform-random episodes per task behind R_random.
    pub random_episodes: usize,
}

impl RolloutSizes {
    /// The paper's sizes for `problem` (its task file's `[paper] trajectories` and
    /// `prompt_trajectories`) with `random_episodes` behind R_random.
    pub fn paper(problem: &str, random_episodes: usize) -> Result<Self, DataError> {
        let paper = physics_envs::problem(problem)?.spec().paper;
        Ok(Self {
            episodes: paper.trajectories,
            prompt_episodes: paper.prompt_trajectories,
            random_episodes,
        })
    }
}

/// Where learner `g`'s actor after round `round` is kept, under `streams`.
pub fn snapshot_path(streams: &Path, g: usize, round: u64) -> PathBuf {
    streams
        .join("actors")
        .join(format!("learner_{g:02}"))
        .join(format!("round_{round:04}.safetensors"))
}

/// `format` of a snapshot file.
const FORMAT: &str = "mpdt-sac-actor";

/// Writes `snapshot` (the actor after `round`) to `path`, atomically.
pub fn save_snapshot(path: &Path, snapshot: &ActorSnapshot, round: u64) -> Result<(), DataError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(DataError::io(dir))?;
    }
    let mut file = StateFile::new(path);
    snapshot.save(&mut file);
    file.put_value("format", FORMAT);
    file.put_value("round", round);
    write_atomic(path, &file.to_bytes()?)
}

/// Reads a snapshot [`save_snapshot`] wrote, and the sha256 of its bytes.
pub fn load_snapshot(path: &Path) -> Result<(ActorSnapshot, String), DataError> {
    let bytes = std::fs::read(path).map_err(|e| {
        DataError::Invalid(format!(
            "{}: {e}; the learners' streams were made without policy snapshots (by an older \
             build?): generate into a new --out",
            path.display()
        ))
    })?;
    let file = StateFile::from_bytes(&bytes, path)?;
    let format: String = file.value("format")?;
    if format != FORMAT {
        return Err(DataError::malformed(
            path,
            format!("format {format}, expected {FORMAT}"),
        ));
    }
    Ok((ActorSnapshot::load(&file)?, sha256_hex(&bytes)))
}

/// A snapshot acting as the learner explored: a fresh sample of π(·|s) per step.
struct SnapshotPolicy {
    snapshot: Arc<ActorSnapshot>,
    /// Appended to the observation (a goal-conditioned learner's task parameter).
    condition: Vec<f32>,
    rng: ChaCha8Rng,
    cache: ActorCache<f32>,
    input: Vec<f32>,
    eps: Vec<f32>,
}

impl Policy for SnapshotPolicy {
    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }

    fn act(&mut self, obs: &[f32], _state: &Privileged) -> Vec<f32> {
        self.input.clear();
        self.input.extend_from_slice(obs);
        self.input.extend_from_slice(&self.condition);
        let rng = &mut self.rng;
        self.eps.clear();
        self.eps
            .extend((0..self.snapshot.act_dim()).map(|_| rng.sample::<f32, _>(StandardNormal)));
        self.snapshot
            .sample(&mut self.cache, &self.input, &self.eps)
            .to_vec()
    }
}

/// Which snapshot rolls out each task's medium and expert data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RolloutPlan {
    /// By task index.
    pub tasks: Vec<TaskPlan>,
}

/// One task's line of the [`RolloutPlan`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskPlan {
    /// The task.
    pub task: usize,
    /// Its learner.
    pub learner: usize,
    /// The medium snapshot's round: the middle of the task's medium stream window.
    pub medium_round: u64,
    /// The expert snapshot's round: the learner's last.
    pub expert_round: u64,
    /// Mean return of the stream's first, medium and last windows (what chose the medium).
    pub window_returns: [f32; 3],
}

impl RolloutPlan {
    /// The plan for `streams` (by task) of learners over `groups`, with stream windows of
    /// `window` episodes.
    pub fn new(
        streams: &[LearnerStream],
        groups: &[Vec<usize>],
        window: usize,
    ) -> Result<Self, DataError> {
        let mut tasks = Vec::with_capacity(streams.len());
        for (g, group) in groups.iter().enumerate() {
            // every round plays one episode of each task; the last task's count is the rounds'
            let last = &streams[*group.last().expect("a learner has tasks")];
            let rounds = (last.episodes.len() + last.faulted) as u64;
            if rounds == 0 {
                return Err(DataError::Invalid(format!(
                    "learner {g} has played no round: no snapshot to roll out"
                )));
            }
            for &t in group {
                let returns: Vec<f32> = streams[t].episodes.iter().map(Episode::ret).collect();
                let [random, medium, expert] = [Quality::Random, Quality::Medium, Quality::Expert]
                    .map(|q| quality_slice(&returns, q, window));
                let medium = medium?;
                let mean = |r: Range<usize>| returns[r].iter().sum::<f32>() / window as f32;
                tasks.push(TaskPlan {
                    task: t,
                    learner: g,
                    medium_round: ((medium.start + window / 2) as u64).min(rounds - 1),
                    expert_round: rounds - 1,
                    window_returns: [mean(random?), mean(medium), mean(expert?)],
                });
            }
        }
        tasks.sort_by_key(|t| t.task);
        Ok(Self { tasks })
    }
}

impl TaskPlan {
    /// The round of `quality`'s snapshot.
    fn round(&self, quality: Quality) -> u64 {
        match quality {
            Quality::Expert => self.expert_round,
            _ => self.medium_round,
        }
    }
}

/// Writes `ROOT/{quality}` for each of `qualities` from rollouts of `plan`'s snapshots (kept
/// under `streams`), `sizes` episodes per task. The snapshots are of goal-conditioned learners,
/// so each task's parameter is appended to its observations. `wall` gives the generation's
/// wall time so far for each manifest.
#[allow(clippy::too_many_arguments)]
pub fn write_rollouts(
    problem: &dyn Problem,
    plan: &RolloutPlan,
    streams: &Path,
    sizes: RolloutSizes,
    seed: u64,
    reward: RewardVariant,
    qualities: &[Quality],
    root: &Path,
    bar: &ProgressBar,
    wall: WallClock<'_>,
) -> Result<Vec<GenReport>, DataError> {
    let json = serde_json::to_vec_pretty(plan).expect("a rollout plan serialises");
    write_atomic(&root.join("rollouts.json"), &json)?;
    let mut reports = Vec::new();
    for &quality in qualities {
        let cfg = GenConfig::new(&problem.spec().id, quality)
            .episodes(sizes.episodes)
            .prompt_episodes(sizes.prompt_episodes)
            .random_episodes(sizes.random_episodes)
            .seed(seed)
            .reward(reward);
        let out = root.join(quality.to_string());
        bar.set_prefix(format!("{quality} rollout episodes"));
        bar.set_position(0);
        let source = match quality {
            Quality::Random => policy_for(problem, quality)?,
            _ => snapshot_source(problem, plan, quality, streams)?,
        };
        reports.push(generate_from(problem, &cfg, source, &out, bar, Some(wall))?);
    }
    Ok(reports)
}

/// Each task's `quality` snapshot as the source of its episodes, with the snapshots' rounds
/// and checksums as provenance.
fn snapshot_source(
    problem: &dyn Problem,
    plan: &RolloutPlan,
    quality: Quality,
    streams: &Path,
) -> Result<Source, DataError> {
    let tasks = &problem.spec().tasks;
    let mut loaded: BTreeMap<(usize, u64), (Arc<ActorSnapshot>, String)> = BTreeMap::new();
    let mut per_task = Vec::with_capacity(plan.tasks.len());
    let mut provenance = Vec::with_capacity(plan.tasks.len());
    for t in &plan.tasks {
        let key = (t.learner, t.round(quality));
        let (snap, sha) = match loaded.entry(key) {
            Entry::Occupied(e) => e.into_mut(),
            Entry::Vacant(e) => {
                let (snap, sha) = load_snapshot(&snapshot_path(streams, key.0, key.1))?;
                e.insert((Arc::new(snap), sha))
            }
        };
        per_task.push((Arc::clone(snap), tasks[t.task].param.clone()));
        provenance.push(
            serde_json::json!({"task": t.task, "learner": key.0, "round": key.1, "sha256": sha}),
        );
    }
    Ok(Source {
        factory: Box::new(move |task| {
            let (snapshot, condition) = per_task
                .get(task)
                .cloned()
                .ok_or_else(|| DataError::Invalid(format!("no snapshot for task {task}")))?;
            Ok(Box::new(SnapshotPolicy {
                snapshot,
                condition,
                rng: ChaCha8Rng::seed_from_u64(0),
                cache: ActorCache::default(),
                input: Vec::new(),
                eps: Vec::new(),
            }))
        }),
        name: "sac-snapshot-rollout",
        reports_solved: false,
        provenance: serde_json::Value::Array(provenance),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stream of one-step episodes with these returns.
    fn stream(returns: &[f32], faulted: usize) -> LearnerStream {
        LearnerStream {
            episodes: returns
                .iter()
                .map(|&r| Episode {
                    observations: vec![0.0],
                    actions: vec![0.0],
                    rewards: vec![r],
                    ..Episode::default()
                })
                .collect(),
            env_steps: (returns.len() + faulted) as u64,
            faulted,
        }
    }

    #[test]
    fn the_plan_takes_the_medium_window_s_middle_and_the_last_round() {
        // task 0 (learner 0) a ramp 0, 10, .., 90; task 1 (learner 1) flat then a jump;
        // task 2 (learner 0) the ramp backwards
        let ramp: Vec<f32> = (0..10).map(|i| 10.0 * i as f32).collect();
        let jump = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 100.0, 100.0, 100.0, 100.0];
        let back: Vec<f32> = ramp.iter().rev().copied().collect();
        let streams = [stream(&ramp, 0), stream(&jump, 0), stream(&back, 0)];
        let plan = RolloutPlan::new(&streams, &[vec![0, 2], vec![1]], 3).unwrap();
        let t = &plan.tasks;
        assert_eq!(
            t.iter().map(|p| (p.task, p.learner)).collect::<Vec<_>>(),
            [(0, 0), (1, 1), (2, 0)]
        );
        // ramp: first window 10, last 80, half-way 45; windows 3..6 (40) and 4..7 (50) tie,
        // the earlier wins, its middle is round 4
        assert_eq!(t[0].window_returns, [10.0, 40.0, 80.0]);
        assert_eq!((t[0].medium_round, t[0].expert_round), (4, 9));
        // jump: half-way 50; windows 4..7 (33.3) and 5..8 (66.7) tie, the earlier wins
        assert_eq!((t[1].medium_round, t[1].expert_round), (5, 9));
        assert_eq!(t[2].medium_round, 4);
        assert_eq!(plan.tasks[2].round(Quality::Expert), 9);
        // a faulted episode is a round the stream does not hold
        let streams = [stream(&ramp, 1), stream(&jump, 0), stream(&back, 0)];
        let plan = RolloutPlan::new(&streams, &[vec![2, 0], vec![1]], 3).unwrap();
        assert_eq!(plan.tasks[0].expert_round, 10);
        assert!(RolloutPlan::new(&streams, &[vec![0, 2], vec![1]], 11).is_err());
    }
}
