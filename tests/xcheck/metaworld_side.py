"""Meta-World side of mpdt's cross-check: runs one job described in a JSON file, writes a JSON answer.

Usage: python metaworld_side.py JOB.json OUT.json

Each job names a Meta-World v3 env ("env": reach-v3, push-v3, pick-place-v3 or one of ML10's
other seven training classes) and a list of tasks ("tasks": each the frozen rand_vec of
mpdt's assets/ml1/tasks.toml or assets/ml10/tasks.toml). A task is set as Meta-World's own
tasks are, through env.set_task with the rand_vec frozen, but with the goal visible
(partially_observable False) because the scripted policies read it from obs[36:39]. Every
episode runs Meta-World's scripted policy for the env.

Jobs (the "kind" field):
  rewards  -- "steps" steps per task; per episode what the reset recorded (init_tcp, the pads'
              positions at reset, obj_init_pos, _target_pos, hand_init_pos), per step what the
              v2 reward reads (tcp_center, obj = obs[4:7], the pads' xpos, init_left_pad and
              init_right_pad as they read at that step, obs[3], the action) with Meta-World's
              reward and success. init_left_pad / init_right_pad are get_body_com's return
              values, views of MjData.xpos: they follow the pads, so the step's values are what
              pick-place's caging reward actually reads, not the pads' positions at reset.
              Also per step the hand (obs[0:3]), the live _target_pos, the fixture joint's
              qpos (0 without one) and peg-insert-side's head and collision-box sites; per
              episode window-open's window_handle_pos_init, button-press-topdown's
              _obj_to_target_init and peg-insert-side's peg_head_pos_init
  experts  -- up to 500 steps per task, stopping at the first success: the 1-based step of the
              first success, or null
  geometry -- the compiled model after the reset of the first task: the world pose of each
              named body that exists; the world-frame bounding box of every collision geom
              (contype or conaffinity set) of the fixture, split into the housing (the subtree
              of the named bodies' top-level ancestor) and the link's subtree; the link's
              mass, centre of mass and principal inertia; per named joint its world anchor and
              axis, range, damping, armature, stiffness, spring reference and coordinate; per named site
              its world position (names that are no MuJoCo body or site are left out)
  actions  -- open-loop action sequences ("sequences") on the first task, each from a fresh
              reset: obs[0:7] at reset, then per step obs[0:7] (hand xpos, obs[3], the object)
              and the mocap position (data.mocap_pos)

The Rust test (tests/xcheck/sawyer.rs) scores the same quantities with mpdt's reward functions
and runs mpdt's experts on the same tasks.
"""

import pickle
import warnings

import numpy as np

from mujoco_side import serve

# The scripted policies' proportional gains exceed 1 on purpose (the env clips the action); their
# warning about it would print once a step.
warnings.filterwarnings("ignore", message="Constant\\(s\\) may be too high")


def policy_for(env_name):
    from metaworld import policies

    return {
        "reach-v3": policies.SawyerReachV3Policy,
        "push-v3": policies.SawyerPushV3Policy,
        "pick-place-v3": policies.SawyerPickPlaceV3Policy,
        "door-open-v3": policies.SawyerDoorOpenV3Policy,
        "drawer-close-v3": policies.SawyerDrawerCloseV3Policy,
        "button-press-topdown-v3": policies.SawyerButtonPressTopdownV3Policy,
        "peg-insert-side-v3": policies.SawyerPegInsertionSideV3Policy,
        "window-open-v3": policies.SawyerWindowOpenV3Policy,
        "sweep-v3": policies.SawyerSweepV3Policy,
        "basketball-v3": policies.SawyerBasketballV3Policy,
    }[env_name]()


# The fixture joint each reward reads.
JOINTS = {
    "door-open-v3": "doorjoint",
    "drawer-close-v3": "goal_slidey",
    "button-press-topdown-v3": "btnbox_joint",
    "window-open-v3": "window_slide",
}

# peg-insert-side's head and the corners (zero, one) of its two collision boxes, in the order
# mpdt's reward takes them.
PEG_SITES = [
    "pegHead",
    "bottom_right_corner_collision_box_1",
    "top_left_corner_collision_box_1",
    "bottom_right_corner_collision_box_2",
    "top_left_corner_collision_box_2",
]

# reset_model redraws a 6-d vector while its two xy points are closer than this, which with a
# frozen vector would never end.
REDRAW_BELOW = {"peg-insert-side-v3": 0.1}


def set_task(env, env_name, rand_vec):
    """Freezes `rand_vec` as the env's task, with the goal in the observation."""
    from metaworld.types import Task

    rand_vec = np.asarray(rand_vec, dtype=np.float64)
    below = REDRAW_BELOW.get(env_name, 0.15)
    if len(rand_vec) == 6 and np.linalg.norm(rand_vec[:2] - rand_vec[3:5]) < below:
        raise ValueError(f"task {rand_vec.tolist()}: its two xy points are closer than {below}")
    data = {"env_cls": type(env), "rand_vec": rand_vec, "partially_observable": False}
    env.set_task(Task(env_name=env_name, data=pickle.dumps(data)))


def vec(x):
    return np.asarray(x, dtype=np.float64).tolist()


def run_episode(env, env_name, policy, steps, stop_at_success, record):
    """One scripted episode of the env's current task: its first-success step and, if
    `record`, what the rewards read."""
    obs, _ = env.reset()
    episode = {
        "tcp_init": vec(env.init_tcp),
        "pads_at_reset": [vec(env.init_left_pad), vec(env.init_right_pad)],
        "obj_init": vec(env.obj_init_pos),
        "target": vec(env._target_pos),
        "hand_init": vec(env.hand_init_pos),
        "handle_init": vec(getattr(env, "window_handle_pos_init", np.zeros(3))),
        "press_depth": float(getattr(env, "_obj_to_target_init", 0.0)),
        "peg_head_init": vec(getattr(env, "peg_head_pos_init", np.zeros(3))),
        "steps": [],
        "first_success": None,
    }
    joint = JOINTS.get(env_name)
    sites = PEG_SITES if env_name == "peg-insert-side-v3" else []
    for t in range(steps):
        action = policy.get_action(obs)
        obs, reward, _, _, info = env.step(action)
        success = bool(info["success"])
        if record:
            episode["steps"].append({
                "tcp": vec(env.tcp_center),
                "obj": vec(obs[4:7]),
                "pads": [vec(env.get_body_com("leftpad")), vec(env.get_body_com("rightpad"))],
                "pads_init": [vec(env.init_left_pad), vec(env.init_right_pad)],
                "opening": float(obs[3]),
                "action": vec(action),
                "reward": float(reward),
                "success": success,
                "hand": vec(obs[0:3]),
                "target": vec(env._target_pos),
                "q": float(env.data.joint(joint).qpos[0]) if joint else 0.0,
                "sites": [vec(env._get_site_pos(n)) for n in sites],
            })
        if success and episode["first_success"] is None:
            episode["first_success"] = t + 1
            if stop_at_success:
                break
    return episode


def episodes(job, steps, stop_at_success, record):
    """One episode per task of the job, on one env."""
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS

    env = ALL_V3_ENVIRONMENTS[job["env"]]()
    policy = policy_for(job["env"])
    out = []
    for task in job["tasks"]:
        set_task(env, job["env"], task)
        out.append(run_episode(env, job["env"], policy, steps, stop_at_success, record))
    env.close()
    return out


def rewards_job(job):
    return {"episodes": episodes(job, job["steps"], False, True)}


def experts_job(job):
    return {"first_success": [e["first_success"] for e in episodes(job, 500, True, False)]}


def actions_job(job):
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS

    env = ALL_V3_ENVIRONMENTS[job["env"]]()
    set_task(env, job["env"], job["tasks"][0])
    out = []
    for sequence in job["sequences"]:
        obs, _ = env.reset()
        reset, steps = vec(obs[:7]), []
        for action in sequence:
            obs, *_ = env.step(np.asarray(action, dtype=np.float64))
            steps.append({"obs": vec(obs[:7]), "mocap": vec(env.data.mocap_pos[0])})
        out.append({"reset": reset, "steps": steps})
    env.close()
    return {"sequences": out}


def geom_aabb(model, data, g):
    """World-frame bounding box (min, max) of geom g, or None for a shape mpdt does not use."""
    import mujoco

    kind = model.geom_type[g]
    size, centre = model.geom_size[g], data.geom_xpos[g]
    rot = data.geom_xmat[g].reshape(3, 3)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        half = np.abs(rot) @ size
    elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        half = np.full(3, size[0])
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        half = np.abs(rot[:, 2]) * size[1] + size[0]
    elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        axis = rot[:, 2]
        half = np.abs(axis) * size[1] + size[0] * np.sqrt(np.clip(1 - axis**2, 0, 1))
    else:
        return None
    return {"type": mujoco.mjtGeom(kind).name[7:].lower(), "min": vec(centre - half), "max": vec(centre + half)}


def geometry_job(job):
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS

    env = ALL_V3_ENVIRONMENTS[job["env"]]()
    set_task(env, job["env"], job["tasks"][0])
    env.reset()
    model, data = env.model, env.data
    known = {model.body(i).name: i for i in range(model.nbody)}
    named = [known[n] for n in job["bodies"] if n in known]
    if not named:
        raise ValueError(f"none of {job['bodies']} is a body of {job['env']}")

    def root(b):
        while model.body_parentid[b] != 0:
            b = model.body_parentid[b]
        return b

    def subtree(top):
        return {b for b in range(model.nbody) if b == top or in_subtree(b, top)}

    def in_subtree(b, top):
        while b != 0:
            if b == top:
                return True
            b = model.body_parentid[b]
        return False

    def geoms(bodies):
        found = [
            geom_aabb(model, data, g)
            for g in range(model.ngeom)
            if model.geom_bodyid[g] in bodies and (model.geom_contype[g] or model.geom_conaffinity[g])
        ]
        return [g for g in found if g is not None], sum(g is None for g in found)

    top = root(named[0])
    link = known[job["link"]] if job["link"] else None
    moving = subtree(link) if link is not None else set()
    housing, housing_other = geoms(subtree(top) - moving)
    out = {
        "root": model.body(top).name,
        "bodies": {
            model.body(b).name: {"pos": vec(data.xpos[b]), "quat": vec(data.xquat[b])} for b in named
        },
        "housing_geoms": housing,
        "housing_other_geoms": housing_other,
    }
    if link is not None:
        link_geoms, link_other = geoms(moving)
        out["link"] = {
            "mass": float(model.body_mass[link]),
            "subtree_mass": float(model.body_subtreemass[link]),
            "com": vec(model.body_ipos[link]),
            "inertia": vec(model.body_inertia[link]),
            "geoms": link_geoms,
            "other_geoms": link_other,
        }
    joints = {}
    for name in job["joints"]:
        j = model.joint(name)
        dof = model.jnt_dofadr[j.id]
        joints[name] = {
            "anchor": vec(data.xanchor[j.id]),
            "axis": vec(data.xaxis[j.id]),
            "range": vec(model.jnt_range[j.id]),
            "damping": float(model.dof_damping[dof]),
            "armature": float(model.dof_armature[dof]),
            "stiffness": float(model.jnt_stiffness[j.id]),
            "springref": float(model.qpos_spring[model.jnt_qposadr[j.id]]),
            "q": float(data.qpos[model.jnt_qposadr[j.id]]),
        }
    out["joints"] = joints
    names = {model.site(i).name for i in range(model.nsite)}
    out["sites"] = {name: vec(data.site(name).xpos) for name in job["sites"] if name in names}
    env.close()
    return out


JOBS = {
    "rewards": rewards_job,
    "experts": experts_job,
    "actions": actions_job,
    "geometry": geometry_job,
}


if __name__ == "__main__":
    serve(JOBS)
