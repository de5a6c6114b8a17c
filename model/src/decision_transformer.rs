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
use crate::layers::{AttnDropout, CausalSelfAttention, Dropout, DropoutKey};
use crate::loss::masked_mse;
use crate::matmul::{col_sum_seq, gemm_atb_acc, gemm_rows, view};
use crate::params::{BlockParams, ParamIndex};
use crate::precision::Kernel;
use crate::prompt::{prompt_backward, prompt_forward};
use crate::scalar::Scalar;
use crate::tokens::{StepInputs, deinterleave, embed_steps, embed_steps_backward, interleave};
use crate::workspace::{BlockActs, Workspace};
use faer::Accum;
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
    /// The kernel of every linear and attention product ([`crate::Precision`]); f32 unless set.
    pub kernel: Kernel,
}

/// Sequences per parallel chunk of a block: about 512 tokens (the chunk's MLP activations stay
/// near L2 size while faer's `Par::Seq` GEMMs still run at full speed), at least two chunks once
/// there are 8 rows so both cores work at batch 16, and a multiple of 4 so every chunk's first
/// element offset is a multiple of 4 as [`Dropout`] masks require. A function of the shape only
/// (determinism).
fn chunk_seqs(rows: usize, t: usize) -> usize {
    let target = (512 / t.max(1)).max(4).div_ceil(4) * 4;
    let half = rows.div_ceil(2).div_ceil(4) * 4;
    target.min(half).max(4)
}

/// Contexts per task in [`DecisionTransformer::forward_last`]'s per-query tail; every GEMM there
/// has exactly this many rows (zero-padded).
pub(crate) const TAIL_ROWS: usize = 16;

/// Scratch elements per tail row: residual, attention output, `x_mid`, LN output (`H` each),
/// MLP hidden (`4H`), block output (`H`), head output (`A`), LN mean and rstd.
pub(crate) fn tail_width(h: usize, act: usize) -> usize {
    9 * h + act + 2
}

/// Rows `tok0..tok0 + rows` of a `[N × width]` buffer.
fn rows_of<T>(buf: &[T], tok0: usize, rows: usize, width: usize) -> &[T] {
    &buf[tok0 * width..(tok0 + rows) * width]
}

/// `x = drop(x) + resid` on one chunk whose first element is element `offset` of the site.
fn dropout_add<T: Scalar>(x: &mut [T], resid: &[T], drop: AttnDropout, offset: u64) {
    if let Some((d, key)) = drop {
        d.apply(x, key, offset);
    }
    for (v, &r) in x.iter_mut().zip(resid) {
        *v += r;
    }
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
            kernel: Kernel::F32,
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
            kernel: Kernel::F32,
        })
    }

    /// The model running its products on `kernel`.
    pub fn with_kernel(mut self, kernel: Kernel) -> Self {
        self.kernel = kernel;
        self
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
        self.trunk(ws, batch, mode, self.config.layers)?;
        let cfg = &self.config;
        let (h, k, t, p) = (
            cfg.hidden,
            cfg.context,
            cfg.seq_len(),
            cfg.prompt.prompt_tokens(),
        );
        let (params, idx) = (&self.params, &self.index);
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
        idx.predict_action
            .forward(self.kernel, params, &mut ws.preds, &ws.lnf);
        ws.preds.iter_mut().for_each(|v| *v = v.tanh());
        Ok(())
    }

    /// Evaluation forward computing only what [`crate::Policy::act`] returns: the action at each
    /// row's last state token, written to `ws.last_preds` (`[rows × A]`), equal to the last step
    /// of [`Self::forward`] in `Mode::Eval`. Causality makes the other positions of the last
    /// block dead code for that output: it needs keys and values of every token but attention,
    /// MLP and head for one query per row, which saves about a quarter of the FLOPs of a 3-layer
    /// model. The workspace's backward caches are left inconsistent (no backward may follow).
    pub fn forward_last(&self, ws: &mut Workspace<T>, batch: &Batch<T>) -> Result<()> {
        let cfg = &self.config;
        let last = cfg.layers - 1;
        self.trunk(ws, batch, Mode::Eval, last)?;
        let (h, k, t, p) = (
            cfg.hidden,
            cfg.context,
            cfg.seq_len(),
            cfg.prompt.prompt_tokens(),
        );
        let (params, idx) = (&self.params, &self.index);
        let (bp, attn) = (&idx.blocks[last], self.attention());
        let al = attn.att_len();
        let qi = state_token(0, k - 1, t, p);
        let a = &mut ws.blocks[last];
        bp.ln_1.forward(
            params,
            &mut a.ln_1,
            &mut a.ln_1_mean,
            &mut a.ln_1_rstd,
            &a.x,
        );
        bp.qkv.forward(self.kernel, params, &mut a.qkv, &a.ln_1);
        let w = |r: &std::ops::Range<usize>| &params[r.clone()];
        let kernel = self.kernel;
        let act = cfg.act_dim;
        let x: &[T] = &a.x;
        let (qkv, mask) = (&a.qkv, &ws.key_mask);
        ws.tail
            .par_chunks_mut(TAIL_ROWS * tail_width(h, act))
            .zip(ws.last_preds.par_chunks_mut(TAIL_ROWS * act))
            .zip(a.att.par_chunks_mut(TAIL_ROWS * al))
            .enumerate()
            .for_each(|(ci, ((slab, preds), att))| {
                let m = TAIL_ROWS * h;
                let (resid, rest) = slab.split_at_mut(m);
                let (atty, rest) = rest.split_at_mut(m);
                let (x_mid, rest) = rest.split_at_mut(m);
                let (ln, rest) = rest.split_at_mut(m);
                let (fc, rest) = rest.split_at_mut(4 * m);
                let (out, rest) = rest.split_at_mut(m);
                let (pred, rest) = rest.split_at_mut(TAIL_ROWS * act);
                let (mean, rstd) = rest.split_at_mut(TAIL_ROWS);
                // padding rows stay zero: every GEMM here has TAIL_ROWS rows, so a context's
                // result never depends on how many contexts share the call
                resid.fill(T::ZERO);
                atty.fill(T::ZERO);
                let real = preds.len() / act;
                for i in 0..real {
                    let r = ci * TAIL_ROWS + i;
                    let tok = r * t + qi;
                    resid[i * h..(i + 1) * h].copy_from_slice(&x[tok * h..(tok + 1) * h]);
                    attn.forward_query(
                        kernel,
                        &mut atty[i * h..(i + 1) * h],
                        &mut att[i * al..(i + 1) * al],
                        &qkv[r * t * 3 * h..(r + 1) * t * 3 * h],
                        &mask[r * t..(r + 1) * t],
                        qi,
                    );
                }
                bp.proj
                    .layer
                    .forward_rows(kernel, x_mid, atty, w(&bp.proj.w), w(&bp.proj.b));
                dropout_add(x_mid, resid, None, 0);
                let ln_2 = &bp.ln_2;
                ln_2.layer
                    .forward_rows(ln, mean, rstd, x_mid, w(&ln_2.w), w(&ln_2.b));
                bp.fc
                    .layer
                    .forward_rows(kernel, fc, ln, w(&bp.fc.w), w(&bp.fc.b));
                fc.iter_mut().for_each(|v| *v = v.max(T::ZERO));
                bp.fc_proj
                    .layer
                    .forward_rows(kernel, out, fc, w(&bp.fc_proj.w), w(&bp.fc_proj.b));
                dropout_add(out, x_mid, None, 0);
                let ln_f = &idx.ln_f;
                ln_f.layer
                    .forward_rows(ln, mean, rstd, out, w(&ln_f.w), w(&ln_f.b));
                let head = &idx.predict_action;
                head.layer
                    .forward_rows(kernel, pred, ln, w(&head.w), w(&head.b));
                for (o, &v) in preds.iter_mut().zip(pred.iter()) {
                    *o = v.tanh();
                }
            });
        Ok(())
    }

    /// Checks shapes, embeds the batch into `ws.blocks[0].x` and runs the first `layers` blocks
    /// (block `l` writes block `l + 1`'s input, the last one `ws.x_out`).
    fn trunk(
        &self,
        ws: &mut Workspace<T>,
        batch: &Batch<T>,
        mode: Mode,
        layers: usize,
    ) -> Result<()> {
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
        embed_steps(self.kernel, &idx.embed, params, &mut ws.emb, &inp);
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
            self.kernel,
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
        for l in 0..layers {
            let (cur, next) = ws.blocks.split_at_mut(l + 1);
            let out = match next.first_mut() {
                Some(b) => &mut b.x,
                None => &mut ws.x_out,
            };
            self.block_forward(&idx.blocks[l], l, &mut cur[l], out, &ws.key_mask, mode);
        }
        Ok(())
    }

    /// One pre-LN block, fused: each rayon task takes a chunk of whole sequences
    /// ([`chunk_seqs`]) through LN → qkv → attention → proj → dropout → residual → LN → fc → ReLU →
    /// fc_proj → dropout → residual with `Par::Seq` GEMMs, so each layer is one parallel region
    /// and the chunk's activations stay in cache between the steps.
    fn block_forward(
        &self,
        bp: &BlockParams,
        l: usize,
        a: &mut BlockActs<T>,
        out: &mut [T],
        key_mask: &[T],
        mode: Mode,
    ) {
        let (h, t) = (self.config.hidden, self.config.seq_len());
        let attn = self.attention();
        let al = attn.att_len();
        let spc = chunk_seqs(key_mask.len() / t, t);
        let n = spc * t;
        let site = 1 + 3 * l as u64;
        let (drop_att, drop_proj, drop_mlp) = (
            self.dropout(mode, site),
            self.dropout(mode, site + 1),
            self.dropout(mode, site + 2),
        );
        let w = |r: &std::ops::Range<usize>| &self.params[r.clone()];
        let kernel = self.kernel;
        let BlockActs {
            x,
            ln_1,
            ln_1_mean,
            ln_1_rstd,
            qkv,
            att,
            att_drop,
            atty,
            x_mid,
            ln_2,
            ln_2_mean,
            ln_2_rstd,
            fc,
        } = a;
        let x: &[T] = x;
        ln_1.par_chunks_mut(n * h)
            .zip(ln_1_mean.par_chunks_mut(n).zip(ln_1_rstd.par_chunks_mut(n)))
            .zip(qkv.par_chunks_mut(n * 3 * h))
            .zip(
                att.par_chunks_mut(spc * al)
                    .zip(att_drop.par_chunks_mut(spc * al)),
            )
            .zip(atty.par_chunks_mut(n * h).zip(x_mid.par_chunks_mut(n * h)))
            .zip(ln_2.par_chunks_mut(n * h))
            .zip(ln_2_mean.par_chunks_mut(n).zip(ln_2_rstd.par_chunks_mut(n)))
            .zip(fc.par_chunks_mut(n * 4 * h).zip(out.par_chunks_mut(n * h)))
            .enumerate()
            .for_each(
                |(
                    ci,
                    (
                        (
                            (((((ln_1, (m1, r1)), qkv), (att, att_drop)), (atty, x_mid)), ln_2),
                            (m2, r2),
                        ),
                        (fc, out),
                    ),
                )| {
                    let tok0 = ci * n;
                    let rows = m1.len();
                    let xs = &x[tok0 * h..(tok0 + rows) * h];
                    let mask = &key_mask[tok0..tok0 + rows];
                    let off = (tok0 * h) as u64;
                    bp.ln_1
                        .layer
                        .forward_rows(ln_1, m1, r1, xs, w(&bp.ln_1.w), w(&bp.ln_1.b));
                    bp.qkv
                        .layer
                        .forward_rows(kernel, qkv, ln_1, w(&bp.qkv.w), w(&bp.qkv.b));
                    for s in 0..rows / t {
                        attn.forward_seq(
                            kernel,
                            &mut atty[s * t * h..(s + 1) * t * h],
                            &mut att[s * al..(s + 1) * al],
                            &mut att_drop[s * al..(s + 1) * al],
                            &qkv[s * t * 3 * h..(s + 1) * t * 3 * h],
                            &mask[s * t..(s + 1) * t],
                            drop_att,
                            ci * spc + s,
                        );
                    }
                    bp.proj
                        .layer
                        .forward_rows(kernel, x_mid, atty, w(&bp.proj.w), w(&bp.proj.b));
                    dropout_add(x_mid, xs, drop_proj, off);
                    bp.ln_2
                        .layer
                        .forward_rows(ln_2, m2, r2, x_mid, w(&bp.ln_2.w), w(&bp.ln_2.b));
                    let fc_w = view(w(&bp.fc.w), 4 * h, h).transpose();
                    gemm_rows(kernel, fc, Accum::Replace, ln_2, fc_w);
                    for row in fc.chunks_exact_mut(4 * h) {
                        for (v, &b) in row.iter_mut().zip(w(&bp.fc.b)) {
                            *v = (*v + b).max(T::ZERO);
                        }
                    }
                    bp.fc_proj.layer.forward_rows(
                        kernel,
                        out,
                        fc,
                        w(&bp.fc_proj.w),
                        w(&bp.fc_proj.b),
                    );
                    dropout_add(out, x_mid, drop_mlp, off);
                },
            );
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
            .backward(self.kernel, params, grads, Some(dlnf), &ws.dpreds, &ws.lnf);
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
        embed_steps_backward(self.kernel, &idx.embed, params, grads, &ws.emb, &inp);
        prompt_backward(
            self.kernel,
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
    /// on exit. Input gradients, softmax backward and LayerNorm backward run fused per chunk of
    /// sequences (as [`Self::block_forward`]); bias and LayerNorm parameter gradients are
    /// per-chunk partials added in chunk order; the four weight gradients `dW += dYᵀ·X` follow
    /// as whole-batch GEMMs over the kept `dY` buffers.
    fn block_backward(
        &self,
        bp: &BlockParams,
        l: usize,
        ws: &mut Workspace<T>,
        grads: &mut [T],
        mode: Mode,
    ) {
        let (h, t) = (self.config.hidden, self.config.seq_len());
        let attn = self.attention();
        let al = attn.att_len();
        let spc = chunk_seqs(ws.rows, t);
        let n = spc * t;
        let site = 1 + 3 * l as u64;
        let (drop_att, drop_proj, drop_mlp) = (
            self.dropout(mode, site),
            self.dropout(mode, site + 1),
            self.dropout(mode, site + 2),
        );
        let w = |r: &std::ops::Range<usize>| &self.params[r.clone()];
        let kernel = self.kernel;
        let a = &ws.blocks[l];
        // partial layout: ln_1 (w, b) | qkv.b | proj.b | ln_2 (w, b) | fc.b | fc_proj.b
        let part_len = 13 * h;
        let partials: Vec<Vec<T>> = ws
            .dres
            .par_chunks_mut(n * h)
            .zip(
                ws.dmlp
                    .par_chunks_mut(n * h)
                    .zip(ws.dattn.par_chunks_mut(n * h)),
            )
            .zip(
                ws.dbranch
                    .par_chunks_mut(n * h)
                    .zip(ws.datty.par_chunks_mut(n * h)),
            )
            .zip(
                ws.dqkv
                    .par_chunks_mut(n * 3 * h)
                    .zip(ws.datt.par_chunks_mut(spc * al)),
            )
            .zip(ws.dfc.par_chunks_mut(n * 4 * h))
            .enumerate()
            .map(
                |(ci, ((((dres, (dmlp, dattn)), (dln, datty)), (dqkv, datt)), dfc))| {
                    let tok0 = ci * n;
                    let rows = dres.len() / h;
                    let off = (tok0 * h) as u64;
                    let mut part = vec![T::ZERO; part_len];
                    let (p_ln1, rest) = part.split_at_mut(2 * h);
                    let (p_qkv, rest) = rest.split_at_mut(3 * h);
                    let (p_proj, rest) = rest.split_at_mut(h);
                    let (p_ln2, rest) = rest.split_at_mut(2 * h);
                    let (p_fc, p_fc_proj) = rest.split_at_mut(4 * h);
                    // MLP branch — forward: out = x_mid + drop(fc_proj(relu(fc(ln_2(x_mid)))))
                    match drop_mlp {
                        Some((d, key)) => d.apply_from(dmlp, dres, key, off),
                        None => dmlp.copy_from_slice(dres),
                    }
                    col_sum_seq(p_fc_proj, dmlp, h);
                    bp.fc_proj
                        .layer
                        .input_grad_rows(kernel, dfc, dmlp, w(&bp.fc_proj.w));
                    // an unconditional select: a conditional store does not vectorise
                    for (d, &y) in dfc.iter_mut().zip(rows_of(&a.fc, tok0, rows, 4 * h)) {
                        *d = if y > T::ZERO { *d } else { T::ZERO };
                    }
                    col_sum_seq(p_fc, dfc, 4 * h);
                    bp.fc.layer.input_grad_rows(kernel, dln, dfc, w(&bp.fc.w));
                    let (pw, pb) = p_ln2.split_at_mut(h);
                    bp.ln_2.layer.backward_rows(
                        dres,
                        pw,
                        pb,
                        dln,
                        rows_of(&a.x_mid, tok0, rows, h),
                        w(&bp.ln_2.w),
                        rows_of(&a.ln_2_mean, tok0, rows, 1),
                        rows_of(&a.ln_2_rstd, tok0, rows, 1),
                    );
                    // attention branch — forward: x_mid = x + drop(proj(attn(qkv(ln_1(x)))))
                    match drop_proj {
                        Some((d, key)) => d.apply_from(dattn, dres, key, off),
                        None => dattn.copy_from_slice(dres),
                    }
                    col_sum_seq(p_proj, dattn, h);
                    bp.proj
                        .layer
                        .input_grad_rows(kernel, datty, dattn, w(&bp.proj.w));
                    let (qkv, att) = (rows_of(&a.qkv, tok0, rows, 3 * h), &a.att[ci * spc * al..]);
                    let att_drop = &a.att_drop[ci * spc * al..];
                    for s in 0..rows / t {
                        let (sq, sa) = (s * t * 3 * h..(s + 1) * t * 3 * h, s * al..(s + 1) * al);
                        attn.backward_seq(
                            kernel,
                            &mut dqkv[sq.clone()],
                            &mut datt[sa.clone()],
                            &datty[s * t * h..(s + 1) * t * h],
                            &qkv[sq],
                            &att[sa.clone()],
                            &att_drop[sa],
                            drop_att,
                            ci * spc + s,
                        );
                    }
                    col_sum_seq(p_qkv, dqkv, 3 * h);
                    bp.qkv
                        .layer
                        .input_grad_rows(kernel, dln, dqkv, w(&bp.qkv.w));
                    let (pw, pb) = p_ln1.split_at_mut(h);
                    bp.ln_1.layer.backward_rows(
                        dres,
                        pw,
                        pb,
                        dln,
                        rows_of(&a.x, tok0, rows, h),
                        w(&bp.ln_1.w),
                        rows_of(&a.ln_1_mean, tok0, rows, 1),
                        rows_of(&a.ln_1_rstd, tok0, rows, 1),
                    );
                    part
                },
            )
            .collect();
        let targets = [
            &bp.ln_1.w,
            &bp.ln_1.b,
            &bp.qkv.b,
            &bp.proj.b,
            &bp.ln_2.w,
            &bp.ln_2.b,
            &bp.fc.b,
            &bp.fc_proj.b,
        ];
        for part in &partials {
            let mut at = 0;
            for r in targets {
                for (g, &p) in grads[r.clone()].iter_mut().zip(&part[at..at + r.len()]) {
                    *g += p;
                }
                at += r.len();
            }
        }
        let nt = ws.rows * t;
        gemm_atb_acc(
            kernel,
            &mut grads[bp.fc_proj.w.clone()],
            &ws.dmlp,
            &a.fc,
            nt,
            h,
            4 * h,
        );
        gemm_atb_acc(
            kernel,
            &mut grads[bp.fc.w.clone()],
            &ws.dfc,
            &a.ln_2,
            nt,
            4 * h,
            h,
        );
        gemm_atb_acc(
            kernel,
            &mut grads[bp.proj.w.clone()],
            &ws.dattn,
            &a.atty,
            nt,
            h,
            h,
        );
        gemm_atb_acc(
            kernel,
            &mut grads[bp.qkv.w.clone()],
            &ws.dqkv,
            &a.ln_1,
            nt,
            3 * h,
            h,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PromptKind;
    use crate::synthetic::synthetic_batch;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn forward_last_equals_the_last_step_of_forward() {
        let cases = [PromptKind::Dt, PromptKind::TaskLearnedDt { tokens: 2 }]
            .into_iter()
            .flat_map(|kind| [Kernel::F32, Kernel::Bf16Portable].map(|k| (kind, k)));
        for (kind, kernel) in cases {
            for layers in [1, 2] {
                let cfg = ModelConfig::new(3, 2, 2)
                    .hidden(8)
                    .layers(layers)
                    .heads(2)
                    .context(4)
                    .max_ep_len(40)
                    .prompt(kind);
                let mut rng = ChaCha8Rng::seed_from_u64(3);
                let model = DecisionTransformer::<f64>::new(cfg.clone(), &mut rng)
                    .unwrap()
                    .with_kernel(kernel);
                let batch = synthetic_batch(&cfg, 9, 3, &mut rng).cast::<f64>();
                let mut ws = Workspace::new(&cfg, 9);
                model.forward(&mut ws, &batch, Mode::Eval).unwrap();
                let (k, a) = (cfg.context, cfg.act_dim);
                let want: Vec<f64> = (0..9)
                    .flat_map(|r| ws.preds[((r + 1) * k - 1) * a..(r + 1) * k * a].to_vec())
                    .collect();
                model.forward_last(&mut ws, &batch).unwrap();
                for (g, w) in ws.last_preds.iter().zip(&want) {
                    assert!(
                        (g - w).abs() < 1e-12,
                        "{kind:?} {kernel:?} L={layers}: {g} vs {w}"
                    );
                }
            }
        }
    }

    /// Mixed precision changes the paper-size model's actions and gradients by about bf16's
    /// resolution (2⁻⁸ relative), not more, and does change them: predictions within 0.02 of
    /// f32's, the gradient within 1 % of f32's in norm and cosine > 0.999 (measured: 0.006, 4e-6
    /// and 0.99997).
    #[test]
    fn bf16_predictions_and_gradients_stay_near_f32() {
        let cfg = ModelConfig::new(20, 6, 1).prompt(PromptKind::TaskLearnedDt { tokens: 5 });
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let f32_model = DecisionTransformer::<f32>::new(cfg.clone(), &mut rng).unwrap();
        let batch = synthetic_batch(&cfg, 16, 3, &mut rng);
        let mode = Mode::Train { seed: 1, step: 0 };
        let run = |model: &DecisionTransformer<f32>| {
            let mut ws = Workspace::new(&cfg, 16);
            model.forward(&mut ws, &batch, mode).unwrap();
            model.loss(&mut ws, &batch);
            let mut grads = vec![0.0f32; model.params.len()];
            model.backward(&mut ws, &batch, &mut grads, mode);
            (ws.preds.clone(), grads)
        };
        let (p32, g32) = run(&f32_model);
        let (p16, g16) = run(&f32_model.clone().with_kernel(Kernel::Bf16Portable));
        let max_diff = p32
            .iter()
            .zip(&p16)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(max_diff > 0.0 && max_diff < 0.02, "max |Δpred| {max_diff}");
        let dot =
            |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| f64::from(x * y)).sum::<f64>();
        let (n32, n16) = (dot(&g32, &g32).sqrt(), dot(&g16, &g16).sqrt());
        let cosine = dot(&g32, &g16) / (n32 * n16);
        assert!(cosine > 0.999, "gradient cosine {cosine}");
        assert!(
            (n16 / n32 - 1.0).abs() < 0.01,
            "gradient norms {n32} vs {n16}"
        );
    }
}
