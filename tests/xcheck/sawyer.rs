//! The Sawyer rows: `assets/sawyer/sawyer.urdf` in MuJoCo's URDF import (check 1), mpdt's ML1
//! rewards on Meta-World v3's own transitions (check 2), open-loop action sequences on mpdt's
//! reach and pick-place envs and Meta-World's (check 3: the two solver settings of
//! `scene.toml`), and the scripted experts on both simulators with the same
//! task positions (check 4). The Meta-World side is
//! `metaworld_side.py`.

use data_gen::experts::metaworld::{MetaWorldExpert, ScriptedTask};
use data_gen::policy::Policy;
use physics_envs::robots::sawyer::{ARM_JOINTS, FINGER_JOINTS, SawyerModel};
use physics_envs::tasks::metaworld_reward::CagingInput;
use physics_envs::tasks::ml1::{Ml1, Ml1Kind, RewardInput};
use physics_envs::{Env, EnvOptions, Problem, Split};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::{MassProperties, Rotation, Vector};
use serde_json::{Value, json};

use crate::{Report, asset, floats, num, python, random_action};

const URDF: &str = "assets/sawyer/sawyer.urdf";

/// The three ML1 problems with Meta-World's env and mpdt's scripted policy for each.
const PROBLEMS: [(Ml1Kind, &str, ScriptedTask); 3] = [
    (Ml1Kind::Reach, "reach-v3", ScriptedTask::Reach),
    (Ml1Kind::Push, "push-v3", ScriptedTask::Push),
    (Ml1Kind::PickPlace, "pick-place-v3", ScriptedTask::PickPlace),
];

fn vector(v: &Value) -> Vector {
    let f = floats(v);
    Vector::new(f[0] as f32, f[1] as f32, f[2] as f32)
}

/// The largest coordinate difference between mpdt's `ours` and MuJoCo's `theirs`, m.
pub fn position_error(ours: Vector, theirs: &[f64]) -> f64 {
    (0..3)
        .map(|k| (f64::from(ours[k]) - theirs[k]).abs())
        .fold(0.0, f64::max)
}

/// A MuJoCo `xquat` (w, x, y, z).
fn rotation(xquat: &Value) -> Rotation {
    let q = floats(xquat);
    Rotation::from_xyzw(q[1] as f32, q[2] as f32, q[3] as f32, q[0] as f32).normalize()
}

/// The angle of the rotation between mpdt's `ours` and MuJoCo's `xquat`, rad, in f64 and by
/// atan2: the f32 `acos` of a dot product near 1 cannot resolve angles below ~1e-3.
fn angle_error(ours: Rotation, xquat: &Value) -> f64 {
    let [x, y, z, w] = ours.to_array().map(f64::from);
    let n = (x * x + y * y + z * z + w * w).sqrt();
    let [tw, tx, ty, tz] = floats(xquat)[..] else {
        panic!("xquat has 4 components")
    };
    // The relative rotation conj(ours) · theirs, up to the norm of `ours`.
    let rw = w * tw + x * tx + y * ty + z * tz;
    let rv = [
        w * tx - x * tw - y * tz + z * ty,
        w * ty + x * tz - y * tw - z * tx,
        w * tz - x * ty + y * tx - z * tw,
    ];
    let sin = rv.iter().map(|c| c * c).sum::<f64>().sqrt();
    2.0 * (sin / n).atan2(rw.abs() / n)
}

/// The largest differences between mpdt's bodies' mass properties and those of MuJoCo's bodies
/// of the same name (`masses` and `inertials` of a model answer); bodies MuJoCo fused away are
/// skipped and `bodies` counts the compared ones.
#[derive(Default)]
struct MassErrors {
    /// Relative mass error (absolute for massless bodies).
    mass: f64,
    /// Centre-of-mass error in the body frame, bodies with mass only, m.
    com: f64,
    /// Inertia-tensor element error relative to the body's largest element.
    inertia: f64,
    /// Total mass: mpdt's, MuJoCo's.
    total: (f64, f64),
    bodies: usize,
}

impl MassErrors {
    fn measure(ours: &[(String, MassProperties)], masses: &Value, inertials: &Value) -> Self {
        let mut e = Self::default();
        for (name, mprops) in ours {
            let Some(m) = masses[name].as_f64() else {
                continue;
            };
            let mine = f64::from(mprops.mass());
            e.mass = e
                .mass
                .max(if m > 0.0 { (mine - m).abs() / m } else { mine });
            e.total = (e.total.0 + mine, e.total.1 + m);
            e.bodies += 1;
            let inertial = &inertials[name];
            // A massless body has no centre of mass (MuJoCo puts it at the body's offset).
            if m > 0.0 {
                e.com = e
                    .com
                    .max(position_error(mprops.local_com, &floats(&inertial["ipos"])));
            }
            let tensor = mprops.reconstruct_inertia_matrix();
            let reference: Vec<Vec<f64>> = inertial["inertia"]
                .as_array()
                .expect("3x3")
                .iter()
                .map(floats)
                .collect();
            let largest = reference
                .iter()
                .flatten()
                .fold(0.0f64, |a, &b| a.max(b.abs()));
            for (i, row) in reference.iter().enumerate() {
                for (j, &r) in row.iter().enumerate() {
                    let d = (f64::from(tensor.col(j)[i]) - r).abs();
                    e.inertia = e.inertia.max(if largest > 0.0 { d / largest } else { d });
                }
            }
        }
        e
    }

    /// The four report rows, `what` naming the bodies.
    fn report(&self, report: &mut Report, what: &str) {
        report.within(
            "1 model",
            format!("sawyer ({what}, {} bodies): total mass, kg", self.bodies),
            self.total.0,
            self.total.1,
            1e-3 * self.total.1,
        );
        report.within(
            "1 model",
            format!("sawyer ({what}): max relative body-mass error (absolute for massless bodies)"),
            self.mass,
            0.0,
            1e-3,
        );
        report.within(
            "1 model",
            format!(
                "sawyer ({what}): max centre-of-mass error in the body frame (bodies with mass), m"
            ),
            self.com,
            0.0,
            1e-4,
        );
        report.within(
            "1 model",
            format!(
                "sawyer ({what}): max inertia-tensor element error / the body's largest element"
            ),
            self.inertia,
            0.0,
            1e-3,
        );
    }
}

/// Check 1: the link masses, centres of mass and inertia tensors of the URDF as rapier3d-urdf
/// and MuJoCo load it, and the link frames, the hand and the two finger sites at the reset pose,
/// at zero and at two random arm configurations.
///
/// MuJoCo's default URDF import fuses fixed-joint links into their parents and gives massless
/// links the mass of their collision geoms (density 1000). Both imports are compared with the
/// file's inertials (compiler inertiafromgeom false, set through MjSpec, the asset unchanged):
/// every link of mpdt's unfolded build against the import with fusestatic off, and every body of
/// the scene as simulated (fixed links folded, `[physics] fold_fixed_links`) against the import
/// with fusestatic on, whose fusing is MuJoCo's own. The link frames of the simulated scene are
/// compared for every URDF link, folded or not; the default import's differing masses are
/// reported beside them.
pub fn check_model(report: &mut Report, model: &SawyerModel) {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut configs = vec![model.params().arm.reset_qpos, [0.0; 7]];
    configs.extend((0..2).map(|_| std::array::from_fn(|_| rng.random_range(-1.5..1.5))));
    // MuJoCo's qpos: the arm hinges, then the fingers at zero as in mpdt's nominal build.
    let qpos: Vec<Vec<f32>> = configs
        .iter()
        .map(|q| q.iter().copied().chain([0.0; 2]).collect())
        .collect();
    let answer = python::job(
        "sawyer-model",
        &json!({"kind": "model", "model": asset(URDF), "qpos": qpos, "keep_links": true}),
    );
    let joints: Vec<&str> = answer["joints"]
        .as_array()
        .expect("joint names")
        .iter()
        .map(|j| j.as_str().expect("joint name"))
        .collect();
    assert_eq!(
        joints,
        [ARM_JOINTS.as_slice(), FINGER_JOINTS.as_slice()].concat(),
        "MuJoCo's joint order differs from the qpos handed to it"
    );
    let mut unfolded_params = model.params().clone();
    unfolded_params.physics.fold_fixed_links = false;
    let unfolded = SawyerModel::with_params(unfolded_params)
        .expect("the scene builds unfolded")
        .build_nominal()
        .bodies();
    MassErrors::measure(&unfolded, &answer["masses"], &answer["inertials"])
        .report(report, "URDF links, unfolded build");
    let folded = model.build_nominal().bodies();
    let fused = &answer["fused"];
    MassErrors::measure(&folded, &fused["masses"], &fused["inertials"])
        .report(report, "simulated bodies, fixed links folded");
    let mut default = (Vec::new(), Vec::new());
    for (name, mprops) in &unfolded {
        let ours = f64::from(mprops.mass());
        if let Some(m) = answer["default_masses"][name].as_f64()
            && (m - ours).abs() > 1e-3 * m
        {
            default.0.push(format!("{name} {}", num(ours)));
            default.1.push(num(m));
        }
    }
    let offset = Vector::from_array(model.params().gripper.site_offset);
    let (mut frame_err, mut angle_err, mut site_err) = (0.0f64, 0.0f64, 0.0f64);
    for (c, q) in configs.iter().enumerate() {
        let mut scene = model.build_nominal();
        scene.set_arm_qpos(q);
        let theirs = &answer["configs"][c];
        for (name, pose) in scene.link_frames() {
            let body = &theirs[&name];
            frame_err = frame_err.max(position_error(pose.translation, &floats(&body["xpos"])));
            angle_err = angle_err.max(angle_error(pose.rotation, &body["xquat"]));
        }
        let hand = &theirs["hand"];
        site_err = site_err.max(position_error(
            scene.hand_position(),
            &floats(&hand["xpos"]),
        ));
        for (site, claw) in scene.finger_sites().iter().zip(["rightclaw", "leftclaw"]) {
            let body = &theirs[claw];
            let p = vector(&body["xpos"]) + rotation(&body["xquat"]) * offset;
            site_err = site_err.max(position_error(*site, &p.to_array().map(f64::from)));
        }
    }
    report.within(
        "1 model",
        format!(
            "sawyer: max link-frame position error over {} arm configurations (reset pose, zero, 2 random), m",
            configs.len()
        ),
        frame_err,
        0.0,
        1e-4,
    );
    report.within(
        "1 model",
        "sawyer: max link-frame orientation error over the same configurations, rad".into(),
        angle_err,
        0.0,
        1e-4,
    );
    report.within(
        "1 model",
        "sawyer: max hand / finger-site position error over the same configurations, m".into(),
        site_err,
        0.0,
        1e-4,
    );
    report.side_by_side(
        "1 model",
        "sawyer: MuJoCo's default URDF import (fixed links fused into their parents, mass from collision geoms), bodies whose mass differs from mpdt's link of that name, kg".into(),
        default.0.join(", "),
        default.1.join(", "),
    );
}

/// What mpdt's reward reads at one recorded step, flat: grip, opening, then the object, the
/// object at reset, the tool centre, the tool centre at reset, the left and right pad, the left
/// and right pad "at reset" (read from `pads_init`), the target and hand_init.
fn flat_inputs(episode: &Value, step: &Value, pads_init: &Value) -> Vec<f32> {
    let mut x = vec![
        floats(&step["action"])[3] as f32,
        step["opening"].as_f64().expect("opening") as f32,
    ];
    for v in [
        &step["obj"],
        &episode["obj_init"],
        &step["tcp"],
        &episode["tcp_init"],
        &step["pads"][0],
        &step["pads"][1],
        &pads_init[0],
        &pads_init[1],
        &episode["target"],
        &episode["hand_init"],
    ] {
        x.extend(floats(v).iter().map(|&c| c as f32));
    }
    x
}

/// The caging input of grip `grip` and the vectors `v(0..8)`: the object now and at reset, the
/// tool centre now and at reset, the left and right pad, the left and right pad "at reset".
pub fn caging_input(grip: f32, v: impl Fn(usize) -> Vector) -> CagingInput {
    CagingInput {
        grip,
        obj: v(0),
        obj_init: v(1),
        tcp: v(2),
        tcp_init: v(3),
        pads: [v(4), v(5)],
        pads_init: [v(6), v(7)],
    }
}

/// The [`RewardInput`] of a [`flat_inputs`] vector.
fn reward_input(x: &[f32]) -> RewardInput {
    let v = |i: usize| Vector::new(x[2 + 3 * i], x[3 + 3 * i], x[4 + 3 * i]);
    RewardInput {
        caging: caging_input(x[0], v),
        opening: x[1],
        target: v(8),
        hand_init: v(9),
    }
}

/// How far rounding the inputs to f32 can move a reward at `x`: the sum over the inputs of
/// the reward's change when that input moves by one f32 ulp (twice the rounding error). Large
/// where a small caging margin makes the reward steep, and where an input sits on a threshold.
fn rounding_sensitivity(x: &[f32], reward: impl Fn(&[f32]) -> f64) -> f64 {
    let r = reward(x);
    (0..x.len())
        .map(|k| {
            let mut y = x.to_vec();
            y[k] = y[k].next_up();
            (reward(&y) - r).abs()
        })
        .sum()
}

/// Check 2's comparison of mpdt's rewards with Meta-World's over recorded steps.
#[derive(Default)]
pub struct RewardTally {
    worst: f64,
    outside: bool,
    steps: usize,
    capped: usize,
    loose: usize,
    loosest: f64,
}

impl RewardTally {
    /// Within 1e-5 of Meta-World's reward, plus what rounding the inputs to f32 can move it.
    const TOL: f64 = 1e-5;

    /// Scores mpdt's `reward` at the step's inputs `x` against Meta-World's `theirs`.
    pub fn add(&mut self, x: &[f32], theirs: f64, reward: impl Fn(&[f32]) -> f32) {
        let d = (f64::from(reward(x)) - theirs).abs();
        let allowance = rounding_sensitivity(x, |x| f64::from(reward(x)));
        self.worst = self.worst.max(d);
        self.outside |= d > Self::TOL + allowance;
        if allowance > Self::TOL {
            self.loose += 1;
            self.loosest = self.loosest.max(allowance);
        }
        self.steps += 1;
        self.capped += usize::from(theirs == 10.0);
    }

    /// The asserted row for `what`, run on Meta-World's `env`.
    pub fn row(&self, report: &mut Report, what: String, env: &str) {
        report.asserted(
            "2 reward",
            format!(
                "{what}: max |Δreward| over {} steps of Meta-World's scripted policy on {env} ({} at reward 10); per step within 1e-5 + the f32 input-rounding allowance, which exceeds 1e-5 on {} steps (largest {})",
                self.steps,
                self.capped,
                self.loose,
                num(self.loosest)
            ),
            num(self.worst),
            num(0.0),
            format!("±{} + f32 rounding", num(Self::TOL)),
            !self.outside,
        );
    }
}

/// Meta-World's rand_vec of an mpdt task: the object position, then the goal.
fn rand_vec(problem: &Ml1, task: usize) -> Vec<f32> {
    let env = problem.task_env(task).expect("task exists");
    [env.object_init().to_array(), env.target().to_array()].concat()
}

/// Check 2: mpdt's reward functions on Meta-World v3's transitions. Meta-World's env (reach-v3,
/// push-v3, pick-place-v3, `reward_function_version` v2) is given mpdt's test-task positions and
/// run for 500 steps with its scripted policy; every step's reward inputs (tool centre, object,
/// pads, obs[3], action, and init_tcp, init pads, obj_init, target) are scored with
/// [`Ml1Kind::evaluate`] in f32 and compared with Meta-World's float64 reward and success.
///
/// Each step is asserted within 1e-5 plus what rounding its inputs to f32 can move the reward
/// ([`rounding_sensitivity`]); the rows say on how many steps that allowance exceeds 1e-5.
/// Pick-place's caging reward reads init_left_pad / init_right_pad, which in Meta-World alias
/// the pads' live positions; mpdt's env reproduces that, and a reported row scores the pads'
/// positions at reset instead (the reading the facts sheet suggests) to show what it would change.
pub fn check_rewards(report: &mut Report, problems: &[Ml1]) {
    for (problem, (kind, env_name, _)) in problems.iter().zip(PROBLEMS) {
        let tasks: Vec<usize> = problem
            .spec()
            .tasks_in(Split::Test)
            .map(|t| t.index)
            .collect();
        let answer = python::metaworld_job(
            &format!("{env_name}-rewards"),
            &json!({"kind": "rewards", "env": env_name, "steps": 500,
                    "tasks": tasks.iter().map(|&t| rand_vec(problem, t)).collect::<Vec<_>>()}),
        );
        let (mut tally, mut worst_at_reset, mut flips) = (RewardTally::default(), 0.0f64, 0u32);
        for episode in answer["episodes"].as_array().expect("episodes") {
            for step in episode["steps"].as_array().expect("steps") {
                let theirs = step["reward"].as_f64().expect("reward");
                let x = flat_inputs(episode, step, &step["pads_init"]);
                let ours = kind.evaluate(&reward_input(&x));
                tally.add(&x, theirs, |x| kind.evaluate(&reward_input(x)).reward);
                let at_reset = flat_inputs(episode, step, &episode["pads_at_reset"]);
                let r = f64::from(kind.evaluate(&reward_input(&at_reset)).reward);
                worst_at_reset = worst_at_reset.max((r - theirs).abs());
                flips += u32::from(ours.success != step["success"].as_bool().expect("success"));
            }
        }
        tally.row(
            report,
            format!("{} (test tasks {tasks:?})", kind.id()),
            env_name,
        );
        report.within(
            "2 reward",
            format!("{}: steps whose success flag differs", kind.id()),
            f64::from(flips),
            0.0,
            0.0,
        );
        // Only pick-place's reward reads the initial pads.
        if kind == Ml1Kind::PickPlace {
            report.side_by_side(
                "2 reward",
                format!(
                    "{}: max |Δreward| if the init pads were the pads' positions at reset (Meta-World's and mpdt's init pads follow the live pads)",
                    kind.id()
                ),
                num(worst_at_reset),
                num(0.0),
            );
        }
    }
}

/// The 1-based step of the first success of mpdt's scripted expert on `task`, if any within
/// the episode.
pub fn first_success(problem: &impl Problem, task: usize, expert: ScriptedTask) -> Option<usize> {
    let mut env = problem
        .make_env(task, EnvOptions::default())
        .expect("task exists");
    let mut policy = MetaWorldExpert::new(expert);
    let mut obs = env.reset(0);
    for t in 1..=problem.spec().episode_len {
        let step = env.step(&policy.act(&obs, &env.privileged())).unwrap();
        if step.success {
            return Some(t);
        }
        if step.done() {
            break;
        }
        obs = step.obs;
    }
    None
}

/// "median (min–max)" of the first-success steps (one per task, `None` if unsolved), and the
/// unsolved tasks if any.
fn steps_summary(firsts: &[Option<usize>]) -> String {
    let mut s: Vec<usize> = firsts.iter().flatten().copied().collect();
    s.sort_unstable();
    let unsolved: Vec<usize> = (0..firsts.len()).filter(|&t| firsts[t].is_none()).collect();
    let mut out = match (s.first(), s.last()) {
        (Some(lo), Some(hi)) => format!("{} ({lo}–{hi})", s[s.len() / 2]),
        _ => "none".into(),
    };
    if !unsolved.is_empty() {
        out += &format!("; unsolved: tasks {unsolved:?}");
    }
    out
}

/// Check 4: Meta-World's scripted policies on Meta-World's env and mpdt's on rapier, on the
/// same 50 object/goal positions per problem (goal visible to both policies): the tasks solved
/// (success at any step within 500) and the first-success steps.
pub fn check_experts(report: &mut Report, problems: &[Ml1]) {
    for (problem, (kind, env_name, expert)) in problems.iter().zip(PROBLEMS) {
        let n = problem.spec().tasks.len();
        let ours: Vec<Option<usize>> = (0..n).map(|t| first_success(problem, t, expert)).collect();
        let answer = python::metaworld_job(
            &format!("{env_name}-experts"),
            &json!({"kind": "experts", "env": env_name,
                    "tasks": (0..n).map(|t| rand_vec(problem, t)).collect::<Vec<_>>()}),
        );
        expert_rows(report, kind.id(), env_name, &ours, &answer);
    }
}

/// The check-4 rows of one problem: the tasks each side's expert solves (Meta-World's from an
/// `experts` job's `answer`), asserted for mpdt at 95 % of the tasks, and the first-success
/// steps side by side.
pub fn expert_rows(
    report: &mut Report,
    id: &str,
    env_name: &str,
    ours: &[Option<usize>],
    answer: &Value,
) {
    let theirs: Vec<Option<usize>> = answer["first_success"]
        .as_array()
        .expect("first-success steps")
        .iter()
        .map(|v| v.as_u64().map(|s| s as usize))
        .collect();
    let theirs = theirs.as_slice();
    let n = ours.len();
    let solved = |f: &[Option<usize>]| f.iter().flatten().count();
    let min = (95 * n).div_ceil(100);
    report.asserted(
        "4 experts",
        format!(
            "{id}: tasks the scripted expert solves (success at any step within 500), of {n}; mpdt on rapier, Meta-World's policy on {env_name}"
        ),
        solved(ours).to_string(),
        solved(theirs).to_string(),
        format!("mpdt ≥ {min}"),
        solved(ours) >= min,
    );
    report.side_by_side(
        "4 experts",
        format!("{id}: first-success step (1-based), median (min–max)"),
        steps_summary(ours),
        steps_summary(theirs),
    );
}

/// What one open-loop action sequence records from a fresh reset: obs[0:7] at reset, then per
/// step obs[0:7] (hand, opening, object) and the mocap position.
struct Rollout {
    reset: Vec<f64>,
    obs: Vec<Vec<f64>>,
    mocap: Vec<Vec<f64>>,
}

impl Rollout {
    /// mpdt's rollout of `actions` on `problem`'s `task`.
    fn ours(problem: &Ml1, task: usize, actions: &[Vec<f32>]) -> Self {
        let mut env = problem.task_env(task).expect("task exists");
        let head = |obs: &[f32]| obs[..7].iter().map(|&x| f64::from(x)).collect::<Vec<_>>();
        let reset = head(&env.reset(0));
        let (mut obs, mut mocap) = (Vec::new(), Vec::new());
        for a in actions {
            obs.push(head(&env.step(a).expect("valid action").obs));
            let m = env.sawyer().mocap_position();
            mocap.push(vec![f64::from(m.x), f64::from(m.y), f64::from(m.z)]);
        }
        Self { reset, obs, mocap }
    }

    /// Meta-World's rollout, one element of an `actions` job's answer.
    fn theirs(answer: &Value) -> Self {
        let steps = answer["steps"].as_array().expect("steps");
        Self {
            reset: floats(&answer["reset"]),
            obs: steps.iter().map(|s| floats(&s["obs"])).collect(),
            mocap: steps.iter().map(|s| floats(&s["mocap"])).collect(),
        }
    }

    /// The hand's offset from the mocap after `t` steps, m.
    fn lag(&self, t: usize) -> [f64; 3] {
        std::array::from_fn(|k| self.obs[t - 1][k] - self.mocap[t - 1][k])
    }
}

/// The largest coordinate difference of obs[range] between two rollouts after `t` steps (at
/// reset for `t` = 0), m.
fn obs_error(ours: &Rollout, theirs: &Rollout, t: usize, range: std::ops::Range<usize>) -> f64 {
    let at = |r: &Rollout| {
        if t == 0 {
            r.reset[range.clone()].to_vec()
        } else {
            r.obs[t - 1][range.clone()].to_vec()
        }
    };
    at(ours)
        .iter()
        .zip(at(theirs))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// Check 3 for the Sawyer, on reach (one substep) and pick-place (the grasping problems' 4 × 6;
/// push shares it): see [`dynamics_rows`].
pub fn check_dynamics(report: &mut Report, problems: &[Ml1]) {
    for (problem, (kind, env, _)) in problems.iter().zip(PROBLEMS) {
        if kind != Ml1Kind::Push {
            dynamics_rows(report, problem, env);
        }
    }
}

/// One of mpdt's ML1 envs on rapier (under its problem's solver settings) and Meta-World's
/// `env` on MuJoCo with the same task, from reset, under the same open-loop action sequences:
/// a constant close command (the gripper opening obs[3]), a constant +x push with the gripper
/// open (the hand's lag behind the mocap weld), and 100 uniform random actions (the hand and
/// the puck).
fn dynamics_rows(report: &mut Report, problem: &Ml1, env: &str) {
    const TASK: usize = 0;
    const CLOSE_STEPS: [usize; 6] = [1, 2, 3, 5, 10, 15];
    const LAG_STEPS: usize = 40;
    const REPLAY_STEPS: [usize; 4] = [1, 5, 20, 100];
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let sequences: [Vec<Vec<f32>>; 3] = [
        vec![vec![0.0, 0.0, 0.0, 1.0]; CLOSE_STEPS[5]],
        vec![vec![1.0, 0.0, 0.0, -1.0]; LAG_STEPS],
        (0..REPLAY_STEPS[3])
            .map(|_| random_action(&mut rng, 4))
            .collect(),
    ];
    let answer = python::metaworld_job(
        &format!("{env}-actions"),
        &json!({"kind": "actions", "env": env, "tasks": [rand_vec(problem, TASK)],
                "sequences": sequences}),
    );
    let id = problem.spec().id.as_str();
    let [close, lag, replay] = std::array::from_fn(|i| {
        (
            Rollout::ours(problem, TASK, &sequences[i]),
            Rollout::theirs(&answer["sequences"][i]),
        )
    });

    let hand = |r: &Rollout| {
        r.reset[..3]
            .iter()
            .map(|&x| num(x))
            .collect::<Vec<_>>()
            .join(", ")
    };
    report.side_by_side(
        "3 dynamics",
        format!(
            "sawyer ({id} task {TASK}): hand position obs[0:3] right after reset, m (max coordinate difference {})",
            num(obs_error(&close.0, &close.1, 0, 0..3))
        ),
        hand(&close.0),
        hand(&close.1),
    );

    // obs[3] is ‖right − left‖ / 0.1 of the finger sites (mpdt) or the claw bodies (Meta-World):
    // the sites sit at the same offset in both claws' frames, which share the hand's orientation
    // (prismatic joints, no rotation), so both read the same distance. 0.03 is 3 mm of finger
    // separation.
    const OPENING_TOL: f64 = 0.03;
    for t in CLOSE_STEPS {
        report.within(
            "3 dynamics",
            format!(
                "sawyer ({id}): gripper opening obs[3] after {t} steps of action [0, 0, 0, 1] from reset"
            ),
            close.0.obs[t - 1][3],
            close.1.obs[t - 1][3],
            OPENING_TOL,
        );
    }

    let lag_row = |r: &Rollout| {
        let [x, y, z] = r.lag(LAG_STEPS);
        format!("{} / {} / {}", num(x), num(y.abs()), num(z.abs()))
    };
    report.side_by_side(
        "3 dynamics",
        format!("sawyer ({id}): hand − mocap after {LAG_STEPS} steps of action [1, 0, 0, −1] from reset: x / |y| / |z|, m"),
        lag_row(&lag.0),
        lag_row(&lag.1),
    );

    let errors: Vec<String> = REPLAY_STEPS
        .iter()
        .map(|&t| num(obs_error(&replay.0, &replay.1, t, 0..3)))
        .collect();
    report.side_by_side(
        "3 dynamics",
        format!(
            "sawyer ({id}): open-loop replay of {} uniform random actions from reset, max hand-coordinate difference after {} steps, m",
            REPLAY_STEPS[3],
            REPLAY_STEPS.map(|t| t.to_string()).join(" / ")
        ),
        errors.join(" / "),
        "(reference)".into(),
    );
    report.side_by_side(
        "3 dynamics",
        format!(
            "sawyer ({id}): the same replay, max puck-coordinate difference after {} steps, m (puck moved {} in mpdt, {} in Meta-World)",
            REPLAY_STEPS[3],
            num(displacement(&replay.0)),
            num(displacement(&replay.1))
        ),
        num(obs_error(&replay.0, &replay.1, REPLAY_STEPS[3], 4..7)),
        "(reference)".into(),
    );
}

/// How far the puck (obs[4:7]) ended from where the reset put it, m.
fn displacement(r: &Rollout) -> f64 {
    let last = r.obs.last().expect("at least one step");
    (4..7)
        .map(|k| (last[k] - r.reset[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}
