"""mpdt's Decision Transformer in PyTorch: load any mpdt `checkpoint.safetensors` and act as
mpdt's evaluation does.

    import sys; sys.path.insert(0, "python")      # from the repository root
    import mpdt_torch
    policy = mpdt_torch.load("runs/tl-s1/checkpoint.safetensors")
    actions = policy.act([{"states": s, "actions": a, "rtg": r, "timesteps": t, "task": c}])

A context is one episode's history as mpdt's `model::Context` holds it: raw observations
`states` [n, S], the actions so far plus a placeholder for the current step `actions` [n, A],
raw (unscaled) returns-to-go `rtg` [n], `timesteps` [n], the task parameter `task` [C]
(Task-DT and Task-Learned-DT) and, for Trajectory-DT, a `prompt` dict in the model's input
space (normalised states, scaled returns-to-go, as mpdt samples it: `states` [P, S], `actions`
[P, A], `rtg` [P], `timesteps` [P], `mask` [P]). `Policy.act` keeps the last K steps, left-pads
shorter contexts with zeros (mask 0), normalises the states by the checkpoint's training
statistics, divides the returns-to-go by its `rtg_scale`, clips timesteps to `max_ep_len - 1`,
runs the model in eval mode (dropout off) and returns the action at each context's last state
token, [contexts, A], as `model::Policy::act` does. The cross-check
(`cargo test --features xcheck`) compares the two on a batch, and its DT parity check computes
the reference loss and gradients with this model.

The architecture is the kzl Decision Transformer as the minimalist-prompt paper's code uses it:
R/s/a embeddings plus a timestep table, interleaved tokens, embed_ln, the prompt tokens in front
(not LayerNormed), GPT-2 pre-LN blocks with causal and padding masks as HF GPT-2 applies them
(`where(causal, w, -1e4)`, then `(1 - mask) * -1e4` added), ln_f and a tanh action head read at
the state tokens. Parameter names are mpdt's, so loading is `load_state_dict(strict=True)`.

Needs torch, numpy and safetensors (`pip install torch safetensors`).
"""

import json
import math

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
from safetensors import safe_open

MASK_VALUE = -1e4  # HF GPT-2 `masked_bias` and kzl's padding offset
LN_EPS = 1e-5  # HF GPT-2 `layer_norm_epsilon`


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


class Policy:
    """A loaded checkpoint ready to act: the model, the state statistics and the RTG scale."""

    def __init__(self, model, mean, std, rtg_scale):
        self.model, self.mean, self.std, self.rtg_scale = model, mean, std, rtg_scale
        self.cfg = model.cfg
        self.dtype = next(model.parameters()).dtype

    def act(self, contexts):
        """The action at the last step of each context, as a [contexts, A] numpy array."""
        cfg, dt = self.cfg, self.dtype
        k, s, a = cfg["context"], cfg["state_dim"], cfg["act_dim"]
        b = len(contexts)
        states = torch.zeros(b, k, s, dtype=dt)
        actions = torch.zeros(b, k, a, dtype=dt)
        rtg = torch.zeros(b, k, 1, dtype=dt)
        timesteps = torch.zeros(b, k, dtype=torch.int64)
        mask = torch.zeros(b, k, dtype=dt)
        tasks, prompts = [], []
        for r, ctx in enumerate(contexts):
            st = np.asarray(ctx["states"], dtype=np.float64).reshape(-1, s)
            n_all = st.shape[0]
            n = min(n_all, k)
            pad = k - n
            keep = slice(n_all - n, n_all)
            states[r, pad:] = torch.from_numpy((st[keep] - self.mean) / self.std).to(dt)
            act = np.asarray(ctx["actions"], dtype=np.float64).reshape(-1, a)
            actions[r, pad:] = torch.from_numpy(act[keep]).to(dt)
            ret = np.asarray(ctx["rtg"], dtype=np.float64).reshape(-1)
            rtg[r, pad:, 0] = torch.from_numpy(ret[keep] / self.rtg_scale).to(dt)
            ts = np.minimum(np.asarray(ctx["timesteps"], dtype=np.int64).reshape(-1),
                            cfg["max_ep_len"] - 1)
            timesteps[r, pad:] = torch.from_numpy(ts[keep])
            mask[r, pad:] = 1.0
            if "task" in ctx:
                tasks.append(np.asarray(ctx["task"], dtype=np.float64).reshape(-1))
            if "prompt" in ctx:
                prompts.append(ctx["prompt"])
        batch = {"states": states, "actions": actions, "rtg": rtg, "timesteps": timesteps,
                 "mask": mask}
        if self.model.method in ("task-dt", "task-learned-dt"):
            if len(tasks) != b:
                raise ValueError(f"{self.model.method} needs a task parameter in every context")
            batch["task"] = torch.tensor(np.stack(tasks), dtype=dt)
        if self.model.method == "trajectory-dt":
            if len(prompts) != b:
                raise ValueError("trajectory-dt needs a prompt in every context")
            batch["prompt"] = {
                key: torch.tensor(np.stack([np.asarray(p[key]) for p in prompts]),
                                  dtype=torch.int64 if key == "timesteps" else dt)
                for key in ("states", "actions", "rtg", "timesteps", "mask")}
            batch["prompt"]["rtg"] = batch["prompt"]["rtg"].reshape(b, -1, 1)
            batch["prompt"]["states"] = batch["prompt"]["states"].reshape(b, -1, s)
            batch["prompt"]["actions"] = batch["prompt"]["actions"].reshape(b, -1, a)
        with torch.no_grad():
            return self.model(batch)[:, -1].numpy()


def load(path, dtype=torch.float32):
    """The model and policy of an mpdt checkpoint, its weights cast to `dtype`, in eval mode.

    The checkpoint's metadata holds the model config (`model_config`, JSON) and `rtg_scale`;
    its tensors the weights under mpdt's names and the training state statistics
    (`state_stats.mean`, `state_stats.std`). Optimiser moments are not read.
    """
    with safe_open(str(path), framework="np") as f:
        meta = f.metadata()
        if meta.get("format") != "mpdt-dt":
            raise ValueError(f"{path}: not an mpdt DT checkpoint (format {meta.get('format')!r})")
        cfg = json.loads(meta["model_config"])
        model = DecisionTransformer(cfg).to(dtype)
        rename = model.state_dict_names()
        weights = {ours: torch.from_numpy(f.get_tensor(theirs)).to(dtype)
                   for ours, theirs in rename.items()}
        mean = f.get_tensor("state_stats.mean").astype(np.float64)
        std = f.get_tensor("state_stats.std").astype(np.float64)
    model.load_state_dict(weights, strict=True)
    model.eval()
    return Policy(model, mean, std, float(meta["rtg_scale"]))
