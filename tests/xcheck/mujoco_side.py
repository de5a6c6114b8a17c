"""MuJoCo side of mpdt's cross-check: runs one job described in a JSON file, writes a JSON answer.

Usage: python mujoco_side.py JOB.json OUT.json

Jobs (the "kind" field), each on an MJCF file from assets/ ("model" field, a path):
  model   -- masses, inertials (centre of mass and full inertia tensor in the body frame),
             joint names and body frames (xpos, xquat) at the given qpos configurations; with
             "keep_links" (for a URDF) the import keeps every link as a body and the file's
             inertials (compiler fusestatic off, inertiafromgeom false, set through MjSpec:
             the file is unchanged), and the answer adds "fused" (the masses and inertials of
             the import with fixed links fused into their parents, still the file's inertials)
             and the masses of the default import ("default_masses": fused, inertia from geoms)
  settle  -- zero action from qpos0 for "steps" environment steps of "frame_skip" physics steps
  random  -- uniform random actions in [-1, 1] with the references' reset noise; per-step
             root x-velocity and episode lengths, terminating when "healthy_z" is given and the
             root height leaves it
  replay  -- an open-loop action sequence from a given (qpos, qvel); qpos after every env step
  npz     -- numpy loads each listed .npz file; its keys and array shapes
  gym     -- Gymnasium's own env (HalfCheetah-v5 / Ant-v5) on the MJCF file, random actions;
             per step the root (x, y) before and after ("positions": qpos or the torso's xpos),
             the action and Gymnasium's reward terms

The Rust test (tests/xcheck/main.rs) compares the answers with mpdt's own numbers.
"""

import json
import sys

import numpy as np


def load(path, keep_links=False, file_inertials=False):
    import mujoco

    if keep_links or file_inertials:
        spec = mujoco.MjSpec.from_file(path)
        spec.compiler.fusestatic = not keep_links
        spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        m = spec.compile()
    else:
        m = mujoco.MjModel.from_xml_path(path)
    return mujoco, m, mujoco.MjData(m)


def body_masses(mujoco, m):
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(m.nbody)]
    return names, {n: float(m.body_mass[i]) for i, n in enumerate(names) if n}


def inertial(mujoco, m, i):
    """Body i's centre of mass and inertia tensor about it, both in the body frame."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, m.body_iquat[i])
    rot = rot.reshape(3, 3)
    tensor = rot @ np.diag(m.body_inertia[i]) @ rot.T
    return {"ipos": m.body_ipos[i].tolist(), "inertia": tensor.tolist()}


def model_job(job):
    keep_links = job.get("keep_links", False)
    mujoco, m, d = load(job["model"], keep_links)
    names, masses = body_masses(mujoco, m)
    configs = []
    for qpos in job["qpos"]:
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        configs.append({n: {"xpos": d.xpos[i].tolist(), "xquat": d.xquat[i].tolist()}
                        for i, n in enumerate(names) if n})
    answer = {"masses": masses, "configs": configs, "nq": m.nq, "nv": m.nv,
              "inertials": {n: inertial(mujoco, m, i) for i, n in enumerate(names) if n},
              "joints": [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]}
    if keep_links:
        answer["default_masses"] = body_masses(mujoco, load(job["model"])[1])[1]
        fused = load(job["model"], file_inertials=True)[1]
        fused_names, fused_masses = body_masses(mujoco, fused)
        answer["fused"] = {"masses": fused_masses,
                           "inertials": {n: inertial(mujoco, fused, i)
                                         for i, n in enumerate(fused_names) if n}}
    return answer


def settle_job(job):
    mujoco, m, d = load(job["model"])
    torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, job["body"])
    heights = []
    for _ in range(job["steps"]):
        d.ctrl[:] = 0
        mujoco.mj_step(m, d, nstep=job["frame_skip"])
        heights.append(float(d.xpos[torso][2]))
    return {"heights": heights, "qpos": d.qpos.tolist()}


def random_job(job):
    mujoco, m, d = load(job["model"])
    rng = np.random.default_rng(job["seed"])
    healthy = job.get("healthy_z")
    vx, lengths, terminated = [], [], 0
    for _ in range(job["episodes"]):
        mujoco.mj_resetData(m, d)
        d.qpos[:] = m.qpos0 + rng.uniform(-job["qpos_noise"], job["qpos_noise"], m.nq)
        d.qvel[:] = job["qvel_std"] * rng.standard_normal(m.nv)
        mujoco.mj_forward(m, d)
        for t in range(job["length"]):
            d.ctrl[:] = rng.uniform(-1.0, 1.0, m.nu)
            x0 = d.qpos[0]
            mujoco.mj_step(m, d, nstep=job["frame_skip"])
            vx.append(float((d.qpos[0] - x0) / (job["frame_skip"] * m.opt.timestep)))
            if healthy and not (healthy[0] <= d.qpos[2] <= healthy[1]):
                terminated += 1
                break
        lengths.append(t + 1)
    return {"vx": vx, "lengths": lengths, "terminated": terminated}


def replay_job(job):
    mujoco, m, d = load(job["model"])
    d.qpos[:] = job["qpos"]
    d.qvel[:] = job["qvel"]
    mujoco.mj_forward(m, d)
    out = []
    for a in job["actions"]:
        d.ctrl[:] = a
        mujoco.mj_step(m, d, nstep=job["frame_skip"])
        out.append(d.qpos.tolist())
    return {"qpos": out}


def npz_job(job):
    files = {}
    for path in job["files"]:
        with np.load(path) as z:
            files[path] = {k: list(z[k].shape) for k in z.files}
    return {"files": files}


def gym_job(job):
    import gymnasium as gym

    env = gym.make(job["env"], xml_file=job["model"], **job["kwargs"])
    env.reset(seed=job["seed"])
    rng = np.random.default_rng(job["seed"])
    data = env.unwrapped.data
    # What the reference reward reads: the root joint's qpos, or the torso body's xpos (the
    # kinematics of the state before the last physics step).
    root = (lambda: data.xpos[1][:2].tolist()) if job["positions"] == "xpos" else (lambda: data.qpos[:2].tolist())
    steps = []
    for _ in range(job["steps"]):
        a = rng.uniform(-1.0, 1.0, env.action_space.shape)
        before = root()
        _, _, terminated, truncated, info = env.step(a)
        steps.append({"before": before, "after": root(), "action": a.tolist(),
                      "x_velocity": float(info["x_velocity"]),
                      "y_velocity": float(info.get("y_velocity", 0.0)),
                      "reward_ctrl": float(info["reward_ctrl"])})
        if terminated or truncated:
            env.reset()
    return {"steps": steps}


JOBS = {"gym": gym_job, "model": model_job, "settle": settle_job, "random": random_job,
        "replay": replay_job, "npz": npz_job}


def serve(jobs):
    """Runs the job in the JSON file argv[1] with the function `jobs` names for its kind and
    writes its answer as JSON to argv[2]."""
    job_path, out_path = sys.argv[1], sys.argv[2]
    with open(job_path) as f:
        job = json.load(f)
    answer = jobs[job["kind"]](job)
    with open(out_path, "w") as f:
        json.dump(answer, f)


if __name__ == "__main__":
    serve(JOBS)
