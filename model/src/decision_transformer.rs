//! The prompted Decision Transformer: forward and backward over a [`Workspace`].
//!
//! Data flow (`N = rows·T` tokens, `T = P + 3K`):
//! 1. `emb = embed_{R,s,a}(x) + timestep[t]` → interleave `(R, s, a)` → `embed_ln` (trajectory only);
//! 2. each row = `[prompt (P tokens, no LN) | trajectory (3K tokens)]` → embedding dropout;
//! 3. `L` pre-LN blocks: `x += drop(proj(attn(ln_1 x)))`, `x += drop(fc_proj(relu(fc(ln_2 x))))`;
//! 4. state tokens of the K steps → `ln_f` → `tanh(predict_action)` (kzl: `x[:, 1]` predicts `a_t`).
//!
//! `ln_f` is per token, so it is applied only to the `K` state tokens that are read out.

use crate::batch::Batch;
use crate::config::ModelConfig;
use crate::error::{ModelError, Result};
use crate::layers::{
    AttnDropout, CausalSelfAttention, Dropout, DropoutKey, relu_backward, relu_forward,
};
use crate::loss::masked_mse;
use crate::params::{BlockParams, ParamIndex};
use crate::prompt::{prompt_backward, prompt_forward};
use crate::scalar::Scalar;
use crate::tokens::{StepInputs, deinterleave, embed_steps, embed_steps_backward, interleave};
use crate::workspace::{BlockActs, Workspace};
use rand::Rng;
use rayon::prelude::*;

/// Train (dropout on, masks derived from `(seed, step)`) or evaluation (dropout off).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Training step `step` of a run seeded `seed`.
    Train {
        /// Run seed.
        seed: u64,
        /// Global gradient step.
        step: u64,
    },
    /// Inference: no dropout.
    Eval,
}

/// Model = config + parameter layout + flat parameters.
#[derive(Clone, Debug)]
pub struct DecisionTransformer<T = f32> {
    /// Architecture.
    pub config: ModelConfig,
    /// Named views into `params`.
    pub index: ParamIndex,
    /// Flat parameter buffer.
    pub params: Vec<T>,
}

/// Per-token elementwise `out += x` in parallel.
fn add_assign<T: Scalar>(out: &mut [T], x: &[T]) {
    out.par_chunks_mut(1 << 14)
        .zip(x.par_chunks(1 << 14))
        .for_each(|(o, x)| {
            for (o, &x) in o.iter_mut().zip(x) {
                *o += x;
            }
        });
}

/// Row index (in `[rows·T]`) of the state token of step `k` of row `r`.
#[inline]
fn state_token(r: usize, k: usize, t: usize, p: usize) -> usize {
    r * t + p + 3 * k + 1
}

impl<T: Scalar> DecisionTransformer<T> {
    /// Freshly initialised model (kzl / author init, see [`crate::params::Init`]).
    pub fn new(config: ModelConfig, rng: &mut impl Rng) -> Result<Self> {
        config.validate()?;
        let index = ParamIndex::new(&config);
        let params = index.init(rng);
        Ok(Self {
            config,
            index,
            params,
        })
    }

    /// Model with given parameters (e.g. from a checkpoint); checks the length.
    pub fn from_params(config: ModelConfig, params: Vec<T>) -> Result<Self> {
        config.validate()?;
        let index = ParamIndex::new(&config);
        if params.len() != index.len {
            return Err(ModelError::Shape {
                what: "parameters".into(),
                expected: index.len,
                got: params.len(),
            });
        }
        Ok(Self {
            config,
            index,
            params,
        })
    }

    fn dropout(&self, mode: Mode, site: u64) -> AttnDropout {
        match mode {
            Mode::Train { seed, step } if self.config.dropout > 0.0 => Some((
                Dropout::new(self.config.dropout),
                DropoutKey::new(seed, step, site),
            )),
            _ => None,
        }
    }

    fn attention(&self) -> CausalSelfAttention {
        CausalSelfAttention::new(self.config.hidden, self.config.heads, self.config.seq_len())
    }

    /// Forward pass; predictions end in `ws.preds` (`[rows·K × A]`).
    pub fn forward(&self, ws: &mut Workspace<T>, batch: &Batch<T>, mode: Mode) -> Result<()> {
        batch.validate(&self.config)?;
        if ws.rows != batch.rows || ws.seq != self.config.seq_len() {
            return Err(ModelError::Shape {
                what: "workspace rows".into(),
                expected: batch.rows,
                got: ws.rows,
            });
        }
        let cfg = &self.config;
        let (h, k, t, p) = (
            cfg.hidden,
            cfg.context,
            cfg.seq_len(),
            cfg.prompt.prompt_tokens(),
        );
        let params = &self.params;
        let idx = &self.index;
        // key mask: prompt (ones, or the trajectory prompt's mask ×3), then trajectory mask ×3
        let tp = cfg.prompt.prompt_steps();
        for (r, row) in ws.key_mask.chunks_exact_mut(t).enumerate() {
            let (pm, tm) = row.split_at_mut(p);
            match &batch.prompt {
                Some(pb) => pm
                    .iter_mut()
                    .enumerate()
                    .for_each(|(i, m)| *m = pb.mask[r * tp + i / 3]),
                None => pm.fill(T::ONE),
            }
            tm.iter_mut()
                .enumerate()
                .for_each(|(i, m)| *m = batch.mask[r * k + i / 3]);
        }
        // trajectory tokens
        let inp = StepInputs {
            rtg: &batch.rtg,
            states: &batch.states,
            actions: &batch.actions,
            timesteps: &batch.timesteps,
        };
        embed_steps(&idx.embed, params, &mut ws.emb, &inp);
        interleave(&mut ws.tok, &ws.emb, k, 3 * k, h);
        idx.embed_ln.forward(
            params,
            &mut ws.tok_ln,
            &mut ws.tok_mean,
            &mut ws.tok_rstd,
            &ws.tok,
        );
        let x0 = &mut ws.blocks[0].x;
        x0.par_chunks_mut(t * h)
            .zip(ws.tok_ln.par_chunks(3 * k * h))
            .for_each(|(row, tok)| row[p * h..].copy_from_slice(tok));
        prompt_forward(
            cfg,
            idx,
            params,
            &mut ws.task_emb,
            &mut ws.prompt_emb,
            x0,
            batch,
        );
        if let Some((d, key)) = self.dropout(mode, 0) {
            d.forward(x0, key, 0);
        }
        // transformer blocks
        for l in 0..cfg.layers {
            let (cur, next) = ws.blocks.split_at_mut(l + 1);
            let out = match next.first_mut() {
                Some(b) => &mut b.x,
                None => &mut ws.x_out,
            };
            self.block_forward(&idx.blocks[l], l, &mut cur[l], out, &ws.key_mask, mode);
        }
        // read out at the state tokens
        for r in 0..batch.rows {
            for s in 0..k {
                let src = state_token(r, s, t, p);
                ws.state_tok[(r * k + s) * h..(r * k + s + 1) * h]
                    .copy_from_slice(&ws.x_out[src * h..(src + 1) * h]);
            }
        }
        idx.ln_f.forward(
            params,
            &mut ws.lnf,
            &mut ws.lnf_mean,
            &mut ws.lnf_rstd,
            &ws.state_tok,
        );
        idx.predict_action.forward(params, &mut ws.preds, &ws.lnf);
        ws.preds.iter_mut().for_each(|v| *v = v.tanh());
        Ok(())
    }

    fn block_forward(
        &self,
        bp: &BlockParams,
        l: usize,
        a: &mut BlockActs<T>,
        out: &mut [T],
        key_mask: &[T],
        mode: Mode,
    ) {
        let params = &self.params;
        let site = 1 + 3 * l as u64;
        bp.ln_1.forward(
            params,
            &mut a.ln_1,
            &mut a.ln_1_mean,
            &mut a.ln_1_rstd,
            &a.x,
        );
        bp.qkv.forward(params, &mut a.qkv, &a.ln_1);
        self.attention().forward(
            &mut a.atty,
            &mut a.att,
            &mut a.att_drop,
            &a.qkv,
            key_mask,
            self.dropout(mode, site),
        );
        bp.proj.forward(params, &mut a.x_mid, &a.atty);
        if let Some((d, key)) = self.dropout(mode, site + 1) {
            d.forward(&mut a.x_mid, key, 0);
        }
        add_assign(&mut a.x_mid, &a.x);
        bp.ln_2.forward(
            params,
            &mut a.ln_2,
            &mut a.ln_2_mean,
            &mut a.ln_2_rstd,
            &a.x_mid,
        );
        bp.fc.forward(params, &mut a.fc, &a.ln_2);
        relu_forward(&mut a.fc);
        bp.fc_proj.forward(params, out, &a.fc);
        if let Some((d, key)) = self.dropout(mode, site + 2) {
            d.forward(out, key, 0);
        }
        add_assign(out, &a.x_mid);
    }

    /// Masked action MSE of the last forward against `batch.actions`; also seeds the backward
    /// pass (`ws.dpreds`). Returns the loss as `f64`.
    pub fn loss(&self, ws: &mut Workspace<T>, batch: &Batch<T>) -> f64 {
        masked_mse(
            &mut ws.dpreds,
            &ws.preds,
            &batch.actions,
            &batch.mask,
            self.config.act_dim,
        )
    }

    /// Backward pass after [`Self::forward`] and [`Self::loss`] with the same `batch` and `mode`;
    /// accumulates parameter gradients into `grads` (zero it first).
    pub fn backward(&self, ws: &mut Workspace<T>, batch: &Batch<T>, grads: &mut [T], mode: Mode) {
        let cfg = &self.config;
        let (h, k, t, p) = (
            cfg.hidden,
            cfg.context,
            cfg.seq_len(),
            cfg.prompt.prompt_tokens(),
        );
        let (params, idx) = (&self.params, &self.index);
        let nk = batch.rows * k;
        // head: pred = tanh(z) → dz = dpred·(1 − pred²)
        ws.dpreds
            .iter_mut()
            .zip(&ws.preds)
            .for_each(|(d, &y)| *d *= T::ONE - y * y);
        let dlnf = &mut ws.dbranch[..nk * h];
        idx.predict_action
            .backward(params, grads, Some(dlnf), &ws.dpreds, &ws.lnf);
        let dstate = &mut ws.datty[..nk * h];
        dstate.fill(T::ZERO);
        idx.ln_f.backward(
            params,
            grads,
            dstate,
            &ws.dbranch[..nk * h],
            &ws.state_tok,
            &ws.lnf_mean,
            &ws.lnf_rstd,
        );
        ws.dres.fill(T::ZERO);
        for r in 0..batch.rows {
            for s in 0..k {
                let dst = state_token(r, s, t, p);
                ws.dres[dst * h..(dst + 1) * h]
                    .copy_from_slice(&ws.datty[(r * k + s) * h..(r * k + s + 1) * h]);
            }
        }
        for l in (0..cfg.layers).rev() {
            self.block_backward(&idx.blocks[l], l, ws, grads, mode);
        }
        if let Some((d, key)) = self.dropout(mode, 0) {
            d.backward(&mut ws.dres, key, 0);
        }
        // trajectory tokens: gather their gradients, embed_ln backward, de-interleave
        let ntok = batch.rows * 3 * k;
        let dtok_ln = &mut ws.dbranch[..ntok * h];
        dtok_ln
            .par_chunks_mut(3 * k * h)
            .zip(ws.dres.par_chunks(t * h))
            .for_each(|(d, row)| d.copy_from_slice(&row[p * h..]));
        let dtok = &mut ws.datty[..ntok * h];
        dtok.fill(T::ZERO);
        idx.embed_ln.backward(
            params,
            grads,
            dtok,
            &ws.dbranch[..ntok * h],
            &ws.tok,
            &ws.tok_mean,
            &ws.tok_rstd,
        );
        deinterleave(&mut ws.emb, &ws.datty[..ntok * h], k, 3 * k, h);
        let inp = StepInputs {
            rtg: &batch.rtg,
            states: &batch.states,
            actions: &batch.actions,
            timesteps: &batch.timesteps,
        };
        embed_steps_backward(&idx.embed, params, grads, &ws.emb, &inp);
        prompt_backward(
            cfg,
            idx,
            params,
            grads,
            &mut ws.task_emb,
            &mut ws.prompt_emb,
            &ws.dres,
            batch,
        );
    }

    /// Backward of one block: `ws.dres` holds ∂L/∂(block output) on entry and ∂L/∂(block input)
    /// on exit.
    fn block_backward(
        &self,
        bp: &BlockParams,
        l: usize,
        ws: &mut Workspace<T>,
        grads: &mut [T],
        mode: Mode,
    ) {
        let params = &self.params;
        let site = 1 + 3 * l as u64;
        let a = &ws.blocks[l];
        // MLP branch — forward: out = x_mid + drop(fc_proj(relu(fc(ln_2(x_mid)))))
        ws.dbranch.copy_from_slice(&ws.dres);
        if let Some((d, key)) = self.dropout(mode, site + 2) {
            d.backward(&mut ws.dbranch, key, 0);
        }
        bp.fc_proj
            .backward(params, grads, Some(&mut ws.dfc), &ws.dbranch, &a.fc);
        relu_backward(&mut ws.dfc, &a.fc);
        bp.fc
            .backward(params, grads, Some(&mut ws.dbranch), &ws.dfc, &a.ln_2);
        bp.ln_2.backward(
            params,
            grads,
            &mut ws.dres,
            &ws.dbranch,
            &a.x_mid,
            &a.ln_2_mean,
            &a.ln_2_rstd,
        );
        // attention branch — forward: x_mid = x + drop(proj(attn(qkv(ln_1(x)))))
        ws.dbranch.copy_from_slice(&ws.dres);
        if let Some((d, key)) = self.dropout(mode, site + 1) {
            d.backward(&mut ws.dbranch, key, 0);
        }
        bp.proj
            .backward(params, grads, Some(&mut ws.datty), &ws.dbranch, &a.atty);
        self.attention().backward(
            &mut ws.dqkv,
            &mut ws.datt,
            &ws.datty,
            &a.qkv,
            &a.att,
            &a.att_drop,
            self.dropout(mode, site),
        );
        bp.qkv
            .backward(params, grads, Some(&mut ws.dbranch), &ws.dqkv, &a.ln_1);
        bp.ln_1.backward(
            params,
            grads,
            &mut ws.dres,
            &ws.dbranch,
            &a.x,
            &a.ln_1_mean,
            &a.ln_1_rstd,
        );
    }
}
