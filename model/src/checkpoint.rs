//! `checkpoint.safetensors`: weights, AdamW state, normalisation stats and configs in one file.
//!
//! Tensors: every parameter under its dotted name (`blocks.0.attn.qkv.weight`, `prompt_z.state`),
//! `optimizer.m.<name>` / `optimizer.v.<name>`, `state_stats.mean` / `state_stats.std`. Metadata
//! (strings): `format = mpdt-dt`, `version = 2`, `model_config` and `train_config` (JSON),
//! `iteration`, `step`, `adam_step`, `seed`, `rtg_scale`, and `sha256` over all of it
//! ([`crate::sealed`]: verified on every load, the header sorted so identical runs write
//! identical bytes). The sampler and dropout RNGs are pure functions of `(seed, step)`, so
//! `seed` and `step` are the complete RNG state. Written to a temporary file in the same
//! directory and renamed, so a crash never leaves a torn checkpoint.

use crate::adamw::AdamW;
use crate::data::StateStats;
use crate::decision_transformer::DecisionTransformer;
use crate::error::{ModelError, Result};
use crate::sealed;
use crate::trainer::TrainConfig;
use safetensors::tensor::{Dtype, TensorView};
use std::collections::BTreeMap;
use std::path::Path;

/// Format tag in the metadata.
const FORMAT: &str = "mpdt-dt";
/// Format version; bump on layout changes (2: sealed with a sha256).
const VERSION: &str = "2";

/// Everything a checkpoint holds.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// Model (config + weights).
    pub model: DecisionTransformer<f32>,
    /// Optimiser moments and step count.
    pub optimizer: AdamW,
    /// Observation statistics used in training.
    pub stats: StateStats,
    /// Training configuration (includes the model config and `rtg_scale`).
    pub train_config: TrainConfig,
    /// Completed iterations.
    pub iteration: u64,
    /// Completed gradient steps.
    pub step: u64,
}

fn bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn to_json(v: &impl serde::Serialize) -> String {
    serde_json::to_string(v).expect("configs serialise to JSON")
}

fn bad(path: &Path, reason: impl Into<String>) -> ModelError {
    ModelError::Checkpoint {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

impl Checkpoint {
    /// Writes the checkpoint atomically (temp file + rename) to `path`.
    pub fn save(&self, path: &Path) -> Result<()> {
        let idx = &self.model.index;
        let mut owned: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
        for t in &idx.tensors {
            let r = t.range.clone();
            owned.push((
                t.name.clone(),
                t.shape.clone(),
                bytes(&self.model.params[r.clone()]),
            ));
            owned.push((
                format!("optimizer.m.{}", t.name),
                t.shape.clone(),
                bytes(&self.optimizer.m[r.clone()]),
            ));
            owned.push((
                format!("optimizer.v.{}", t.name),
                t.shape.clone(),
                bytes(&self.optimizer.v[r]),
            ));
        }
        owned.push((
            "state_stats.mean".into(),
            vec![self.stats.mean.len()],
            bytes(&self.stats.mean),
        ));
        owned.push((
            "state_stats.std".into(),
            vec![self.stats.std.len()],
            bytes(&self.stats.std),
        ));
        let views = owned
            .iter()
            .map(|(n, s, b)| TensorView::new(Dtype::F32, s.clone(), b).map(|v| (n.clone(), v)))
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|e| bad(path, e.to_string()))?;
        let meta: BTreeMap<String, String> = [
            ("format", FORMAT.to_string()),
            ("version", VERSION.to_string()),
            ("model_config", to_json(&self.model.config)),
            ("train_config", to_json(&self.train_config)),
            ("iteration", self.iteration.to_string()),
            ("step", self.step.to_string()),
            ("adam_step", self.optimizer.t.to_string()),
            ("seed", self.train_config.seed.to_string()),
            ("rtg_scale", self.train_config.rtg_scale.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        let data = sealed::seal(views, meta, path)?;
        let tmp = path.with_extension("safetensors.tmp");
        std::fs::write(&tmp, data).map_err(|e| ModelError::io(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| ModelError::io(path, e))
    }

    /// Reads a checkpoint written by [`Checkpoint::save`].
    pub fn load(path: &Path) -> Result<Self> {
        let data = std::fs::read(path).map_err(|e| ModelError::io(path, e))?;
        let (st, meta) = sealed::open(&data, path)?;
        let get = |k: &str| {
            meta.get(k)
                .ok_or_else(|| bad(path, format!("metadata key `{k}` missing")))
        };
        if get("format")? != FORMAT || get("version")? != VERSION {
            return Err(bad(
                path,
                format!(
                    "format {} version {}, expected {FORMAT} {VERSION}",
                    get("format")?,
                    get("version")?
                ),
            ));
        }
        let num = |k: &str| {
            get(k)?
                .parse::<u64>()
                .map_err(|e| bad(path, format!("{k}: {e}")))
        };
        let train_config: TrainConfig = serde_json::from_str(get("train_config")?)
            .map_err(|e| bad(path, format!("train_config: {e}")))?;
        let read = |name: &str, out: &mut [f32]| -> Result<()> {
            let t = st
                .tensor(name)
                .map_err(|_| bad(path, format!("tensor `{name}` missing")))?;
            if t.dtype() != Dtype::F32 || t.data().len() != out.len() * 4 {
                return Err(bad(
                    path,
                    format!(
                        "tensor `{name}`: {:?} with {} bytes, expected F32 × {}",
                        t.dtype(),
                        t.data().len(),
                        out.len()
                    ),
                ));
            }
            for (o, c) in out.iter_mut().zip(t.data().chunks_exact(4)) {
                *o = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            }
            Ok(())
        };
        let cfg = train_config.model.clone();
        let mut model = DecisionTransformer::from_params(
            cfg.clone(),
            vec![0.0; crate::params::ParamIndex::new(&cfg).len],
        )?
        .with_kernel(train_config.precision.resolve());
        let mut optimizer = AdamW::new(model.params.len());
        optimizer.t = num("adam_step")?;
        for t in model.index.tensors.clone() {
            read(&t.name, &mut model.params[t.range.clone()])?;
            read(
                &format!("optimizer.m.{}", t.name),
                &mut optimizer.m[t.range.clone()],
            )?;
            read(
                &format!("optimizer.v.{}", t.name),
                &mut optimizer.v[t.range],
            )?;
        }
        let mut stats = StateStats {
            mean: vec![0.0; cfg.state_dim],
            std: vec![0.0; cfg.state_dim],
        };
        read("state_stats.mean", &mut stats.mean)?;
        read("state_stats.std", &mut stats.std)?;
        Ok(Self {
            model,
            optimizer,
            stats,
            train_config,
            iteration: num("iteration")?,
            step: num("step")?,
        })
    }
}
