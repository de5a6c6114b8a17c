#!/usr/bin/env python3
"""Write an mpdt dataset as a Minari dataset.

    python3 scripts/export_minari.py DATA_DIR [--id mpdt/maze2d/expert-v0] [--tasks 1,6]

Every stored episode of every task (or of the listed tasks) becomes one Minari episode, in task
order; each step's `infos` holds its `task` index and the task parameter `task_param`, so a
multi-task dataset stays multi-task. The manifest's problem, quality, generator, reward,
episode end, physics revision, and per task its split, R_expert (best stored return) and
R_random, go into the dataset's description as JSON. Minari writes under $MINARI_DATASETS_PATH
(default ~/.minari/datasets). Where the mpdt Python package is installed, the dataset names
`mpdt/PROBLEM-v0`, which `import mpdt` registers, as its environment (docs/python.md).

mpdt's .npz files hold D4RL's per-step arrays (observations, actions, rewards, terminals,
timeouts), not the observation after an episode's last step, which Minari stores: the exporter
repeats the last observation there, and says so in the description ("final_observation").

Needs minari with its HDF5 storage (pip install "minari[hdf5]" pillow) and numpy.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def episodes_of(arrays):
    """(start, end) of each episode in a task's arrays: an episode ends where `terminals` or
    `timeouts` is set."""
    ends = np.flatnonzero(np.logical_or(arrays["terminals"], arrays["timeouts"]))
    starts = np.concatenate([[0], ends[:-1] + 1])
    if len(ends) and ends[-1] != len(arrays["rewards"]) - 1:
        raise ValueError("the arrays do not end with an episode end")
    return list(zip(starts, ends + 1))


def buffers(data_dir, manifest, tasks):
    """The Minari episode buffers of the chosen tasks."""
    from minari.data_collector.episode_buffer import EpisodeBuffer

    out = []
    for record in manifest["tasks"]:
        i = record["index"]
        if tasks is not None and i not in tasks:
            continue
        path = data_dir / f"task_{i:02}.npz"
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        param = np.asarray(record["param"], dtype=np.float32)
        for start, end in episodes_of(arrays):
            obs = arrays["observations"][start:end]
            n = end - start
            out.append(EpisodeBuffer(
                id=len(out),
                observations=np.concatenate([obs, obs[-1:]]),
                actions=arrays["actions"][start:end],
                rewards=arrays["rewards"][start:end].astype(np.float64).tolist(),
                terminations=arrays["terminals"][start:end].astype(bool).tolist(),
                truncations=arrays["timeouts"][start:end].astype(bool).tolist(),
                infos={"task": np.full(n + 1, i, dtype=np.int64),
                       "task_param": np.tile(param, (n + 1, 1))},
            ))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path, help="an mpdt dataset directory (with manifest.json)")
    parser.add_argument("--id", help="Minari dataset id (default mpdt/PROBLEM/QUALITY-v0)")
    parser.add_argument("--tasks", help="only these task indices, comma-separated")
    args = parser.parse_args(argv)
    manifest_path = args.data / "manifest.json"
    if not manifest_path.is_file():
        raise SystemExit(f"export_minari: {manifest_path}: not an mpdt dataset")
    manifest = json.loads(manifest_path.read_text())
    try:
        import gymnasium as gym
        import minari
    except ImportError:
        raise SystemExit('export_minari: needs minari (pip install "minari[hdf5]" pillow)') from None
    tasks = None if args.tasks is None else {int(t) for t in args.tasks.split(",")}
    known = {t["index"] for t in manifest["tasks"]}
    if tasks is not None and not tasks <= known:
        raise SystemExit(f"export_minari: --tasks {sorted(tasks - known)}: not in {manifest_path}")
    problem, quality = manifest["problem"], manifest["quality"]
    dataset_id = args.id or f"mpdt/{problem}/{quality}-v0"
    try:
        import mpdt  # noqa: F401  registers mpdt/PROBLEM-v0 with Gymnasium
        env = f"mpdt/{problem}-v0"
    except ImportError:
        env = None
    episodes = buffers(args.data, manifest, tasks)
    obs_dim, act_dim = episodes[0].observations.shape[1], episodes[0].actions.shape[1]
    description = {
        "source": "mpdt dataset",
        "final_observation": "repeated: mpdt stores no observation after an episode's last step",
        **{k: manifest.get(k) for k in ("problem", "quality", "generator", "reward",
                                        "episode_end", "physics_revision", "episodes_per_task")},
        "tasks": [{"index": t["index"], "param": t["param"], "split": t["split"],
                   "return_max": t.get("return_max"), "random_return": t.get("random_return")}
                  for t in manifest["tasks"] if tasks is None or t["index"] in tasks],
    }
    dataset = minari.create_dataset_from_buffers(
        dataset_id=dataset_id,
        buffer=episodes,
        env=env,
        algorithm_name=manifest.get("generator"),
        observation_space=gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32),
        action_space=gym.spaces.Box(-1.0, 1.0, (act_dim,), np.float32),
        description=json.dumps(description),
    )
    print(f"{args.data}: {len(episodes)} episodes -> Minari dataset {dataset_id} "
          f"({dataset.total_steps} steps)")


if __name__ == "__main__":
    sys.exit(main())
