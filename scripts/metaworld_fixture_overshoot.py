#!/usr/bin/env python3
"""How far Meta-World's own fixture joints go past their nominal range under uniform-random arm
motion: the reference of `physics_envs/tests/ml10_stability.rs`. For each ML10 meta-task with a
jointed fixture, one environment on its twelfth training task (index 11, as the test) steps
uniform-random actions in [-1, 1], reset whenever an episode ends, and one JSON line reports the
joint's range and the worst excursion below and above it.

    python3 -m venv .venv && .venv/bin/pip install metaworld
    .venv/bin/python scripts/metaworld_fixture_overshoot.py [--steps 100000]
"""

import argparse
import json
from importlib.metadata import version

import metaworld
import numpy as np

JOINTS = {
    "door-open-v3": "doorjoint",
    "drawer-close-v3": "goal_slidey",
    "button-press-topdown-v3": "btnbox_joint",
    "window-open-v3": "window_slide",
}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    ml10 = metaworld.ML10(seed=1)
    for name, joint in JOINTS.items():
        env = ml10.train_classes[name]()
        tasks = [t for t in ml10.train_tasks if t.env_name == name]
        env.set_task(tasks[11])
        env.reset()
        rng = np.random.default_rng(args.seed)
        lo, hi = env.model.joint(joint).range
        below = above = 0.0
        for _ in range(args.steps):
            _, _, terminated, truncated, _ = env.step(rng.uniform(-1.0, 1.0, size=4))
            q = float(env.data.joint(joint).qpos[0])
            below, above = max(below, lo - q), max(above, q - hi)
            if terminated or truncated:
                env.reset()
        print(json.dumps({
            "env": name,
            "joint": joint,
            "metaworld": version("metaworld"),
            "steps": args.steps,
            "range": [float(lo), float(hi)],
            "worst_below": round(below, 4),
            "worst_above": round(above, 4),
        }), flush=True)


if __name__ == "__main__":
    main()
