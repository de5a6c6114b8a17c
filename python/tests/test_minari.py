"""scripts/export_minari.py on a small generated dataset, read back through Minari."""

import json
import os
import subprocess
import sys
from pathlib import Path

import minari
import numpy as np

from test_envs import ROOT, mpdt_binary


def test_a_dataset_exports_to_minari_episode_by_episode(tmp_path, monkeypatch):
    data = tmp_path / "maze"
    subprocess.run([mpdt_binary(), "gen", "--env", "maze2d", "--episodes", "2",
                    "--prompt-episodes", "1", "--random-episodes", "2", "--out", str(data)],
                   check=True, capture_output=True)
    store = tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(store))
    subprocess.run([sys.executable, str(ROOT / "scripts/export_minari.py"), str(data),
                    "--tasks", "1,6"], check=True, capture_output=True,
                   env={**os.environ, "MINARI_DATASETS_PATH": str(store)})
    ds = minari.load_dataset("mpdt/maze2d/expert-v0")
    assert ds.total_episodes == 4, "two episodes of each listed task"
    description = json.loads(ds.storage.metadata["description"])
    assert description["problem"] == "maze2d" and [t["index"] for t in description["tasks"]] == [1, 6]
    with np.load(data / "task_06.npz") as z:
        ends = np.flatnonzero(z["terminals"] | z["timeouts"])
        first = slice(0, ends[0] + 1)
        episode = list(ds.iterate_episodes())[2]
        np.testing.assert_array_equal(episode.actions, z["actions"][first])
        np.testing.assert_array_equal(episode.observations[:-1], z["observations"][first])
        np.testing.assert_array_equal(episode.observations[-1], z["observations"][ends[0]])
        np.testing.assert_array_equal(episode.rewards, z["rewards"][first])
    assert (episode.infos["task"] == 6).all()
    assert episode.infos["task_param"].shape == (len(episode.observations), 2)


def test_bad_input_names_it(tmp_path):
    out = subprocess.run([sys.executable, str(ROOT / "scripts/export_minari.py"), str(tmp_path)],
                         capture_output=True, text=True)
    assert out.returncode != 0 and "not an mpdt dataset" in out.stderr
