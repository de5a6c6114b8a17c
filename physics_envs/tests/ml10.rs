//! ML10's fixture scenes: the object point at reset and the success geometry of each joint.

use physics_envs::tasks::ml10::{MetaTask, Ml10, TASKS_PER_META_TASK};
use physics_envs::{EnvOptions, Problem};

fn position(kind: MetaTask) -> usize {
    MetaTask::ALL.iter().position(|&m| m == kind).unwrap() * TASKS_PER_META_TASK
}

/// Meta-World v2's observation at reset: the drawer's point at (x, 0.58, 0.14) with the drawer
/// 15 cm out, the window's handle at anchor + (−0.04, −0.095, 0), the button's cap face 0.193
/// above the box, the door handle's mesh centroid at anchor + (0.1907, −0.2071, 0) (MuJoCo's
/// compiled geom position), the goal slot zero, and the hand where its hand_init puts it
/// (window-open and button-press-topdown start at y 0.4).
#[test]
fn fixture_objects_start_where_meta_world_puts_them() {
    let p = Ml10::load().unwrap();
    for (kind, expected_hand_y) in [
        (MetaTask::DrawerClose, 0.6),
        (MetaTask::WindowOpen, 0.4),
        (MetaTask::ButtonPressTopdown, 0.4),
        (MetaTask::DoorOpen, 0.6),
    ] {
        for k in [0, 17, 49] {
            let task = position(kind) + k;
            let draw = p.tables()[task / TASKS_PER_META_TASK].draws[k].clone();
            let mut env = p.make_env(task, EnvOptions::default()).unwrap();
            let obs = env.reset(0);
            let expected = match kind {
                MetaTask::DrawerClose => [draw[0], 0.58, 0.14],
                MetaTask::WindowOpen => [draw[0] - 0.04, draw[1] - 0.095, draw[2]],
                MetaTask::ButtonPressTopdown => [draw[0], draw[1], draw[2] + 0.193],
                _ => [draw[0] + 0.1907, draw[1] - 0.2071, draw[2]],
            };
            for i in 0..3 {
                assert!(
                    (obs[4 + i] - expected[i]).abs() < 2e-3,
                    "{} task {k}: object {:?}, expected {expected:?}",
                    kind.id(),
                    &obs[4..7]
                );
            }
            assert!(
                (obs[1] - expected_hand_y).abs() < 0.01,
                "hand {:?}",
                &obs[..3]
            );
            assert_eq!(obs[36..39], [0.0; 3]);
            assert_eq!(obs[11..18], [0.0; 7]);
            let quat = &obs[7..11];
            match kind {
                MetaTask::DrawerClose | MetaTask::WindowOpen => assert_eq!(quat, [0.0; 4]),
                // The upright box's xquat (w, x, y, z); the door handle's frame (x, y, z, w).
                MetaTask::ButtonPressTopdown => {
                    let q = [0.7074, -0.7068, 0.0, 0.0];
                    assert!(
                        quat.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-3),
                        "{quat:?}"
                    )
                }
                _ => {
                    let q = [0.6908, -0.1506, 0.6909, 0.1512];
                    assert!(
                        quat.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-3),
                        "{quat:?}"
                    )
                }
            }
        }
    }
}

/// A hand that never touches anything leaves the fixtures at rest and earns no success: the
/// drawer stays 15 cm out, the window and the door shut, the button out (its spring holds it on
/// its limit).
#[test]
fn fixtures_rest_without_contact() {
    let p = Ml10::load().unwrap();
    for kind in [
        MetaTask::DrawerClose,
        MetaTask::WindowOpen,
        MetaTask::ButtonPressTopdown,
        MetaTask::DoorOpen,
    ] {
        let mut env = p
            .make_env(position(kind) + 3, EnvOptions::default())
            .unwrap();
        let start = env.reset(0);
        let mut last = start.clone();
        for _ in 0..100 {
            let step = env.step(&[0.0, 0.0, 0.0, -1.0]).unwrap();
            assert!(!step.success && step.fault.is_none());
            last = step.obs;
        }
        for i in 4..7 {
            assert!(
                (last[i] - start[i]).abs() < 1e-3,
                "{}: {:?} -> {:?}",
                kind.id(),
                &start[4..7],
                &last[4..7]
            );
        }
    }
}

/// The free objects at reset: sweep's block at its draw (its body origin is the bottom face,
/// 2 cm up, so it drops onto the table), and v2.0.0's basketball reset: the ball at its XML
/// position (0, 0.6, 0.03) whatever the draw, the arm kicked by the draw written into joints
/// j2-j4, so the first hand is far from hand_init.
#[test]
fn free_objects_start_where_meta_world_v2_puts_them() {
    let p = Ml10::load().unwrap();
    let sweep = position(MetaTask::Sweep) + 5;
    let draw = p.tables()[8].draws[5].clone();
    let mut env = p.make_env(sweep, EnvOptions::default()).unwrap();
    let obs = env.reset(0);
    assert!((obs[4] - draw[0]).abs() < 1e-4 && (obs[5] - draw[1]).abs() < 1e-4);
    assert!((obs[6] - 0.02).abs() < 1e-4, "{:?}", &obs[4..7]);
    assert_eq!(obs[7..11], [1.0, 0.0, 0.0, 0.0]);
    let mut last = obs;
    for _ in 0..30 {
        last = env.step(&[0.0, 0.0, 0.0, -1.0]).unwrap().obs;
    }
    assert!(
        last[6].abs() < 2e-3,
        "the block rests on the table: {:?}",
        &last[4..7]
    );

    let ball = position(MetaTask::Basketball) + 3;
    let mut env = p.make_env(ball, EnvOptions::default()).unwrap();
    let obs = env.reset(0);
    assert!((obs[4] - 0.0).abs() < 1e-4 && (obs[5] - 0.6).abs() < 1e-4);
    assert!((obs[6] - 0.03).abs() < 1e-4);
    let hand = &obs[..3];
    assert!(
        (hand[0] - 0.0).abs() > 0.1 || (hand[1] - 0.6).abs() > 0.1,
        "the v2 reset kicks the arm: hand {hand:?}"
    );

    // The peg's grasp point, 3 cm along and 1 cm above its centre, settles 5 mm onto the table;
    // the peg never turns (its quaternion stays (0, 0, 0, 1), scipy's order).
    let peg = position(MetaTask::PegInsertSide) + 7;
    let draw = p.tables()[6].draws[7].clone();
    let mut env = p.make_env(peg, EnvOptions::default()).unwrap();
    let obs = env.reset(0);
    assert!((obs[4] - (draw[0] + 0.03)).abs() < 1e-4 && (obs[5] - draw[1]).abs() < 1e-4);
    assert!((obs[6] - 0.03).abs() < 1e-4, "{:?}", &obs[4..7]);
    let mut last = obs;
    for _ in 0..30 {
        last = env.step(&[0.0, 0.0, 0.0, -1.0]).unwrap().obs;
    }
    assert!((last[6] - 0.025).abs() < 1e-3, "{:?}", &last[4..7]);
    assert_eq!(last[7..11], [0.0, 0.0, 0.0, 1.0]);
}
