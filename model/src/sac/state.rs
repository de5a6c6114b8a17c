//! A learner's complete training state, for checkpoints that resume bit-exactly.
//!
//! [`StateFile`] is a bag of named `f32` tensors and metadata strings, stored as one sealed
//! safetensors file ([`crate::sealed`]: 1-d `F32` tensors; integers, the RNG position and the
//! config as JSON in the metadata; a sha256 verified on every read). [`Sac::save_state`] puts under `sac.` keys everything that decides the learner's
//! future: actor and critic parameters, the target critics, the three Adam states, log α, the
//! replay buffer and its write position, the ChaCha8 generator's key, stream and word position,
//! and the step count. Forward caches, gradient buffers and the minibatch are scratch that
//! every update overwrites before reading, so they are not saved. A caller adds its own entries
//! under another prefix (data_gen stores the recorded episodes beside the learner) and reads
//! them back from the same file.

use std::collections::BTreeMap;
use std::fmt::Display;
use std::path::PathBuf;
use std::str::FromStr;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{Dtype, TensorView};

use super::config::SacConfig;
use super::learner::Sac;
use crate::adamw::AdamW;
use crate::error::{ModelError, Result};
use crate::sealed;

/// Named tensors and metadata of one state file; `path` names it in errors.
#[derive(Clone, Debug, PartialEq)]
pub struct StateFile {
    /// The file these entries are (to be) stored in; only used in error messages.
    pub path: PathBuf,
    /// Flat `f32` tensors by name.
    pub tensors: BTreeMap<String, Vec<f32>>,
    /// Metadata strings by key.
    pub meta: BTreeMap<String, String>,
}

impl StateFile {
    /// An empty state for `path`.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            tensors: BTreeMap::new(),
            meta: BTreeMap::new(),
        }
    }

    fn bad(&self, reason: impl Into<String>) -> ModelError {
        ModelError::Checkpoint {
            path: self.path.clone(),
            reason: reason.into(),
        }
    }

    /// The safetensors bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let bytes: Vec<(&String, Vec<u8>)> = self
            .tensors
            .iter()
            .map(|(name, v)| (name, v.iter().flat_map(|x| x.to_le_bytes()).collect()))
            .collect();
        let views = bytes
            .iter()
            .map(|(name, b)| {
                TensorView::new(Dtype::F32, vec![b.len() / 4], b).map(|v| (name.as_str(), v))
            })
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|e| self.bad(e.to_string()))?;
        let views = views.into_iter().map(|(n, v)| (n.to_string(), v)).collect();
        sealed::seal(views, self.meta.clone(), &self.path)
    }

    /// Parses and verifies bytes written by [`Self::to_bytes`] ([`sealed::open`]); `path`
    /// names the file in errors.
    pub fn from_bytes(bytes: &[u8], path: impl Into<PathBuf>) -> Result<Self> {
        let mut out = Self::new(path);
        let (st, meta) = sealed::open(bytes, &out.path)?;
        out.meta = meta;
        for (name, view) in st.tensors() {
            if view.dtype() != Dtype::F32 || view.shape().len() != 1 {
                return Err(out.bad(format!(
                    "tensor `{name}` is {:?} of shape {:?}, expected 1-d F32",
                    view.dtype(),
                    view.shape()
                )));
            }
            let values = view
                .data()
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            out.tensors.insert(name, values);
        }
        Ok(out)
    }

    /// The tensor `name`, which must exist (and have `len` elements, when given).
    pub fn tensor(&self, name: &str, len: Option<usize>) -> Result<&[f32]> {
        let t = self
            .tensors
            .get(name)
            .ok_or_else(|| self.bad(format!("tensor `{name}` missing")))?;
        match len {
            Some(n) if t.len() != n => Err(self.bad(format!(
                "tensor `{name}` has {} elements, expected {n}",
                t.len()
            ))),
            _ => Ok(t),
        }
    }

    /// The metadata value `key`, parsed.
    pub fn value<T: FromStr>(&self, key: &str) -> Result<T>
    where
        T::Err: Display,
    {
        let text = self
            .meta
            .get(key)
            .ok_or_else(|| self.bad(format!("metadata `{key}` missing")))?;
        text.parse()
            .map_err(|e| self.bad(format!("metadata `{key}` = {text:?}: {e}")))
    }

    /// Stores a tensor.
    pub fn put_tensor(&mut self, name: &str, values: &[f32]) {
        self.tensors.insert(name.to_string(), values.to_vec());
    }

    /// Stores a metadata value.
    pub fn put_value(&mut self, key: &str, value: impl Display) {
        self.meta.insert(key.to_string(), value.to_string());
    }
}

/// Tensors of an Adam state under `name`: moments as tensors, the step count as metadata.
fn put_adam(file: &mut StateFile, name: &str, opt: &AdamW) {
    file.put_tensor(&format!("{name}.m"), &opt.m);
    file.put_tensor(&format!("{name}.v"), &opt.v);
    file.put_value(&format!("{name}.t"), opt.t);
}

fn read_adam(file: &StateFile, name: &str, opt: &mut AdamW) -> Result<()> {
    let n = opt.m.len();
    opt.m = file.tensor(&format!("{name}.m"), Some(n))?.to_vec();
    opt.v = file.tensor(&format!("{name}.v"), Some(n))?.to_vec();
    opt.t = file.value(&format!("{name}.t"))?;
    Ok(())
}

fn unhex(file: &StateFile, text: &str) -> Result<[u8; 32]> {
    let mut key = [0u8; 32];
    hex::decode_to_slice(text, &mut key)
        .map_err(|_| file.bad(format!("sac.rng.key = {text:?} is not 64 hex digits")))?;
    Ok(key)
}

impl Sac {
    /// Writes the learner's complete state into `file` under `sac.` keys (module doc).
    pub fn save_state(&self, file: &mut StateFile) {
        let config = serde_json::to_string(&self.cfg).expect("SacConfig serialises");
        file.put_value("sac.config", config);
        file.put_value("sac.obs_dim", self.obs_dim());
        file.put_value("sac.act_dim", self.act_dim());
        file.put_value("sac.step", self.step);
        file.put_tensor("sac.actor", &self.actor_params);
        file.put_tensor("sac.critic", &self.critic_params);
        file.put_tensor("sac.critic_target", &self.critic_target);
        file.put_tensor("sac.log_alpha", &[self.log_alpha]);
        put_adam(file, "sac.actor_opt", &self.actor_opt);
        put_adam(file, "sac.critic_opt", &self.critic_opt);
        put_adam(file, "sac.alpha_opt", &self.alpha_opt);
        let b = &self.buffer;
        file.put_tensor("sac.replay.obs", &b.obs);
        file.put_tensor("sac.replay.next_obs", &b.next_obs);
        file.put_tensor("sac.replay.act", &b.act);
        file.put_tensor("sac.replay.reward", &b.reward);
        file.put_tensor("sac.replay.done", &b.done);
        file.put_value("sac.replay.head", b.head);
        file.put_value("sac.rng.key", hex::encode(self.rng.get_seed()));
        file.put_value("sac.rng.stream", self.rng.get_stream());
        file.put_value("sac.rng.word_pos", self.rng.get_word_pos());
    }

    /// The learner [`Self::save_state`] wrote into `file`, ready to continue exactly where it
    /// stopped.
    pub fn load_state(file: &StateFile) -> Result<Self> {
        let text: String = file.value("sac.config")?;
        let cfg: SacConfig = serde_json::from_str(&text)
            .map_err(|e| file.bad(format!("metadata `sac.config`: {e}")))?;
        let mut sac = Sac::new(cfg, file.value("sac.obs_dim")?, file.value("sac.act_dim")?);
        sac.step = file.value("sac.step")?;
        let n = sac.actor_params.len();
        sac.actor_params = file.tensor("sac.actor", Some(n))?.to_vec();
        let n = sac.critic_params.len();
        sac.critic_params = file.tensor("sac.critic", Some(n))?.to_vec();
        sac.critic_target = file.tensor("sac.critic_target", Some(n))?.to_vec();
        sac.log_alpha = file.tensor("sac.log_alpha", Some(1))?[0];
        read_adam(file, "sac.actor_opt", &mut sac.actor_opt)?;
        read_adam(file, "sac.critic_opt", &mut sac.critic_opt)?;
        read_adam(file, "sac.alpha_opt", &mut sac.alpha_opt)?;
        let len = file.tensor("sac.replay.reward", None)?.len();
        let head: usize = file.value("sac.replay.head")?;
        let b = &mut sac.buffer;
        if len > b.capacity || head >= b.capacity || (len < b.capacity && head != len) {
            return Err(file.bad(format!(
                "replay of {len} transitions with head {head} does not fit capacity {}",
                b.capacity
            )));
        }
        let (o, a) = (b.obs_dim, b.act_dim);
        b.obs = file.tensor("sac.replay.obs", Some(len * o))?.to_vec();
        b.next_obs = file.tensor("sac.replay.next_obs", Some(len * o))?.to_vec();
        b.act = file.tensor("sac.replay.act", Some(len * a))?.to_vec();
        b.reward = file.tensor("sac.replay.reward", Some(len))?.to_vec();
        b.done = file.tensor("sac.replay.done", Some(len))?.to_vec();
        (b.len, b.head) = (len, head);
        let key: String = file.value("sac.rng.key")?;
        sac.rng = ChaCha8Rng::from_seed(unhex(file, &key)?);
        sac.rng.set_stream(file.value("sac.rng.stream")?);
        sac.rng.set_word_pos(file.value("sac.rng.word_pos")?);
        Ok(sac)
    }
}
