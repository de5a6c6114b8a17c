"""The Python package against Gymnasium's own checker, the Rust environments and a dataset."""

import os
import subprocess
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mpdt
from mpdt import _mpdt

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("problem", mpdt.problem_ids())
def test_every_problem_passes_gymnasiums_env_checker(problem):
    env = gym.make(f"mpdt/{problem}-v0", task=0, render_mode="rgb_array").unwrapped
    check_env(env, skip_render_check=False)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0, "a frame with something drawn on it"


@pytest.mark.parametrize("problem", ["ml1-pick-place", "ml10", "maze2d"])
def test_observations_stay_in_the_declared_space(problem):
    env = mpdt.make(problem, task=len(mpdt.spec(problem)["tasks"]) - 1)
    space = env.observation_space
    if problem.startswith("ml"):
        # Meta-World's SawyerXYZEnv: hand box, gripper in [-1, 1], the hidden goal's zeros
        np.testing.assert_array_equal(space.low[:4], np.float32([-0.525, 0.348, -0.0525, -1]))
        np.testing.assert_array_equal(space.high[18:22], np.float32([0.525, 1.025, 0.7, 1]))
        assert (space.low[36:] == 0).all() and (space.high[36:] == 0).all()
        assert np.isinf(space.low[4:18]).all()
    else:
        assert np.isinf(space.low).all() and np.isinf(space.high).all()
    obs, _ = env.reset(seed=5)
    env.action_space.seed(5)
    for _ in range(200):
        assert space.contains(obs), obs
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break


def test_actions_of_any_layout_step_alike():
    envs = [mpdt.make("maze2d", task=2) for _ in range(3)]
    for env in envs:
        env.reset(seed=4)
    strided = np.array([0.3, 9.0, -0.7, 9.0], np.float32)[::2]  # a view with stride 2
    outs = [envs[0].step(strided), envs[1].step([0.3, -0.7]), envs[2].step(np.float64([0.3, -0.7]))]
    for out in outs[1:]:
        np.testing.assert_array_equal(outs[0][0], out[0])
        assert outs[0][1:4] == out[1:4]
    assert type(outs[0][1]) is float and type(outs[0][2]) is bool


def test_a_task_runs_as_the_rust_env_and_ends_with_its_flags():
    s = mpdt.spec("ml1-push")
    assert s["act_dim"] == 4 and len(s["tasks"]) == 50
    raw, again = _mpdt.RawEnv("ml1-push", 4), _mpdt.RawEnv("ml1-push", 4)
    np.testing.assert_array_equal(raw.reset(7), again.reset(7))
    rng = np.random.default_rng(0)
    for t in range(1, s["tasks"][4]["episode_len"] + 1):
        a = rng.uniform(-1, 1, 4).astype(np.float32)
        obs, reward, terminated, truncated, info = raw.step(a)
        obs2, reward2, *_ = again.step(a)
        np.testing.assert_array_equal(obs, obs2)
        assert reward == reward2 and set(info) == {"success", "fault"}
        if terminated or truncated:
            break
    assert terminated == info["success"] or truncated, "an ML1 episode ends at success or the limit"
    assert t <= s["tasks"][4]["episode_len"]


def test_the_vectorised_env_steps_each_env_as_alone_and_resets_ended_ones():
    tasks = [0, 3, 5]
    vec = _mpdt.RawVecEnv("cheetah-vel", tasks)
    singles = [_mpdt.RawEnv("cheetah-vel", t) for t in tasks]
    seeds = [11, 12, 13]
    obs = vec.reset(seeds)
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(obs[i], env.reset(seeds[i]))
    rng = np.random.default_rng(1)
    for _ in range(5):
        actions = rng.uniform(-1, 1, (3, 6)).astype(np.float32)
        obs, reward, terminated, truncated, success = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, *_ = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], o)
            assert reward[i] == np.float32(r)
    wrapped = mpdt.make_vec("cheetah-vel", tasks, seed=3)
    obs, _ = wrapped.reset()
    steps = mpdt.spec("cheetah-vel")["episode_len"]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = wrapped.step(np.zeros((3, 6), np.float32))
    assert truncated.all() and sorted(info["final_obs"]) == [0, 1, 2], "the time limit, autoreset"
    assert obs.shape == (3, wrapped.single_observation_space.shape[0])


def test_bad_input_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match="unknown problem 'hopper'"):
        mpdt.make("hopper")
    env = _mpdt.RawEnv("maze2d", 0)
    env.reset(0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="expected"):
        _mpdt.RawVecEnv("maze2d", [0, 1]).step(np.zeros((1, 2), np.float32))


def mpdt_binary():
    """The mpdt CLI that `cargo test` or `cargo build` left, or $MPDT_BIN."""
    for candidate in (os.environ.get("MPDT_BIN"), ROOT / "target/debug/mpdt",
                      ROOT / "target/release/mpdt"):
        if candidate and Path(candidate).is_file():
            return str(candidate)
    pytest.fail("no mpdt binary: run `cargo build` first or set MPDT_BIN")


def test_a_dataset_loads_as_numpy_arrays(tmp_path):
    out = tmp_path / "maze"
    subprocess.run([mpdt_binary(), "gen", "--env", "maze2d", "--episodes", "2",
                    "--prompt-episodes", "1", "--random-episodes", "2", "--out", str(out)],
                   check=True, capture_output=True)
    data = mpdt.load_dataset(out)
    m = data["manifest"]
    assert m["problem"] == "maze2d" and len(data["tasks"]) == len(m["tasks"]) == 26
    t = data["tasks"][1]
    n = t["observations"].shape[0]
    assert t["observations"].shape == (n, 4) and t["actions"].shape == (n, 2)
    assert int(t["terminals"].sum() + t["timeouts"].sum()) == 2, "two episodes"
    assert set(data["prompts"]) == set(data["tasks"])
    with pytest.raises(FileNotFoundError, match="manifest.json"):
        mpdt.load_dataset(tmp_path)
