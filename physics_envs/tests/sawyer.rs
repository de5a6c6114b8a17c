//! The Sawyer scene: the URDF arm's kinematics, the mocap hand, the grasp, and the ML1 tasks.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use physics_envs::robots::sawyer::{ARM_JOINTS, SawyerModel, SawyerScene, SceneParams};
use physics_envs::tasks::ml1::{Ml1, Ml1Kind};
use physics_envs::{Env, EnvOptions, EpisodeEnd, Split, problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::Vector;

const URDF: &str = include_str!("../../assets/sawyer/sawyer.urdf");

fn origin(o: &urdf_rs::Pose) -> Isometry3<f64> {
    let [r, p, y] = *o.rpy;
    Isometry3::from_parts(
        Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]),
        UnitQuaternion::from_euler_angles(r, p, y),
    )
}

/// The world pose of `link` with the arm at `q`, by multiplying the URDF's joint transforms
/// (origin, then the rotation about the joint axis) from the base; fingers at zero.
fn urdf_fk(robot: &urdf_rs::Robot, q: &[f64; 7], link: &str) -> Isometry3<f64> {
    let mut pose = Isometry3::identity();
    let mut chain = Vec::new();
    let mut current = link.to_string();
    while let Some(j) = robot.joints.iter().find(|j| j.child.link == current) {
        chain.push(j);
        current = j.parent.link.clone();
    }
    for j in chain.into_iter().rev() {
        pose *= origin(&j.origin);
        if let Some(k) = ARM_JOINTS.iter().position(|n| *n == j.name) {
            let axis =
                Unit::new_normalize(Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]));
            pose *= UnitQuaternion::from_axis_angle(&axis, q[k]);
        }
    }
    pose
}

/// One env step that moves the mocap by `gain`·(target − from), as a proportional policy does,
/// with gripper command `grip`.
fn steer(scene: &mut SawyerScene, from: Vector, target: [f32; 3], gain: f32, grip: f32) {
    scene.move_mocap([
        gain * (target[0] - from.x),
        gain * (target[1] - from.y),
        gain * (target[2] - from.z),
    ]);
    scene.step(grip).unwrap();
}

#[test]
fn forward_kinematics_matches_the_urdf_transforms() {
    let robot = urdf_rs::read_from_string(URDF).unwrap();
    let model = SawyerModel::load().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut configs = vec![[0.0; 7], model.params().arm.reset_qpos.map(f64::from)];
    for _ in 0..3 {
        configs.push(std::array::from_fn(|_| rng.random_range(-1.5..1.5)));
    }
    for q in configs {
        let mut scene = model.build_nominal();
        scene.set_arm_qpos(&q.map(|x| x as f32));
        let expected = urdf_fk(&robot, &q, "hand").translation.vector;
        let got = scene.hand_position();
        let err = (0..3)
            .map(|k| (f64::from(got[k]) - expected[k]).abs())
            .fold(0.0, f64::max);
        assert!(err <= 1e-5, "q = {q:?}: hand off by {err:.2e} m");
        let sites = scene.finger_sites();
        for (site, claw) in sites.iter().zip(["rightclaw", "leftclaw"]) {
            let p = urdf_fk(&robot, &q, claw) * nalgebra::Point3::new(0.045, 0.0, 0.0);
            let err = (0..3)
                .map(|k| (f64::from(site[k]) - p[k]).abs())
                .fold(0.0, f64::max);
            assert!(err <= 1e-5, "q = {q:?}: {claw} site off by {err:.2e} m");
        }
    }
}

/// The reset puts the hand at Meta-World's hand_init with the fingers open, and the hand then
/// follows the mocap to within 1 cm once it stops, anywhere in the tasks' workspace: with the
/// grasping problems' solver and with reach's own (`[solver.ml1-reach]`).
#[test]
fn hand_follows_the_mocap() {
    let grasping = SawyerModel::load().unwrap();
    let reach = Ml1::load(Ml1Kind::Reach).unwrap();
    assert_ne!(
        reach.model().params().physics,
        grasping.params().physics,
        "reach runs its own solver settings"
    );
    assert_hand_follows(&grasping);
    assert_hand_follows(reach.model());
}

fn assert_hand_follows(model: &SawyerModel) {
    let mut scene = model.build([0.0, 0.6, 0.02]);
    assert!(scene.hand_position().distance(Vector::new(0.0, 0.6, 0.2)) < 0.01);
    assert!((scene.gripper_opening() - 1.0).abs() < 1e-3);
    for target in [
        [0.1, 0.85, 0.3],
        [-0.1, 0.5, 0.1],
        [0.2, 0.7, 0.25],
        [0.0, 0.6, 0.05],
    ] {
        for _ in 0..40 {
            let m = scene.mocap_position();
            steer(&mut scene, m, target, 100.0, -1.0);
        }
        for _ in 0..40 {
            scene.step(-1.0).unwrap();
        }
        let err = scene.hand_position().distance(scene.mocap_position());
        assert!(
            err < 0.01,
            "target {target:?}: hand {err:.4} m from the mocap"
        );
    }
}

/// Closing on the puck and lifting the hand 12 cm lifts the puck at least 10 cm, slipping
/// under 2 cm (1.2 cm measured, in the first steps of the lift): the grasp is pad friction
/// against gravity, nothing else holds it.
#[test]
fn gripper_holds_the_puck_while_lifting() {
    let model = SawyerModel::load().unwrap();
    let mut scene = model.build([0.0, 0.6, 0.02]);
    let go = |scene: &mut SawyerScene, t: [f32; 3], grip, n| {
        for _ in 0..n {
            let h = scene.hand_position();
            steer(scene, h, t, 10.0, grip);
        }
    };
    go(&mut scene, [0.0, 0.6, 0.12], -1.0, 60);
    go(&mut scene, [0.0, 0.6, 0.05], -1.0, 60);
    go(&mut scene, [0.0, 0.6, 0.05], 1.0, 25);
    let (puck0, hand0) = (scene.object_pose().translation, scene.hand_position());
    let opening = scene.gripper_opening();
    assert!(
        (0.4..0.6).contains(&opening),
        "closed on the puck: opening {opening}"
    );
    go(&mut scene, [0.0, 0.6, 0.17], 1.0, 60);
    let hand_rise = scene.hand_position().z - hand0.z;
    let lift = scene.object_pose().translation.z - puck0.z;
    assert!(hand_rise >= 0.1, "the hand rose {hand_rise:.3} m");
    assert!(
        lift >= 0.1 && hand_rise - lift < 0.02,
        "hand rose {hand_rise:.3} m, the puck {lift:.3} m"
    );
    go(&mut scene, [0.0, 0.6, 0.17], -1.0, 40);
    assert!(
        scene.object_pose().translation.z < 0.03,
        "released, the puck falls back"
    );
}

/// Folding the fixed links (`[physics] fold_fixed_links`) changes how rapier stores the arm,
/// not its physics: the folded bodies carry the summed mass, the reset ends in the same state,
/// and the arm follows the same trajectory (4e-5 m measured) with the gripper held open.
#[test]
fn folding_fixed_links_keeps_the_dynamics() {
    let mut params = SceneParams::load().unwrap();
    assert!(
        params.physics.fold_fixed_links,
        "the scene folds by default"
    );
    params.physics.fold_fixed_links = false;
    let unfolded = SawyerModel::with_params(params).unwrap();
    let folded = SawyerModel::load().unwrap();
    let puck = [0.02, 0.62, 0.02];
    let (mut a, mut b) = (unfolded.build(puck), folded.build(puck));
    assert_eq!((a.bodies().len(), b.bodies().len()), (15, 10));
    let mass = |s: &SawyerScene| s.bodies().iter().map(|(_, m)| m.mass()).sum::<f32>();
    assert!(
        (mass(&a) - mass(&b)).abs() < 1e-4,
        "{} vs {}",
        mass(&a),
        mass(&b)
    );
    let gap = |a: &SawyerScene, b: &SawyerScene| {
        let frames = a.link_frames().into_iter().zip(b.link_frames());
        let links = frames.map(|((_, p), (_, q))| p.translation.distance(q.translation));
        let puck = a
            .object_pose()
            .translation
            .distance(b.object_pose().translation);
        links.fold(puck, f32::max)
    };
    assert!(
        gap(&a, &b) < 1e-4,
        "home states differ by {} m",
        gap(&a, &b)
    );
    for t in [[0.1, 0.7, 0.25], [-0.1, 0.5, 0.08], [0.02, 0.62, 0.12]] {
        for _ in 0..40 {
            for s in [&mut a, &mut b] {
                let h = s.hand_position();
                steer(s, h, t, 10.0, -1.0);
            }
            let g = gap(&a, &b);
            assert!(g < 1e-4, "towards {t:?}: the builds are {g} m apart");
        }
    }
}

/// A finger moves as its slide joint integrates the actuator force: one env step of closing
/// from the home state equals the solver's semi-implicit steps (damping implicit, one per
/// substep) of (armature + claw mass)·q̈ = kp·(1 − q) − damping·q̇, from the finger's velocity
/// there, within 3 %: the open finger rests pressed into its soft open limit
/// (`[gripper] limit_hz`), whose push-back the integration leaves out (1.2 % at 20 Hz). The reaction on the hand must not slow it:
/// rapier mis-applies a force on a massless multibody link, and before the fixed links were
/// folded the reaction sat on the massless `hand` and the first step moved 0.22 mm, not 0.37.
#[test]
fn a_finger_integrates_its_actuator_force() {
    let model = SawyerModel::load().unwrap();
    let p = model.params();
    let mut scene = model.build([0.0, 0.6, 0.02]);
    let start = scene.finger_qpos()[0];
    let v0 = scene.finger_qvel()[0];
    scene.step(1.0).unwrap();
    let moved = scene.finger_qpos()[0] - start;
    let (g, physics) = (&p.gripper, &p.physics);
    let claw = scene
        .bodies()
        .into_iter()
        .find(|(n, _)| n == "rightclaw")
        .unwrap()
        .1;
    let inertia = g.armature + claw.mass();
    let dt = physics.timestep / physics.solver_iterations as f32;
    let (mut q, mut v) = (start, v0);
    for _ in 0..physics.solver_iterations {
        v = (v + dt * g.kp * (1.0 - q) / inertia) / (1.0 + dt * g.damping / inertia);
        q += dt * v;
    }
    let expected = q - start;
    assert!(
        (moved - expected).abs() < 0.03 * expected,
        "the right finger moved {moved:.3e} m in one step, its joint integrates {expected:.3e}"
    );
}

#[test]
fn ml1_tasks_splits_and_observations() {
    for kind in Ml1Kind::ALL {
        let p = problem(kind.id()).unwrap();
        let spec = p.spec();
        assert_eq!((spec.obs_dim, spec.act_dim, spec.task_dim), (39, 4, 3));
        assert_eq!(spec.tasks.len(), 50);
        let test: Vec<usize> = spec.tasks_in(Split::Test).map(|t| t.index).collect();
        // The author's gen_splits.py recipe (seeds: pick-place 1, push 2, reach 8).
        let (author, len) = match kind {
            Ml1Kind::Reach => ([8, 17, 26, 30, 40], 501),
            Ml1Kind::Push => ([4, 11, 24, 35, 45], 501),
            Ml1Kind::PickPlace => ([2, 19, 28, 32, 46], 101),
        };
        assert_eq!(test, author, "{}", kind.id());
        assert_eq!(spec.episode_len, len);
        assert_eq!(spec.episode_end, EpisodeEnd::Success);
        assert_eq!(spec.tasks[0].param[..2], [0.0078, 0.8419]);
        let z = spec.tasks[0].param[2];
        match kind {
            Ml1Kind::Push => assert_eq!(z, 0.02),
            _ => assert_eq!(z, 0.2213),
        }
        let ml1 = Ml1::load(kind).unwrap();
        let mut env = ml1.task_env(3).unwrap();
        let obs = env.reset(0);
        assert_eq!(
            obs[..18],
            obs[18..36],
            "the previous frame equals the first at reset"
        );
        assert_eq!(
            obs[7..11],
            [0.0, 0.0, 0.0, 1.0],
            "upright puck, scalar-last"
        );
        assert!((obs[4] - -0.0753).abs() > 0.1 || (obs[4] - 0.0753).abs() < 1e-3);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut wrapped = p.make_env(3, EnvOptions::default()).unwrap();
        let mut prev = wrapped.reset(1);
        for t in 0..len {
            let a: Vec<f32> = (0..4).map(|_| rng.random_range(-1.0..=1.0)).collect();
            let step = wrapped.step(&a).unwrap();
            assert!(step.fault.is_none());
            assert_eq!(step.obs[36..39], [0.0; 3]);
            assert_eq!(step.obs[18..36], prev[..18]);
            assert!((0.0..=10.0).contains(&step.reward));
            assert_eq!(step.terminated, step.success);
            assert_eq!(step.truncated, t + 1 == len);
            if step.done() {
                break;
            }
            prev = step.obs;
        }
        assert_eq!(env.privileged().goal, spec.tasks[3].param);
    }
}

/// Steers the hand of reach task `task` straight to the hidden goal: the first step whose
/// success test holds ends the episode (`terminated`, the author's Meta-World copy), a further
/// step is refused, and under `EpisodeEnd::TimeLimit` the same episode runs on.
#[test]
fn ml1_episodes_end_at_the_first_success() {
    let p = problem("ml1-reach").unwrap();
    let run = |options: EnvOptions| {
        let mut env = p.make_env(8, options).unwrap();
        let mut obs = env.reset(0);
        let goal = env.privileged().goal;
        let mut steps = Vec::new();
        for _ in 0..p.spec().episode_len {
            let a: Vec<f32> = (0..3)
                .map(|k| (10.0 * (goal[k] - obs[k])).clamp(-1.0, 1.0))
                .chain([0.0])
                .collect();
            let step = env.step(&a).unwrap();
            obs = step.obs.clone();
            let done = step.done();
            steps.push(step);
            if done {
                break;
            }
        }
        (env, steps)
    };
    let (mut env, steps) = run(EnvOptions::default());
    let first = steps
        .iter()
        .position(|s| s.success)
        .expect("the hand reaches the goal");
    assert_eq!(
        steps.len(),
        first + 1,
        "the episode ends at the first success"
    );
    assert!(steps[first].terminated && !steps[first].truncated);
    assert!(first < 100, "{first} steps");
    assert!(
        env.step(&[0.0; 4]).is_err(),
        "a finished episode refuses steps"
    );
    let (_, long) = run(EnvOptions::default().episode_end(EpisodeEnd::TimeLimit));
    assert_eq!(long.len(), 501);
    assert!(long.iter().all(|s| !s.terminated));
    assert!(long[first].success && long[500].truncated);
}
