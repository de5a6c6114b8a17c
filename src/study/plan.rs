//! A study as a list of jobs — the data, one training run per method × seed, the report — so
//! that it can be split across processes or machines: `reproduce --plan` prints the jobs,
//! `--shard K/N` and `--only ID` run a part of them into the usual study directory.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use data_gen::Quality;
use eval::Method;
use physics_envs::RewardVariant;
use serde::Serialize;

/// `--ablation`: a study that varies one setting instead of comparing the methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Ablation {
    /// Task-Learned-DT with learned prompt lengths L ∈ {0, 3, 15, 30}.
    PromptLength,
    /// Task-Learned-DT, Task-DT and Trajectory-DT trained on expert, medium and random SAC
    /// data (the paper's "Ablating different data qualities on Cheetah-Velocity").
    DataQuality,
    /// Task-Learned-DT and Task-DT trained and evaluated with dense and with delayed rewards
    /// (the paper's "Ablation on sparse rewards").
    SparseReward,
}

/// The training-data qualities of the data-quality ablation, in the paper's row order.
pub const ABLATION_QUALITIES: [Quality; 3] = [Quality::Expert, Quality::Medium, Quality::Random];

/// One training run of the study.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunSpec {
    /// The method (for the prompt-length ablation: Task-Learned-DT).
    pub method: Method,
    /// The learned prompt length, when set explicitly.
    pub prompt_len: Option<usize>,
    /// The training data's quality in the data-quality ablation (`None`: the expert data).
    pub quality: Option<Quality>,
    /// The reward in the sparse-reward ablation (`None`: the dataset's own).
    pub reward: Option<RewardVariant>,
    /// Training seed.
    pub seed: u64,
    /// `OUT/runs/{problem}__{method}__s{seed}`: its name is the job id.
    pub dir: PathBuf,
}

impl RunSpec {
    /// The job id: the run directory's name.
    pub fn id(&self) -> String {
        self.dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }
}

/// The directory name (and job id) of a study's run: `{problem}__{label}__s{seed}`, where the
/// label is the method id, with the prompt length or the ablation's data when the study varies
/// them (`task-learned-dt-L15`, `task-dt__medium`).
pub fn run_name(problem: &str, label: &str, seed: u64) -> String {
    format!("{problem}__{label}__s{seed}")
}

/// The runs of a study, in the order they are trained and reported: seeds outer, methods (or
/// the ablation's prompt lengths; qualities, then methods) inner.
pub fn run_specs(
    problem: &str,
    out: &Path,
    seeds: &[u64],
    methods: &[Method],
    prompt_len: Option<usize>,
    ablation: Option<Ablation>,
) -> Vec<RunSpec> {
    let runs = out.join("runs");
    let mut specs = Vec::new();
    for &seed in seeds {
        match ablation {
            Some(Ablation::PromptLength) => {
                for len in eval::PROMPT_LENGTHS {
                    specs.push(RunSpec {
                        method: Method::TaskLearnedDt,
                        prompt_len: Some(len),
                        quality: None,
                        reward: None,
                        seed,
                        dir: runs.join(run_name(problem, &format!("task-learned-dt-L{len}"), seed)),
                    });
                }
            }
            _ => {
                for (quality, reward) in data_variants(ablation) {
                    // a data ablation's runs name their data
                    let data = quality
                        .map(|q| format!("__{q}"))
                        .or(reward.map(|r| format!("__{r}")))
                        .unwrap_or_default();
                    for &method in methods {
                        specs.push(RunSpec {
                            method,
                            prompt_len,
                            quality,
                            reward,
                            seed,
                            dir: runs.join(run_name(
                                problem,
                                &format!("{}{data}", method.id()),
                                seed,
                            )),
                        });
                    }
                }
            }
        }
    }
    specs
}

/// The data every method of a study trains on: the expert data, or each quality of the
/// data-quality ablation, or each reward of the sparse-reward ablation.
fn data_variants(ablation: Option<Ablation>) -> Vec<(Option<Quality>, Option<RewardVariant>)> {
    match ablation {
        Some(Ablation::DataQuality) => ABLATION_QUALITIES.map(|q| (Some(q), None)).to_vec(),
        Some(Ablation::SparseReward) => eval::REWARDS.map(|r| (None, Some(r))).to_vec(),
        _ => vec![(None, None)],
    }
}

/// What a job does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum JobKind {
    /// Generates (or checks) the study's dataset.
    Data,
    /// Trains one run and evaluates it on both splits.
    Run,
    /// Writes `report.md`, `results.json` and the plots from the finished runs.
    Report,
}

/// One line of `reproduce --plan`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Job {
    /// Unique within the study: `{problem}__data`, the run's directory name, `{problem}__report`.
    pub id: String,
    /// What it does.
    pub kind: JobKind,
    /// Ids of the jobs that must have finished first.
    pub after: Vec<String>,
    /// The 1-based position among the study's runs (the `K` of `--shard K/N` with N = the
    /// number of runs); `None` for data and report.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub run_index: Option<usize>,
    /// The method of a run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub method: Option<Method>,
    /// The learned prompt length of a run, when set explicitly.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prompt_len: Option<usize>,
    /// The seed of a run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The directory the job writes.
    pub dir: PathBuf,
}

/// The id of the data job of `problem`.
pub fn data_job_id(problem: &str) -> String {
    format!("{problem}__data")
}

/// The id of the report job of `problem`.
pub fn report_job_id(problem: &str) -> String {
    format!("{problem}__report")
}

/// The study's jobs in dependency order: data, the runs (each after the data), the report
/// (after every run).
pub fn jobs(problem: &str, data_dir: &Path, out: &Path, specs: &[RunSpec]) -> Vec<Job> {
    let data = data_job_id(problem);
    let mut jobs = vec![Job {
        id: data.clone(),
        kind: JobKind::Data,
        after: Vec::new(),
        run_index: None,
        method: None,
        prompt_len: None,
        seed: None,
        dir: data_dir.to_path_buf(),
    }];
    for (i, spec) in specs.iter().enumerate() {
        jobs.push(Job {
            id: spec.id(),
            kind: JobKind::Run,
            after: vec![data.clone()],
            run_index: Some(i + 1),
            method: Some(spec.method),
            prompt_len: spec.prompt_len,
            seed: Some(spec.seed),
            dir: spec.dir.clone(),
        });
    }
    jobs.push(Job {
        id: report_job_id(problem),
        kind: JobKind::Report,
        after: specs.iter().map(RunSpec::id).collect(),
        run_index: None,
        method: None,
        prompt_len: None,
        seed: None,
        dir: out.to_path_buf(),
    });
    jobs
}

/// `--shard K/N`: the K-th of N interleaved parts of the runs (1 ≤ K ≤ N), so that every part
/// gets a mix of methods and seeds. A Slurm array `--array=1-N` passes
/// `$SLURM_ARRAY_TASK_ID/N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 1.
    pub index: usize,
    /// N.
    pub count: usize,
}

impl Shard {
    /// The runs of this part: those at 1-based positions K, K + N, K + 2N, ...
    pub fn select<'a>(&self, specs: &'a [RunSpec]) -> Vec<&'a RunSpec> {
        specs
            .iter()
            .enumerate()
            .filter(|(i, _)| i % self.count == self.index - 1)
            .map(|(_, s)| s)
            .collect()
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("--shard '{s}': expected K/N with 1 ≤ K ≤ N, e.g. 2/5");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The part of a study that one process runs ([`crate::study::Study::run`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Part {
    /// Everything: the data, every run, the report.
    All,
    /// One interleaved part of the runs (`--shard K/N`); the data must exist.
    Shard(Shard),
    /// One job by its id (`--only ID`): the data, a run, or the report.
    Only(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn specs() -> Vec<RunSpec> {
        run_specs(
            "maze2d",
            Path::new("study"),
            &[1, 6],
            &[Method::TaskDt, Method::Dt, Method::TrajectoryDt],
            None,
            None,
        )
    }

    #[test]
    fn the_data_quality_ablation_trains_each_method_on_each_quality() {
        let methods = [Method::TaskLearnedDt, Method::TaskDt];
        let specs = run_specs(
            "cheetah-vel",
            Path::new("study"),
            &[1],
            &methods,
            None,
            Some(Ablation::DataQuality),
        );
        let ids: Vec<String> = specs.iter().map(RunSpec::id).collect();
        assert_eq!(
            ids,
            [
                "cheetah-vel__task-learned-dt__expert__s1",
                "cheetah-vel__task-dt__expert__s1",
                "cheetah-vel__task-learned-dt__medium__s1",
                "cheetah-vel__task-dt__medium__s1",
                "cheetah-vel__task-learned-dt__random__s1",
                "cheetah-vel__task-dt__random__s1",
            ]
        );
        assert_eq!(specs[3].quality, Some(Quality::Medium));
        let sparse = run_specs(
            "ant-dir",
            Path::new("study"),
            &[8],
            &methods[1..],
            None,
            Some(Ablation::SparseReward),
        );
        let ids: Vec<String> = sparse.iter().map(RunSpec::id).collect();
        assert_eq!(
            ids,
            [
                "ant-dir__task-dt__dense__s8",
                "ant-dir__task-dt__delayed__s8"
            ]
        );
    }

    #[test]
    fn shards_partition_the_runs() {
        let specs = specs();
        for count in 1..=8 {
            let mut seen: Vec<String> = (1..=count)
                .flat_map(|index| Shard { index, count }.select(&specs))
                .map(RunSpec::id)
                .collect();
            seen.sort();
            let mut all: Vec<String> = specs.iter().map(RunSpec::id).collect();
            all.sort();
            assert_eq!(seen, all, "{count} shards");
        }
        let first: Vec<String> = Shard { index: 1, count: 4 }
            .select(&specs)
            .into_iter()
            .map(RunSpec::id)
            .collect();
        assert_eq!(first, ["maze2d__task-dt__s1", "maze2d__dt__s6"]);
    }

    #[test]
    fn shard_parses_k_of_n_and_refuses_the_rest() {
        assert_eq!("2/5".parse(), Ok(Shard { index: 2, count: 5 }));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", ""] {
            let err = bad.parse::<Shard>().unwrap_err();
            assert!(err.contains(&format!("'{bad}'")), "{err}");
        }
    }

    #[test]
    fn the_plan_orders_data_runs_report_with_their_dependencies() {
        let specs = specs();
        let jobs = jobs(
            "maze2d",
            Path::new("study/data/x"),
            Path::new("study"),
            &specs,
        );
        assert_eq!(jobs.len(), specs.len() + 2);
        assert_eq!(jobs[0].kind, JobKind::Data);
        assert!(jobs[0].after.is_empty());
        for (i, job) in jobs[1..=specs.len()].iter().enumerate() {
            assert_eq!(job.kind, JobKind::Run);
            assert_eq!(job.after, ["maze2d__data"]);
            assert_eq!(job.run_index, Some(i + 1));
        }
        let report = jobs.last().unwrap();
        assert_eq!(report.kind, JobKind::Report);
        assert_eq!(report.after.len(), specs.len());
        let line = serde_json::to_string(&jobs[1]).unwrap();
        assert_eq!(
            line,
            r#"{"id":"maze2d__task-dt__s1","kind":"run","after":["maze2d__data"],"run_index":1,"method":"task-dt","seed":1,"dir":"study/runs/maze2d__task-dt__s1"}"#
        );
    }
}
