"""PyTorch side of mpdt's DT parity check: loss and gradients of a reference Decision Transformer.

Usage: python torch_dt.py JOB.json OUT.json

The job names three kinds of file written by the Rust test (tests/xcheck/main.rs):
  "checkpoint" -- an mpdt checkpoint.safetensors: the weights under their dotted names and the
                  model config (JSON) in the metadata
  "batch"      -- a JSON batch: flat row-major buffers as in mpdt's `Batch` (states, actions,
                  rtg, timesteps, mask, task and, for trajectory-dt, a prompt segment)
  "grads"      -- {label: path} of safetensors files (F64) with mpdt's gradients for that
                  batch, under the same names as the weights

The model below is a PyTorch Decision Transformer with the architecture of the kzl DT as the
minimalist-prompt paper's code uses it: embeddings
R/s/a + timestep table, interleave, embed_ln, a prompt in front (not LayerNormed), GPT-2 pre-LN
blocks with causal and padding masks as HF GPT-2 applies them (`where(causal, w, -1e4)`, then
`(1 - mask) * -1e4` added), ln_f, tanh action head read at the state tokens, and the masked MSE
of kzl's trainer. Its parameter names are mpdt's, so `load_state_dict(strict=True)` checks that
both sides have the same tensors with the same shapes. It runs in float64 in eval mode (dropout
off), so its loss and gradients are the reference the f32 and f64 Rust models are compared with.

The answer: {"loss": float, "grads": {label: {tensor name: [|g_label - g_torch|, |g_torch|]}}}
(Euclidean norms per tensor); the Rust test turns them into relative differences.
"""

import json
import math
import sys

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

MASK_VALUE = -1e4  # HF GPT-2 `masked_bias` and kzl's padding offset
LN_EPS = 1e-5  # HF GPT-2 `layer_norm_epsilon`


DTYPES = {"F32": "<f4", "F64": "<f8"}  # safetensors dtype tags of mpdt's weights and gradients


def read_safetensors(path):
    """The tensors (numpy arrays by name) and the metadata of a safetensors file.

    The format: an 8-byte little-endian header length, a JSON header mapping each name to its
    dtype, shape and byte range in the data that follows, and an optional `__metadata__` map.
    """
    with open(path, "rb") as f:
        n = int.from_bytes(f.read(8), "little")
        header = json.loads(f.read(n))
        data = f.read()
    meta = header.pop("__metadata__", {})
    tensors = {}
    for name, info in header.items():
        start, end = info["data_offsets"]
        dtype = DTYPES[info["dtype"]]
        tensors[name] = np.frombuffer(data[start:end], dtype=dtype).reshape(info["shape"])
    return tensors, meta


class TokenEmbed(nn.Module):
    """Return, state and action embeddings plus a timestep table, summed per token type."""

    def __init__(self, cfg):
        super().__init__()
        h = cfg["hidden"]
        self.embed_timestep = nn.Embedding(cfg["max_ep_len"], h)
        self.embed_return = nn.Linear(1, h)
        self.embed_state = nn.Linear(cfg["state_dim"], h)
        self.embed_action = nn.Linear(cfg["act_dim"], h)

    def forward(self, rtg, states, actions, timesteps):
        """Token embeddings [B, 3 * steps, H], interleaved as (R_1, s_1, a_1, R_2, ...)."""
        t = self.embed_timestep(timesteps)
        parts = (self.embed_return(rtg) + t, self.embed_state(states) + t,
                 self.embed_action(actions) + t)
        b, steps, h = t.shape
        return torch.stack(parts, dim=2).reshape(b, 3 * steps, h)


class Attention(nn.Module):
    """Multi-head causal self-attention with GPT-2's masking, fused q|k|v projection."""

    def __init__(self, h, heads, pdrop):
        super().__init__()
        self.qkv = nn.Linear(h, 3 * h)
        self.proj = nn.Linear(h, h)
        self.attn_drop = nn.Dropout(pdrop)
        self.h, self.heads = h, heads

    def forward(self, x, key_mask):
        b, t, h = x.shape
        d = h // self.heads
        q, k, v = (z.reshape(b, t, self.heads, d).transpose(1, 2)
                   for z in self.qkv(x).split(h, dim=2))
        w = q @ k.transpose(-1, -2) / math.sqrt(d)
        causal = torch.tril(torch.ones(t, t, dtype=torch.bool))
        w = torch.where(causal, w, torch.tensor(MASK_VALUE, dtype=w.dtype))
        w = w + (1.0 - key_mask)[:, None, None, :] * MASK_VALUE
        w = self.attn_drop(torch.softmax(w, dim=-1))
        return self.proj((w @ v).transpose(1, 2).reshape(b, t, h))


class Mlp(nn.Module):
    """Linear(H -> 4H), ReLU, Linear(4H -> H)."""

    def __init__(self, h):
        super().__init__()
        self.fc = nn.Linear(h, 4 * h)
        self.proj = nn.Linear(4 * h, h)

    def forward(self, x):
        return self.proj(F.relu(self.fc(x)))


class Block(nn.Module):
    """GPT-2 pre-LN block: x += drop(attn(ln_1 x)); x += drop(mlp(ln_2 x))."""

    def __init__(self, h, heads, pdrop):
        super().__init__()
        self.ln_1 = nn.LayerNorm(h, eps=LN_EPS)
        self.attn = Attention(h, heads, pdrop)
        self.ln_2 = nn.LayerNorm(h, eps=LN_EPS)
        self.mlp = Mlp(h)
        self.resid_drop = nn.Dropout(pdrop)
        self.mlp_drop = nn.Dropout(pdrop)

    def forward(self, x, key_mask):
        x = x + self.resid_drop(self.attn(self.ln_1(x), key_mask))
        return x + self.mlp_drop(self.mlp(self.ln_2(x)))


class DecisionTransformer(nn.Module):
    """The DT with mpdt's prompt kinds `dt`, `task-dt`, `task-learned-dt`, `pure-learned-dt`,
    `trajectory-dt`; `cfg` is mpdt's ModelConfig as JSON."""

    def __init__(self, cfg):
        super().__init__()
        h = cfg["hidden"]
        self.cfg, self.method = cfg, cfg["prompt"]["method"]
        self.embed = TokenEmbed(cfg)
        self.embed_ln = nn.LayerNorm(h, eps=LN_EPS)
        if self.method in ("task-dt", "task-learned-dt"):
            self.embed_task = nn.Linear(cfg["task_dim"], h)
        if self.method in ("task-learned-dt", "pure-learned-dt"):
            n = cfg["prompt"]["tokens"]
            self.prompt_z = nn.ParameterDict(
                {kind: nn.Parameter(torch.zeros(n, h)) for kind in ("return", "state", "action")})
        if self.method == "trajectory-dt":
            self.prompt_embed = TokenEmbed(cfg)
        self.drop = nn.Dropout(cfg["dropout"])
        self.blocks = nn.ModuleList(
            [Block(h, cfg["heads"], cfg["dropout"]) for _ in range(cfg["layers"])])
        self.ln_f = nn.LayerNorm(h, eps=LN_EPS)
        self.predict_action = nn.Linear(h, cfg["act_dim"])

    def state_dict_names(self):
        """mpdt's tensor name for every parameter name of this module."""
        rename = {}
        for name, _ in self.named_parameters():
            ours = name.removeprefix("embed.")
            ours = ours.replace("prompt_embed.embed_", "prompt_embed_")
            rename[name] = ours
        return rename

    def prompt(self, batch, b):
        """The prompt tokens [B, P, H] and their key mask [B, P] (None for `dt`)."""
        if self.method == "dt":
            return None, None
        if self.method == "trajectory-dt":
            p = batch["prompt"]
            tokens = self.prompt_embed(p["rtg"], p["states"], p["actions"], p["timesteps"])
            return tokens, p["mask"].repeat_interleave(3, dim=1)
        groups = []
        for kind in ("return", "state", "action"):
            if self.method != "pure-learned-dt":
                groups.append(self.embed_task(batch["task"]).unsqueeze(1))
            if self.method != "task-dt":
                groups.append(self.prompt_z[kind].expand(b, -1, -1))
        tokens = torch.cat(groups, dim=1)
        return tokens, torch.ones(b, tokens.shape[1], dtype=tokens.dtype)

    def forward(self, batch):
        """Predicted actions [B, K, A] at the state tokens of the K steps."""
        b = batch["states"].shape[0]
        x = self.embed_ln(self.embed(batch["rtg"], batch["states"], batch["actions"],
                                     batch["timesteps"]))
        key_mask = batch["mask"].repeat_interleave(3, dim=1)
        tokens, mask = self.prompt(batch, b)
        p = 0
        if tokens is not None:
            p = tokens.shape[1]
            x = torch.cat([tokens, x], dim=1)
            key_mask = torch.cat([mask, key_mask], dim=1)
        x = self.drop(x)
        for block in self.blocks:
            x = block(x, key_mask)
        return torch.tanh(self.predict_action(self.ln_f(x[:, p + 1::3])))


def load_batch(path, cfg):
    """The JSON batch as float64 / int64 tensors shaped [B, steps, ...]."""
    with open(path) as f:
        raw = json.load(f)
    b, k = raw["rows"], cfg["context"]

    def shaped(part, steps):
        return {
            "states": torch.tensor(part["states"], dtype=torch.float64).reshape(b, steps, -1),
            "actions": torch.tensor(part["actions"], dtype=torch.float64).reshape(b, steps, -1),
            "rtg": torch.tensor(part["rtg"], dtype=torch.float64).reshape(b, steps, 1),
            "timesteps": torch.tensor(part["timesteps"], dtype=torch.int64).reshape(b, steps),
            "mask": torch.tensor(part["mask"], dtype=torch.float64).reshape(b, steps),
        }

    batch = shaped(raw, k)
    if raw["task"]:
        batch["task"] = torch.tensor(raw["task"], dtype=torch.float64).reshape(b, -1)
    if raw["prompt"] is not None:
        batch["prompt"] = shaped(raw["prompt"], raw["prompt"]["steps"])
    return batch


def main(job_path, out_path):
    with open(job_path) as f:
        job = json.load(f)
    weights, meta = read_safetensors(job["checkpoint"])
    cfg = json.loads(meta["model_config"])
    model = DecisionTransformer(cfg).double()
    rename = model.state_dict_names()
    model.load_state_dict(
        {ours: torch.from_numpy(weights[theirs].astype(np.float64))
         for ours, theirs in rename.items()},
        strict=True)
    model.eval()
    batch = load_batch(job["batch"], cfg)
    pred = model(batch)
    valid = batch["mask"].reshape(-1) > 0
    a = cfg["act_dim"]
    loss = F.mse_loss(pred.reshape(-1, a)[valid], batch["actions"].reshape(-1, a)[valid])
    loss.backward()
    ours = {rename[n]: p.grad.numpy() for n, p in model.named_parameters()}
    grads = {}
    for label, path in job["grads"].items():
        theirs, _ = read_safetensors(path)
        assert theirs.keys() == ours.keys(), sorted(set(theirs) ^ set(ours))
        grads[label] = {n: [float(np.linalg.norm(theirs[n].astype(np.float64) - g)),
                            float(np.linalg.norm(g))] for n, g in ours.items()}
    with open(out_path, "w") as f:
        json.dump({"loss": loss.item(), "grads": grads}, f)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
