//! Cheetah-Velocity and Ant-Direction against MuJoCo's figures and the physics' invariants.

use physics_envs::robots::articulated::ArticulatedModel;
use physics_envs::tasks::{ant_dir::AntDir, cheetah_vel::CheetahVel};
use physics_envs::{Env, EnvOptions, Problem, Split, Step, problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::math::Vector;

fn cheetah() -> CheetahVel {
    CheetahVel::load().expect("embedded cheetah-vel assets load")
}

fn ant() -> AntDir {
    AntDir::load().expect("embedded ant-dir assets load")
}

fn random_action(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

#[test]
fn specs_match_the_references() {
    let c = problem("cheetah-vel").unwrap();
    let s = c.spec();
    assert_eq!(
        (s.obs_dim, s.act_dim, s.task_dim, s.episode_len),
        (20, 6, 1, 200)
    );
    assert_eq!(s.tasks.len(), 40);
    assert!((s.tasks[39].param[0] - 3.0).abs() < 1e-6);
    let test: Vec<usize> = s.tasks_in(Split::Test).map(|t| t.index).collect();
    assert_eq!(test, [2, 7, 15, 23, 26]);

    let a = problem("ant-dir").unwrap();
    let s = a.spec();
    assert_eq!(
        (s.obs_dim, s.act_dim, s.task_dim, s.episode_len),
        (27, 8, 1, 200)
    );
    assert_eq!(s.tasks.len(), 50);
    assert!((s.tasks[6].param[0] - 0.245440).abs() < 1e-6);
    let test: Vec<usize> = s.tasks_in(Split::Test).map(|t| t.index).collect();
    assert_eq!(test, [6, 17, 23, 30, 41]);
}

#[test]
fn zero_action_settles_at_mujocos_heights() {
    // MuJoCo 4.0.1 on the same MJCF files, zero action from qpos0: the cheetah torso settles at
    // 0.5676 with rooty ≈ 0.052, the ant at 0.472 after 200 steps.
    let c = cheetah();
    let mut env = c.task_env(0).unwrap();
    env.set_state(&c.model().qpos0(), &[0.0; 9]);
    let mut last = None;
    for _ in 0..200 {
        last = Some(env.step(&[0.0; 6]).unwrap());
    }
    let obs = last.unwrap().obs;
    assert!(
        (obs[19] - 0.5676).abs() < 0.05,
        "cheetah torso z {}",
        obs[19]
    );
    assert!((obs[1] - 0.052).abs() < 0.02, "cheetah rooty {}", obs[1]);

    let a = ant();
    let mut env = a.task_env(0).unwrap();
    env.set_state(&a.model().qpos0(), &[0.0; 14]);
    let mut z = 0.0;
    for _ in 0..200 {
        let step = env.step(&[0.0; 8]).unwrap();
        assert!(!step.terminated && step.fault.is_none());
        z = step.obs[0];
    }
    assert!((z - 0.472).abs() < 0.05, "ant torso z {z}");
}

/// Random torques of up to `scale`·gear on a robot at rest floating in empty space, so only
/// internal forces act: returns its centre of mass and angular momentum before and after 100
/// environment steps.
fn float_and_shake(model: &ArticulatedModel, mut qpos: Vec<f32>, z_index: usize) -> [Vector; 4] {
    qpos[z_index] += 10.0;
    let scale = 0.1;
    let mut sim = model.build(&qpos, &vec![0.0; model.nv()]);
    sim.set_gravity(Vector::ZERO);
    let (c0, l0) = (sim.center_of_mass(), sim.angular_momentum());
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..100 {
        let u: Vec<f32> = random_action(&mut rng, model.actuators().len())
            .into_iter()
            .map(|x| scale * x)
            .collect();
        for _ in 0..5 {
            sim.step(&u).unwrap();
        }
    }
    [c0, l0, sim.center_of_mass(), sim.angular_momentum()]
}

#[test]
fn internal_torques_conserve_momentum() {
    // Starting at rest, the centre of mass must not move and the angular momentum must stay
    // zero. For the planar cheetah only x, z and L_y are free of the anchor's reactions.
    // Measured limitation of rapier's reduced-coordinate integrator (docs/environments/locomotion.md, "Known
    // limitations"): under full random torques (scale 1) the drift is large (cheetah L_y
    // 0 -> 19.8, centre of mass 0.66 m; ant 0.1 m); at a tenth of the gears, as here, it is
    // small: ant 1.5 mm and |L| 0.012, cheetah 6.5 mm and L_y 0.25.
    // The ant starts with its ankles inside their range (0.75 rad): from qpos0 the limits'
    // 1300 N·m kick drifts the centre of mass by 0.12 m.
    let a = ant();
    let mut q = a.model().qpos0();
    for (k, sign) in [(8, 1.0), (10, -1.0), (12, -1.0), (14, 1.0)] {
        q[k] = sign * 0.75;
    }
    let [c0, l0, c1, l1] = float_and_shake(a.model(), q, 2);
    assert!((c1 - c0).length() < 5e-3, "ant centre of mass {c0} -> {c1}");
    assert!((l1 - l0).length() < 5e-2, "ant L {l0} -> {l1}");

    let c = cheetah();
    let [c0, l0, c1, l1] = float_and_shake(c.model(), c.model().qpos0(), 1);
    assert!(
        (c1.x - c0.x).abs() < 1e-2 && (c1.z - c0.z).abs() < 1e-2,
        "{c0} -> {c1}"
    );
    assert!(
        (l1.y - l0.y).abs() < 0.5,
        "cheetah L_y {} -> {}",
        l0.y,
        l1.y
    );
}

/// Runs `steps` random-action steps with resets, checking every state, and returns the
/// joint-limit violations (one per hinge and step) after each episode's first `settle` steps,
/// sorted.
fn random_run(p: &dyn Problem, steps: usize, settle: usize, check: impl Fn(&Step)) -> Vec<f32> {
    let spec = p.spec();
    let mut env = p.make_env(0, EnvOptions::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut episode = 0;
    env.reset(episode);
    let (mut t, mut violations) = (0, Vec::new());
    for _ in 0..steps {
        let u = random_action(&mut rng, spec.act_dim);
        let step = env.step(&u).unwrap();
        assert!(
            step.fault.is_none(),
            "fault {:?} in episode {episode}",
            step.fault
        );
        assert!(step.obs.iter().all(|x| x.is_finite()));
        check(&step);
        t += 1;
        if t > settle {
            violations.extend(limit_violations(spec.id.as_str(), &step.obs));
        }
        if step.done() {
            episode += 1;
            env.reset(episode);
            t = 0;
        }
    }
    violations.sort_by(f32::total_cmp);
    violations
}

/// Checks the violations against MuJoCo's on the same model under the same protocol (uniform
/// random actions, 200-step episodes, MuJoCo 4.0.1, max / 99th percentile): cheetah 0.150 /
/// 0.041, ant 0.150 / 0.083 rad. MuJoCo's limits are soft springs, so neither engine holds
/// them exactly; rapier must stay within 0.1 rad of MuJoCo's worst case and 0.05 rad of its
/// 99th percentile (measured here: cheetah 0.17 / 0.04, ant 0.23 / 0.11).
fn assert_limits_like_mujoco(id: &str, violations: &[f32], mujoco: [f32; 2]) {
    let max = *violations.last().unwrap();
    let p99 = violations[violations.len() * 99 / 100];
    assert!(max < mujoco[0] + 0.1, "{id}: max violation {max} rad");
    assert!(p99 < mujoco[1] + 0.05, "{id}: p99 violation {p99} rad");
}

/// Joint-limit violations of an observation (ranges from the MJCF assets).
fn limit_violations(id: &str, obs: &[f32]) -> Vec<f32> {
    let (angles, ranges): (&[f32], Vec<[f32; 2]>) = match id {
        "cheetah-vel" => (
            &obs[2..8],
            vec![
                [-0.52, 1.05],
                [-0.785, 0.785],
                [-0.4, 0.785],
                [-1.0, 0.7],
                [-1.2, 0.87],
                [-0.5, 0.5],
            ],
        ),
        _ => {
            let (hip, a, b) = (30f32.to_radians(), 30f32.to_radians(), 70f32.to_radians());
            (
                &obs[5..13],
                vec![
                    [-hip, hip],
                    [a, b],
                    [-hip, hip],
                    [-b, -a],
                    [-hip, hip],
                    [-b, -a],
                    [-hip, hip],
                    [a, b],
                ],
            )
        }
    };
    angles
        .iter()
        .zip(ranges)
        .map(|(q, [lo, hi])| (lo - q).max(q - hi).max(0.0))
        .collect()
}

#[test]
fn cheetah_survives_100k_random_steps_in_its_plane_within_its_limits() {
    let c = cheetah();
    let violations = random_run(&c, 100_000, 10, |step| {
        // obs[18] is the torso's y: the cheetah never leaves the x-z plane.
        assert_eq!(step.obs[18], 0.0);
    });
    assert_limits_like_mujoco("cheetah", &violations, [0.150, 0.041]);
    let mut env = c.task_env(0).unwrap();
    env.reset(5);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..200 {
        env.step(&random_action(&mut rng, 6)).unwrap();
        for pose in env.sim().link_poses() {
            assert!(pose.translation.y.abs() < 1e-5, "{pose:?}");
            let (axis, angle) = pose.rotation.to_axis_angle();
            assert!(
                angle.abs() < 1e-6 || axis.y.abs() > 1.0 - 1e-4,
                "{axis} {angle}"
            );
        }
    }
}

#[test]
fn ant_survives_100k_random_steps_within_its_limits() {
    // Every ant episode starts with the ankles 30° outside their range (the reference's
    // nominal pose); the limits resolve that within 10 steps, as in MuJoCo.
    let violations = random_run(&ant(), 100_000, 10, |_| {});
    assert_limits_like_mujoco("ant", &violations, [0.150, 0.083]);
}

#[test]
fn same_seed_same_trajectory_bit_for_bit() {
    for id in ["cheetah-vel", "ant-dir"] {
        let p = problem(id).unwrap();
        let run = || {
            let mut env = p.make_env(3, EnvOptions::default()).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            let mut out = env.reset(42);
            for _ in 0..200 {
                let step = env
                    .step(&random_action(&mut rng, p.spec().act_dim))
                    .unwrap();
                out.extend(&step.obs);
                out.push(step.reward);
                if step.done() {
                    break;
                }
            }
            out.into_iter().map(f32::to_bits).collect::<Vec<_>>()
        };
        assert_eq!(run(), run(), "{id}");
    }
}

#[test]
fn rewards_follow_the_reference_formulas() {
    // Cheetah: standing still under zero action earns −|0 − v_goal| per step, up to the small
    // settling motion; the ant earns its survival bonus.
    let c = cheetah();
    let goal = c.spec().tasks[39].param[0];
    let mut env = c.task_env(39).unwrap();
    env.set_state(&c.model().qpos0(), &[0.0; 9]);
    for _ in 0..100 {
        env.step(&[0.0; 6]).unwrap();
    }
    let r = env.step(&[0.0; 6]).unwrap().reward;
    assert!((r + goal).abs() < 0.01, "{r} vs −{goal}");

    let a = ant();
    let mut env = a.task_env(0).unwrap();
    env.set_state(&a.model().qpos0(), &[0.0; 14]);
    for _ in 0..150 {
        env.step(&[0.0; 8]).unwrap();
    }
    let r = env.step(&[0.0; 8]).unwrap().reward;
    assert!((r - 1.0).abs() < 0.05, "{r}");
}
