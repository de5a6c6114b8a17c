"""Steps per second of uniform-random rollouts through the Gymnasium wrapper against the same
loop in Rust, one environment, for every problem (or those named):

    python python/bench_random.py [--steps 5000] [--rounds 3] [PROBLEM...]

Three Python loops through the Gymnasium env: actions from `env.action_space.sample()`
(Gymnasium's sampler; its own cost per call is reported too), from one numpy generator call per
step (its own cost too), and from one numpy call per block of `BLOCK` steps (the vectorised
numpy idiom: the draw's fixed cost is paid once a block, so the loop measures the env and its
binding); the binding's raw step over pre-drawn actions, the floor of any Python loop; and the
vectorised env (16 envs, fixed random actions) in env-steps per second. The Rust loop and the
three Python loops run in `--rounds` interleaved rounds and each reports its best round (as
`timeit` does: the least disturbed), so a load that comes and goes does not land on one side.
"""

import argparse
import json
import time

import numpy as np

import mpdt
from mpdt import _mpdt


# Steps whose actions one numpy call draws in the block-drawn loop.
BLOCK = 1000


def python_steps_per_second(problem, steps, sampler, seed=0):
    env = mpdt.make(problem, task=0)
    env.action_space.seed(seed)
    rng = np.random.default_rng(seed)
    shape = env.action_space.shape
    if sampler == "gymnasium":
        draw = env.action_space.sample
    elif sampler == "numpy":
        def draw():
            return rng.uniform(-1.0, 1.0, shape).astype(np.float32)
    else:
        block = iter(())

        def draw():
            nonlocal block
            action = next(block, None)
            if action is None:
                block = iter(rng.uniform(-1.0, 1.0, (BLOCK,) + shape).astype(np.float32))
                action = next(block)
            return action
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
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    for p in args.problems:
        loops = {
            "rust": lambda: _mpdt.rust_random_steps_per_second(p, 0, args.steps, 0),
            "gymnasium": lambda: python_steps_per_second(p, args.steps, "gymnasium"),
            "numpy": lambda: python_steps_per_second(p, args.steps, "numpy"),
            "numpy-block": lambda: python_steps_per_second(p, args.steps, "numpy-block"),
        }
        best = dict.fromkeys(loops, 0.0)
        for _ in range(args.rounds):
            for name, run in loops.items():
                best[name] = max(best[name], run())
        rust, gym_sampled = best["rust"], best["gymnasium"]
        numpy_drawn, block_drawn = best["numpy"], best["numpy-block"]
        print(json.dumps({"problem": p, "steps": args.steps, "rounds": args.rounds,
                          "rust_steps_per_s": round(rust),
                          "python_gymnasium_sample_steps_per_s": round(gym_sampled),
                          "python_numpy_draw_steps_per_s": round(numpy_drawn),
                          "ratio_gymnasium_sample": round(gym_sampled / rust, 3),
                          "ratio_numpy_draw": round(numpy_drawn / rust, 3),
                          "python_numpy_block_steps_per_s": round(block_drawn),
                          "ratio_numpy_block": round(block_drawn / rust, 3),
                          "gymnasium_sample_us": round(sample_microseconds(p, args.steps), 1),
                          "numpy_draw_us": round(numpy_draw_microseconds(p, args.steps), 2),
                          "raw_predrawn_steps_per_s": round(raw_steps_per_second(p, args.steps)),
                          "vec16_env_steps_per_s": round(vec_env_steps_per_second(
                              p, max(args.steps // 16, 1)))}))


if __name__ == "__main__":
    main()
