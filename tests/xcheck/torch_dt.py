"""PyTorch side of mpdt's DT parity check: loss and gradients of a reference Decision Transformer.

Usage: python torch_dt.py JOB.json OUT.json

The job names three kinds of file written by the Rust test (tests/xcheck/main.rs):
  "checkpoint" -- an mpdt checkpoint.safetensors: the weights under their dotted names and the
                  model config (JSON) in the metadata
  "batch"      -- a JSON batch: flat row-major buffers as in mpdt's `Batch` (states, actions,
                  rtg, timesteps, mask, task and, for trajectory-dt, a prompt segment)
  "grads"      -- {label: path} of safetensors files (F64) with mpdt's gradients for that
                  batch, under the same names as the weights

The model is python/mpdt_torch.py's PyTorch Decision Transformer (the kzl DT as the
minimalist-prompt paper's code uses it, parameters under mpdt's names, so
`load_state_dict(strict=True)` checks that both sides have the same tensors with the same
shapes), with the masked MSE of kzl's trainer. It runs in float64 in eval mode (dropout off), so
its loss and gradients are the reference the f32 and f64 Rust models are compared with.

A job with "act" instead of "grads" names a JSON list of raw contexts (python/mpdt_torch.py's
format); the answer is then {"f32": [[actions]], "f64": [[actions]]} from `mpdt_torch.load`.

The answer: {"loss": float, "grads": {label: {tensor name: [|g_label - g_torch|, |g_torch|]}}}
(Euclidean norms per tensor); the Rust test turns them into relative differences.
"""

import json
import sys
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

# the model is the documented module python/mpdt_torch.py
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "python"))
import mpdt_torch  # noqa: E402
from safetensors.numpy import load_file  # noqa: E402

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


def act(job):
    """mpdt_torch's actions on the job's contexts, from the checkpoint in float32 and float64."""
    with open(job["act"]) as f:
        contexts = json.load(f)
    return {name: mpdt_torch.load(job["checkpoint"], dtype).act(contexts).tolist()
            for name, dtype in (("f32", torch.float32), ("f64", torch.float64))}


def main(job_path, out_path):
    with open(job_path) as f:
        job = json.load(f)
    if "act" in job:
        with open(out_path, "w") as f:
            json.dump(act(job), f)
        return
    model = mpdt_torch.load(job["checkpoint"], torch.float64).model
    cfg, rename = model.cfg, model.state_dict_names()
    batch = load_batch(job["batch"], cfg)
    pred = model(batch)
    valid = batch["mask"].reshape(-1) > 0
    a = cfg["act_dim"]
    loss = F.mse_loss(pred.reshape(-1, a)[valid], batch["actions"].reshape(-1, a)[valid])
    loss.backward()
    ours = {rename[n]: p.grad.numpy() for n, p in model.named_parameters()}
    grads = {}
    for label, path in job["grads"].items():
        theirs = load_file(path)
        assert theirs.keys() == ours.keys(), sorted(set(theirs) ^ set(ours))
        grads[label] = {n: [float(np.linalg.norm(theirs[n].astype(np.float64) - g)),
                            float(np.linalg.norm(g))] for n, g in ours.items()}
    with open(out_path, "w") as f:
        json.dump({"loss": loss.item(), "grads": grads}, f)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
