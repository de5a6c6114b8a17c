#!/usr/bin/env python3
"""Meta-World's own `env.step` throughput on ML10's ten training meta-tasks: the reference of
`mpdt bench env --env ml10` (docs/performance.md). For each class of `metaworld.ML10(seed=1)`,
one environment on its first training task steps uniform-random actions in [-1, 1] on one
thread, reset whenever an episode ends, and one JSON line reports steps per second.

    python3 -m venv .venv && .venv/bin/pip install metaworld
    .venv/bin/python scripts/metaworld_ml10_step.py [--steps 20000] [--only drawer-close-v3]
"""

import argparse
import json
import time
from importlib.metadata import version

import metaworld
import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--only", help="one meta-task, e.g. drawer-close-v3")
    args = parser.parse_args()
    ml10 = metaworld.ML10(seed=1)
    rng = np.random.default_rng(0)
    for name, cls in ml10.train_classes.items():
        if args.only and name != args.only:
            continue
        env = cls()
        env.set_task(next(t for t in ml10.train_tasks if t.env_name == name))
        env.reset()
        actions = rng.uniform(-1.0, 1.0, size=(args.steps, env.action_space.shape[0]))
        start = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        seconds = time.perf_counter() - start
        print(json.dumps({
            "env": name,
            "metaworld": version("metaworld"),
            "steps": args.steps,
            "seconds": seconds,
            "steps_per_sec": round(args.steps / seconds),
        }), flush=True)


if __name__ == "__main__":
    main()
