//! Model inputs for one forward pass: `rows` left-padded segments of `K` steps.

use crate::config::ModelConfig;
use crate::error::{ModelError, Result};
use crate::scalar::Scalar;

/// A Prompt-DT demonstration segment per row, already normalised and scaled like the batch.
#[derive(Clone, Debug, PartialEq)]
pub struct PromptBatch<T = f32> {
    /// Prompt steps per row `Tp = episodes × steps`.
    pub steps: usize,
    /// `[rows × Tp × S]` normalised states.
    pub states: Vec<T>,
    /// `[rows × Tp × A]` actions.
    pub actions: Vec<T>,
    /// `[rows × Tp]` scaled returns-to-go.
    pub rtg: Vec<T>,
    /// `[rows × Tp]` real episode timesteps (clipped to `max_ep_len − 1`).
    pub timesteps: Vec<usize>,
    /// `[rows × Tp]` 1 for real steps, 0 for padding.
    pub mask: Vec<T>,
}

/// A batch of segments (kzl `get_batch` output), all buffers row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Batch<T = f32> {
    /// Number of segments.
    pub rows: usize,
    /// `[rows × K × S]` normalised states.
    pub states: Vec<T>,
    /// `[rows × K × A]` actions (training pads with −10, inference with 0).
    pub actions: Vec<T>,
    /// `[rows × K]` scaled returns-to-go.
    pub rtg: Vec<T>,
    /// `[rows × K]` timesteps.
    pub timesteps: Vec<usize>,
    /// `[rows × K]` 1 for real steps, 0 for left padding (also the loss mask).
    pub mask: Vec<T>,
    /// `[rows × dim c]` task parameter (empty if the prompt does not use it).
    pub task: Vec<T>,
    /// Trajectory prompt (trajectory-dt only).
    pub prompt: Option<PromptBatch<T>>,
}

impl<T: Scalar> Batch<T> {
    /// `rows` all-padding segments shaped for `cfg` (zeros, mask 0, no prompt): what the
    /// sampler and the inference path fill in.
    pub fn zeroed(cfg: &ModelConfig, rows: usize) -> Self {
        let (k, s, a) = (cfg.context, cfg.state_dim, cfg.act_dim);
        let task = if cfg.prompt.uses_task_param() {
            rows * cfg.task_dim
        } else {
            0
        };
        Self {
            rows,
            states: vec![T::ZERO; rows * k * s],
            actions: vec![T::ZERO; rows * k * a],
            rtg: vec![T::ZERO; rows * k],
            timesteps: vec![0; rows * k],
            mask: vec![T::ZERO; rows * k],
            task: vec![T::ZERO; task],
            prompt: None,
        }
    }

    /// Converts the element type (f32 batches to f64 for gradient checks).
    pub fn cast<U: Scalar>(&self) -> Batch<U> {
        let c = |v: &[T]| {
            v.iter()
                .map(|x| U::from_f64(x.to_f64()))
                .collect::<Vec<U>>()
        };
        Batch {
            rows: self.rows,
            states: c(&self.states),
            actions: c(&self.actions),
            rtg: c(&self.rtg),
            timesteps: self.timesteps.clone(),
            mask: c(&self.mask),
            task: c(&self.task),
            prompt: self.prompt.as_ref().map(|p| PromptBatch {
                steps: p.steps,
                states: c(&p.states),
                actions: c(&p.actions),
                rtg: c(&p.rtg),
                timesteps: p.timesteps.clone(),
                mask: c(&p.mask),
            }),
        }
    }

    /// Checks every buffer length against `cfg`; the error names the buffer.
    pub fn validate(&self, cfg: &ModelConfig) -> Result<()> {
        let (r, k) = (self.rows, cfg.context);
        let check = |what: &str, expected: usize, got: usize| {
            if expected == got {
                Ok(())
            } else {
                Err(ModelError::Shape {
                    what: what.to_string(),
                    expected,
                    got,
                })
            }
        };
        check("batch.states", r * k * cfg.state_dim, self.states.len())?;
        check("batch.actions", r * k * cfg.act_dim, self.actions.len())?;
        check("batch.rtg", r * k, self.rtg.len())?;
        check("batch.timesteps", r * k, self.timesteps.len())?;
        check("batch.mask", r * k, self.mask.len())?;
        check(
            "batch.task",
            if cfg.prompt.uses_task_param() {
                r * cfg.task_dim
            } else {
                0
            },
            self.task.len(),
        )?;
        let tp = cfg.prompt.prompt_steps();
        match &self.prompt {
            Some(p) => {
                check("batch.prompt.steps", tp, p.steps)?;
                check(
                    "batch.prompt.states",
                    r * tp * cfg.state_dim,
                    p.states.len(),
                )?;
                check(
                    "batch.prompt.actions",
                    r * tp * cfg.act_dim,
                    p.actions.len(),
                )?;
                check("batch.prompt.rtg", r * tp, p.rtg.len())?;
                check("batch.prompt.timesteps", r * tp, p.timesteps.len())?;
                check("batch.prompt.mask", r * tp, p.mask.len())?;
            }
            None => check("batch.prompt.steps", tp, 0)?,
        }
        let max_t = self
            .timesteps
            .iter()
            .chain(self.prompt.iter().flat_map(|p| &p.timesteps))
            .copied()
            .max()
            .unwrap_or(0);
        if max_t >= cfg.max_ep_len {
            return Err(ModelError::Shape {
                what: "batch.timesteps (max value)".into(),
                expected: cfg.max_ep_len - 1,
                got: max_t,
            });
        }
        Ok(())
    }
}
