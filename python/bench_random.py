"""Steps per second of uniform-random rollouts through the Gymnasium wrapper against the same
loop in Rust, one environment, for every problem (or those named):

    python python/bench_random.py [--steps 5000] [PROBLEM...]
"""

import argparse
import json
import time

import numpy as np

import mpdt
from mpdt import _mpdt


def python_steps_per_second(problem, steps, seed=0):
    env = mpdt.make(problem, task=0)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", default=mpdt.problem_ids())
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args()
    for p in args.problems:
        rust = _mpdt.rust_random_steps_per_second(p, 0, args.steps, 0)
        py = python_steps_per_second(p, args.steps)
        print(json.dumps({"problem": p, "steps": args.steps, "rust_steps_per_s": round(rust),
                          "gymnasium_steps_per_s": round(py), "ratio": round(py / rust, 3)}))


if __name__ == "__main__":
    main()
