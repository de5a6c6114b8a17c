"""mpdt's environments as Gymnasium envs, and its datasets as numpy arrays.

    import mpdt
    env = mpdt.make("ml1-push", task=3)           # a gymnasium.Env
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    vec = mpdt.make_vec("cheetah-vel", tasks=range(8))   # stepped in parallel in Rust
    data = mpdt.load_dataset("runs/data/maze2d-expert")  # numpy arrays and the manifest

The simulation is mpdt's Rust (rapier) code: the same environments, task lists, episode ends and
time limits as `mpdt gen`, `train` and `eval`. `info` carries `success` (the task's success test
at this step) and `fault` (None, or why the physics broke down; such a step ends the episode as
truncated and its data should not be used). `render()` draws the frame through the problem's
cameras, headless (`render_mode="rgb_array"`).
"""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np

from . import _mpdt

__all__ = ["MpdtEnv", "MpdtVecEnv", "make", "make_vec", "problem_ids", "spec", "load_dataset"]


def problem_ids():
    """The registered problem ids (maze2d, cheetah-vel, ant-dir, ml1-*, ml10)."""
    return list(_mpdt.problem_ids())


def spec(problem):
    """The problem's spec: dims, episode limit and every task's index, param, split, limit."""
    return _mpdt.spec(problem)


def _spaces(s):
    """Observations in the bounds the source env declares (Meta-World's hand box, gripper in
    [-1, 1] and the hidden goal's zeros; unbounded elsewhere); actions in [-1, 1] everywhere."""
    low = np.asarray(s["obs_low"], dtype=np.float32)
    high = np.asarray(s["obs_high"], dtype=np.float32)
    obs = gym.spaces.Box(low, high, dtype=np.float32)
    act = gym.spaces.Box(-1.0, 1.0, shape=(s["act_dim"],), dtype=np.float32)
    return obs, act


class MpdtEnv(gym.Env):
    """One task of an mpdt problem as a Gymnasium env."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, problem, task=0, render_mode=None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: only 'rgb_array' is offered")
        self.problem, self.task, self.render_mode = problem, task, render_mode
        self.spec_dict = spec(problem)
        self._raw = _mpdt.RawEnv(problem, task)
        self.observation_space, self.action_space = _spaces(self.spec_dict)
        self._action_shape = self.action_space.shape
        self.task_param = np.asarray(self.spec_dict["tasks"][task]["param"], dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        """A new episode; its initial state is decided by a seed drawn from `np_random`."""
        super().reset(seed=seed)
        episode_seed = int(self.np_random.integers(0, 2**63 - 1))
        obs = self._raw.reset(episode_seed)
        return obs, {"task": self.task, "task_param": self.task_param.copy()}

    def step(self, action):
        """(obs, reward, terminated, truncated, info) as the Rust env returns them (a Python
        float and bools already); an action that is not a float32 array of the action's shape
        is converted first."""
        if not (
            type(action) is np.ndarray
            and action.dtype == np.float32
            and action.shape == self._action_shape
        ):
            action = np.asarray(action, dtype=np.float32).reshape(self._action_shape)
        return self._raw.step(action)

    def render(self):
        """The frame as an RGB array [height, width, 3] (None without a render mode)."""
        if self.render_mode is None:
            return None
        return self._raw.render()


class MpdtVecEnv:
    """Environments of one problem (one per listed task) stepped together in Rust, on all
    cores; an episode that ends is reset at once (autoreset), its last observation in
    `info["final_obs"]`."""

    def __init__(self, problem, tasks, seed=0):
        self.problem, self.tasks = problem, list(tasks)
        s = spec(problem)
        self.num_envs = len(self.tasks)
        self.single_observation_space, self.single_action_space = _spaces(s)
        self._raw = _mpdt.RawVecEnv(problem, self.tasks)
        self._rng = np.random.default_rng(seed)

    def _seed(self):
        return int(self._rng.integers(0, 2**63 - 1))

    def reset(self, seed=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        return self._raw.reset([self._seed() for _ in range(self.num_envs)]), {}

    def step(self, actions):
        actions = np.ascontiguousarray(actions, dtype=np.float32)
        obs, reward, terminated, truncated, success = self._raw.step(actions)
        done = terminated | truncated
        final = {}
        for i in np.flatnonzero(done):
            final[int(i)] = obs[i].copy()
            obs[i] = self._raw.reset_one(int(i), self._seed())
        info = {"success": success, "final_obs": final}
        return obs, reward, terminated, truncated, info


for _id in _mpdt.problem_ids():
    # gymnasium.make("mpdt/ml1-push-v0", task=3) works too
    gym.register(id=f"mpdt/{_id}-v0", entry_point="mpdt:MpdtEnv", kwargs={"problem": _id})


def make(problem, task=0, render_mode=None):
    """Task `task` of `problem` as a Gymnasium env."""
    return MpdtEnv(problem, task=task, render_mode=render_mode)


def make_vec(problem, tasks, seed=0):
    """One environment per task in `tasks`, stepped in parallel in Rust."""
    return MpdtVecEnv(problem, tasks, seed=seed)


def load_dataset(directory):
    """An mpdt dataset: its manifest and, per task, the arrays of `task_NN.npz`
    (observations, actions, rewards, terminals, timeouts, ...) and of its prompt set if any.

    Returns {"manifest": dict, "tasks": {index: {name: array}}, "prompts": {index: {...}}}.
    """
    d = Path(directory)
    manifest_path = d / "manifest.json"
    if not manifest_path.is_file():
        raise FileNotFoundError(f"{manifest_path}: not an mpdt dataset (no manifest.json)")
    manifest = json.loads(manifest_path.read_text())
    tasks, prompts = {}, {}
    for t in manifest["tasks"]:
        i = t["index"]
        for name, into in ((f"task_{i:02}.npz", tasks), (f"task_{i:02}_prompt.npz", prompts)):
            path = d / name
            if path.is_file():
                with np.load(path) as z:
                    into[i] = {k: z[k] for k in z.files}
        if i not in tasks:
            raise FileNotFoundError(f"{d / f'task_{i:02}.npz'}: listed in the manifest, missing")
    return {"manifest": manifest, "tasks": tasks, "prompts": prompts}
