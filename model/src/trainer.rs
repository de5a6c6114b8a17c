//! Training driver: a run directory with `config.toml`, `metrics.jsonl` and a resumable,
//! bit-exact `checkpoint.safetensors`.
//!
//! `RUN/config.toml` is written with the [`TrainConfig`] only if the file does not exist yet, so
//! a caller (the CLI) may write its own richer config there first; the authoritative copy used
//! for resuming is the JSON inside the checkpoint. Re-running in a directory that holds a
//! checkpoint resumes from it: `metrics.jsonl` is truncated to the checkpoint's iteration and
//! training continues; because every random draw is a function of `(seed, step)` the result is
//! bit-identical to an uninterrupted run.

use crate::adamw::{AdamW, AdamWConfig, clip_grad_norm};
use crate::checkpoint::Checkpoint;
use crate::config::ModelConfig;
use crate::data::{StateStats, TaskData};
use crate::decision_transformer::{DecisionTransformer, Mode};
use crate::error::{ModelError, Result};
use crate::precision::Precision;
use crate::sampler::{BatchSampler, SegmentSpec};
use crate::workspace::Workspace;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Training hyper-parameters (defaults: the paper / author configs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[must_use = "Builder functions return the updated builder"]
pub struct TrainConfig {
    /// Architecture and prompt variant.
    pub model: ModelConfig,
    /// Seed of initialisation, sampling and dropout.
    pub seed: u64,
    /// Iterations to reach (6000; the author's `max_iters`).
    pub iterations: u64,
    /// Gradient steps per iteration (10).
    pub steps_per_iter: u64,
    /// Segments per training task per step (16, `per_env_batch_size`).
    pub batch_per_task: usize,
    /// Optimiser settings.
    pub optim: AdamWConfig,
    /// RTG divisor (cheetah_vel: 500).
    pub rtg_scale: f32,
    /// Checkpoint every this many iterations (and at the end).
    pub checkpoint_every: u64,
    /// Arithmetic of the linear and attention products; runs written before it existed are f32.
    #[serde(default)]
    pub precision: Precision,
}

impl TrainConfig {
    /// Defaults for `model`.
    pub fn new(model: ModelConfig) -> Self {
        Self {
            model,
            seed: 1,
            iterations: 6000,
            steps_per_iter: 10,
            batch_per_task: 16,
            optim: AdamWConfig::default(),
            rtg_scale: 500.0,
            checkpoint_every: 100,
            precision: Precision::F32,
        }
    }
    /// Sets the seed.
    pub fn seed(mut self, v: u64) -> Self {
        self.seed = v;
        self
    }
    /// Sets the iteration count.
    pub fn iterations(mut self, v: u64) -> Self {
        self.iterations = v;
        self
    }
    /// Sets gradient steps per iteration.
    pub fn steps_per_iter(mut self, v: u64) -> Self {
        self.steps_per_iter = v;
        self
    }
    /// Sets segments per task per step.
    pub fn batch_per_task(mut self, v: usize) -> Self {
        self.batch_per_task = v;
        self
    }
    /// Sets the optimiser settings.
    pub fn optim(mut self, v: AdamWConfig) -> Self {
        self.optim = v;
        self
    }
    /// Sets the RTG divisor.
    pub fn rtg_scale(mut self, v: f32) -> Self {
        self.rtg_scale = v;
        self
    }
    /// Sets the checkpoint interval.
    pub fn checkpoint_every(mut self, v: u64) -> Self {
        self.checkpoint_every = v;
        self
    }
    /// Sets the precision of the products.
    pub fn precision(mut self, v: Precision) -> Self {
        self.precision = v;
        self
    }
}

/// One `metrics.jsonl` line, also passed to the progress callback. Metric names are
/// namespaced as CleanRL's logs are (`losses/…`, `charts/…`), so `scripts/jsonl_to_tensorboard.py`
/// groups them alike for DT and SAC; files written before read through the old names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterMetrics {
    /// Completed iterations (1-based).
    pub iter: u64,
    /// Completed gradient steps.
    pub step: u64,
    /// Mean training loss over the iteration's steps.
    #[serde(rename = "losses/action_loss", alias = "loss")]
    pub loss: f64,
    /// Learning rate of the last step.
    #[serde(rename = "charts/learning_rate", alias = "lr")]
    pub lr: f64,
    /// Mean pre-clip global gradient norm.
    #[serde(rename = "losses/grad_norm", alias = "grad_norm")]
    pub grad_norm: f64,
    /// Trained tokens (rows × T) per wall-clock second.
    #[serde(rename = "charts/tokens_per_sec", alias = "tokens_per_sec")]
    pub tokens_per_sec: f64,
    /// What the periodic evaluation reported at this iteration, if it ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval: Option<serde_json::Value>,
}

/// Where the run's files live.
fn run_file(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}

/// Checks that the data's dimensions match `cfg` (for a fresh run or a loaded checkpoint).
fn check_data(
    path: &Path,
    cfg: &ModelConfig,
    tasks: &[TaskData],
    stats: &StateStats,
) -> Result<()> {
    let mismatch = |field: &str, a: usize, b: usize| ModelError::Mismatch {
        path: path.to_path_buf(),
        field: field.into(),
        checkpoint: a.to_string(),
        other: b.to_string(),
    };
    if stats.mean.len() != cfg.state_dim {
        return Err(mismatch("state_dim", cfg.state_dim, stats.mean.len()));
    }
    for t in tasks {
        if cfg.prompt.uses_task_param() && t.param.len() != cfg.task_dim {
            return Err(mismatch("task_dim", cfg.task_dim, t.param.len()));
        }
        for tr in t.trajectories.iter().chain(&t.prompts) {
            if tr.observations.len() != tr.len() * cfg.state_dim {
                return Err(mismatch(
                    "state_dim",
                    cfg.state_dim,
                    tr.observations.len() / tr.len().max(1),
                ));
            }
            if tr.actions.len() != tr.len() * cfg.act_dim {
                return Err(mismatch(
                    "act_dim",
                    cfg.act_dim,
                    tr.actions.len() / tr.len().max(1),
                ));
            }
        }
    }
    Ok(())
}

/// Fields that may differ when resuming (a longer run, a different checkpoint cadence).
const RESUMABLE: [&str; 2] = ["iterations", "checkpoint_every"];

fn check_resume(path: &Path, old: &TrainConfig, new: &TrainConfig) -> Result<()> {
    let (a, b) = (
        serde_json::to_value(old).expect("serialisable"),
        serde_json::to_value(new).expect("serialisable"),
    );
    let (a, b) = (
        a.as_object().expect("struct"),
        b.as_object().expect("struct"),
    );
    for (k, v) in a {
        if !RESUMABLE.contains(&k.as_str()) && b.get(k) != Some(v) {
            return Err(ModelError::Mismatch {
                path: path.to_path_buf(),
                field: k.clone(),
                checkpoint: v.to_string(),
                other: b.get(k).map_or("none".into(), |x| x.to_string()),
            });
        }
    }
    Ok(())
}

/// The evaluator's signature: iteration, current model, state statistics → a JSON summary.
pub type EvalFn<'a> = dyn FnMut(
        u64,
        &DecisionTransformer<f32>,
        &StateStats,
    ) -> std::result::Result<serde_json::Value, String>
    + 'a;

/// Periodic evaluation during training (the learning curves of the paper's figures): after every
/// `every`-th iteration `run` is called and its result stored under `eval` in that iteration's
/// `metrics.jsonl` line. It must be deterministic so a resumed run writes the same lines.
pub struct EvalHook<'a> {
    /// Iterations between evaluations.
    pub every: u64,
    /// The evaluator.
    pub run: Box<EvalFn<'a>>,
}

/// [`train_with_eval`] without periodic evaluation.
pub fn train(
    config: &TrainConfig,
    run_dir: &Path,
    tasks: &[TaskData],
    stats: &StateStats,
    progress: impl FnMut(&IterMetrics),
) -> Result<Checkpoint> {
    train_with_eval(config, run_dir, tasks, stats, None, progress)
}

/// Trains in `run_dir` on `tasks` (the training tasks, in a fixed order) normalised by `stats`,
/// resuming from `run_dir/checkpoint.safetensors` if present. `progress` is called after every
/// iteration. Returns the final checkpoint contents.
pub fn train_with_eval(
    config: &TrainConfig,
    run_dir: &Path,
    tasks: &[TaskData],
    stats: &StateStats,
    mut eval: Option<EvalHook<'_>>,
    mut progress: impl FnMut(&IterMetrics),
) -> Result<Checkpoint> {
    config.model.validate()?;
    std::fs::create_dir_all(run_dir).map_err(|e| ModelError::io(run_dir, e))?;
    let ckpt_path = run_file(run_dir, "checkpoint.safetensors");
    let metrics_path = run_file(run_dir, "metrics.jsonl");
    let config_path = run_file(run_dir, "config.toml");
    if !config_path.exists() {
        let text = toml::to_string(config).map_err(|e| ModelError::Checkpoint {
            path: config_path.clone(),
            reason: e.to_string(),
        })?;
        std::fs::write(&config_path, text).map_err(|e| ModelError::io(&config_path, e))?;
    }
    let mut state = if ckpt_path.exists() {
        let ck = Checkpoint::load(&ckpt_path)?;
        check_resume(&ckpt_path, &ck.train_config, config)?;
        check_data(&ckpt_path, &ck.model.config, tasks, stats)?;
        truncate_metrics(&metrics_path, ck.iteration)?;
        Checkpoint {
            train_config: config.clone(),
            ..ck
        }
    } else {
        check_data(&config_path, &config.model, tasks, stats)?;
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let model = DecisionTransformer::<f32>::new(config.model.clone(), &mut rng)?;
        let optimizer = AdamW::new(model.params.len());
        std::fs::write(&metrics_path, "").map_err(|e| ModelError::io(&metrics_path, e))?;
        Checkpoint {
            model,
            optimizer,
            stats: stats.clone(),
            train_config: config.clone(),
            iteration: 0,
            step: 0,
        }
    };
    state.model.kernel = config.precision.resolve();
    let stats_owned = state.stats.clone();
    let spec = SegmentSpec {
        stats: &stats_owned,
        rtg_scale: config.rtg_scale,
        max_ep_len: config.model.max_ep_len,
    };
    let sampler = BatchSampler::new(tasks, &config.model, spec, config.batch_per_task)?;
    let mut ws = Workspace::<f32>::new(&config.model, sampler.rows());
    let mut grads = vec![0.0f32; state.model.params.len()];
    let tokens_per_step = (sampler.rows() * config.model.seq_len()) as f64;
    while state.iteration < config.iterations {
        let t0 = Instant::now();
        let (mut loss_sum, mut norm_sum, mut lr) = (0.0, 0.0, 0.0);
        for _ in 0..config.steps_per_iter {
            let step = state.step;
            let batch = sampler.sample(config.seed, step)?;
            let mode = Mode::Train {
                seed: config.seed,
                step,
            };
            state.model.forward(&mut ws, &batch, mode)?;
            let loss = state.model.loss(&mut ws, &batch);
            if !loss.is_finite() {
                return Err(ModelError::NonFinite { what: "loss", step });
            }
            grads.fill(0.0);
            state.model.backward(&mut ws, &batch, &mut grads, mode);
            let norm = clip_grad_norm(&mut grads, config.optim.grad_clip);
            if !norm.is_finite() {
                return Err(ModelError::NonFinite {
                    what: "gradient",
                    step,
                });
            }
            lr = config.optim.lr_at(step);
            state
                .optimizer
                .step(&config.optim, &mut state.model.params, &grads, lr);
            state.step += 1;
            loss_sum += loss;
            norm_sum += norm;
        }
        state.iteration += 1;
        let n = config.steps_per_iter.max(1) as f64;
        let mut m = IterMetrics {
            iter: state.iteration,
            step: state.step,
            loss: loss_sum / n,
            lr,
            grad_norm: norm_sum / n,
            tokens_per_sec: tokens_per_step * n / t0.elapsed().as_secs_f64(),
            eval: None,
        };
        if let Some(hook) = eval
            .as_mut()
            .filter(|h| state.iteration % h.every.max(1) == 0)
        {
            let value =
                (hook.run)(state.iteration, &state.model, &state.stats).map_err(|message| {
                    ModelError::Eval {
                        iteration: state.iteration,
                        message,
                    }
                })?;
            m.eval = Some(value);
        }
        append_metrics(&metrics_path, &m)?;
        progress(&m);
        if state.iteration % config.checkpoint_every.max(1) == 0
            || state.iteration == config.iterations
        {
            state.save(&ckpt_path)?;
        }
    }
    Ok(state)
}

fn append_metrics(path: &Path, m: &IterMetrics) -> Result<()> {
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
        .map_err(|e| ModelError::io(path, e))?;
    writeln!(
        f,
        "{}",
        serde_json::to_string(m).expect("metrics serialise")
    )
    .map_err(|e| ModelError::io(path, e))
}

/// Drops metric lines after iteration `keep` (written by a run that crashed after its last
/// checkpoint), so the resumed run's lines are not duplicated.
fn truncate_metrics(path: &Path, keep: u64) -> Result<()> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(ModelError::io(path, e)),
    };
    let kept: String = text
        .lines()
        .filter(|l| serde_json::from_str::<IterMetrics>(l).is_ok_and(|m| m.iter <= keep))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(path, kept).map_err(|e| ModelError::io(path, e))
}
