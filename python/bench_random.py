"""Steps per second of uniform-random rollouts through the Gymnasium wrapper against the same
loop in Rust, one environment, for every problem (or those named):

    python python/bench_random.py [--steps 5000] [PROBLEM...]

Two Python loops: actions from `env.action_space.sample()` (Gymnasium's sampler; its own cost
per call is reported too) and from one numpy generator call per step (its own cost too); the
binding's raw step over pre-drawn actions, the floor of any Python loop; and the vectorised env
(16 envs, fixed random actions) in env-steps per second.
"""

import argparse
import json
import time

import numpy as np

import mpdt
from mpdt import _mpdt


def python_steps_per_second(problem, steps, sampler, seed=0):
    env = mpdt.make(problem, task=0)
    env.action_space.seed(seed)
    rng = np.random.default_rng(seed)
    shape = env.action_space.shape
    if sampler == "gymnasium":
        draw = env.action_space.sample
    else:
        def draw():
            return rng.uniform(-1.0, 1.0, shape).astype(np.float32)
    env.reset(seed=seed)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(draw())
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def sample_microseconds(problem, calls):
    space = mpdt.make(problem, task=0).action_space
    space.seed(0)
    start = time.perf_counter()
    for _ in range(calls):
        space.sample()
    return (time.perf_counter() - start) / calls * 1e6


def numpy_draw_microseconds(problem, calls):
    shape = mpdt.make(problem, task=0).action_space.shape
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(calls):
        rng.uniform(-1.0, 1.0, shape).astype(np.float32)
    return (time.perf_counter() - start) / calls * 1e6


def raw_steps_per_second(problem, steps):
    raw = _mpdt.RawEnv(problem, 0)
    raw.reset(0)
    act_dim = mpdt.spec(problem)["act_dim"]
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, act_dim)).astype(np.float32)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = raw.step(a)
        if terminated or truncated:
            raw.reset(1)
    return steps / (time.perf_counter() - start)


def vec_env_steps_per_second(problem, steps, n=16):
    vec = mpdt.make_vec(problem, range(n))
    vec.reset(seed=0)
    shape = (n,) + vec.single_action_space.shape
    actions = np.random.default_rng(0).uniform(-1, 1, shape).astype(np.float32)
    start = time.perf_counter()
    for _ in range(steps):
        vec.step(actions)
    return n * steps / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", default=mpdt.problem_ids())
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args()
    for p in args.problems:
        rust = _mpdt.rust_random_steps_per_second(p, 0, args.steps, 0)
        gym_sampled = python_steps_per_second(p, args.steps, "gymnasium")
        numpy_drawn = python_steps_per_second(p, args.steps, "numpy")
        print(json.dumps({"problem": p, "steps": args.steps, "rust_steps_per_s": round(rust),
                          "python_gymnasium_sample_steps_per_s": round(gym_sampled),
                          "python_numpy_draw_steps_per_s": round(numpy_drawn),
                          "ratio_gymnasium_sample": round(gym_sampled / rust, 3),
                          "ratio_numpy_draw": round(numpy_drawn / rust, 3),
                          "gymnasium_sample_us": round(sample_microseconds(p, args.steps), 1),
                          "numpy_draw_us": round(numpy_draw_microseconds(p, args.steps), 2),
                          "raw_predrawn_steps_per_s": round(raw_steps_per_second(p, args.steps)),
                          "vec16_env_steps_per_s": round(vec_env_steps_per_second(
                              p, max(args.steps // 16, 1)))}))


if __name__ == "__main__":
    main()
