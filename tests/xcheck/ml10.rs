//! The ML10 rows for the seven meta-tasks ML10 adds to ML1's three (reach, push and
//! pick-place are ML1's rewards and experts, checked in `sawyer.rs`): mpdt's v2 rewards and
//! success tests on Meta-World v3's own transitions of its scripted policies (check 2), mpdt's
//! task parameter against Meta-World's `_target_pos`, and the scripted experts on both
//! simulators with the same frozen draws (check 4). The Meta-World side is `metaworld_side.py`.

use physics_envs::tasks::ml1::Outcome;
use physics_envs::tasks::ml10::{MetaTask, MetaTaskScene, Ml10, TASKS_PER_META_TASK};
use physics_envs::tasks::ml10_fixture::FixtureState;
use physics_envs::tasks::ml10_object::{ObjectState, PEG_HEAD_INIT};
use physics_envs::{Problem, Split};
use rapier3d::prelude::Vector;
use serde_json::{Value, json};

use data_gen::experts::metaworld::ScriptedTask;

use crate::sawyer::{RewardTally, caging_input, expert_rows, first_success, position_error};
use crate::{Report, floats, num, python};

/// Meta-World v3's env of each meta-task ML10 adds (the v2 classes of the author's copy; the
/// top-down button class, as there).
fn env_name(kind: MetaTask) -> Option<&'static str> {
    match kind {
        MetaTask::Reach | MetaTask::Push | MetaTask::PickPlace => None,
        MetaTask::DoorOpen => Some("door-open-v3"),
        MetaTask::DrawerClose => Some("drawer-close-v3"),
        MetaTask::ButtonPressTopdown => Some("button-press-topdown-v3"),
        MetaTask::PegInsertSide => Some("peg-insert-side-v3"),
        MetaTask::WindowOpen => Some("window-open-v3"),
        MetaTask::Sweep => Some("sweep-v3"),
        MetaTask::Basketball => Some("basketball-v3"),
    }
}

/// Number of 3-vectors after the four scalars of a flat input.
const VECTORS: usize = 18;

/// What the reward of `kind` reads at one recorded step, flat: grip `a[3]`, opening `obs[3]`,
/// the fixture joint's coordinate and button-press-topdown's press depth, then the object
/// `obs[4:7]`, its reset value as the class's reward reads it, the tool centre now and at
/// reset, the live pads (twice: the init pads are live views in Meta-World), the target, the
/// window's anchor, the hand `obs[0:3]`, and peg-insert-side's head, collision-box corners and
/// `peg_head_pos_init`.
fn flat_inputs(kind: MetaTask, episode: &Value, step: &Value) -> Vec<f32> {
    let zero = json!([0.0, 0.0, 0.0]);
    // window-open reads the handle at reset for its reach margin and the window body (its
    // obj_init_pos) for its in-place margin; the others read obj_init_pos.
    let (obj_init, anchor) = match kind {
        MetaTask::WindowOpen => (&episode["handle_init"], &episode["obj_init"]),
        _ => (&episode["obj_init"], &zero),
    };
    let sites = step["sites"].as_array().expect("sites");
    let site = |i: usize| sites.get(i).unwrap_or(&zero);
    let mut x = vec![
        floats(&step["action"])[3] as f32,
        step["opening"].as_f64().expect("opening") as f32,
        step["q"].as_f64().expect("q") as f32,
        episode["press_depth"].as_f64().expect("press_depth") as f32,
    ];
    for v in [
        &step["obj"],
        obj_init,
        &step["tcp"],
        &episode["tcp_init"],
        &step["pads"][0],
        &step["pads"][1],
        &step["pads_init"][0],
        &step["pads_init"][1],
        &step["target"],
        anchor,
        &step["hand"],
        site(0),
        site(1),
        site(2),
        site(3),
        site(4),
        &episode["peg_head_init"],
    ] {
        x.extend(floats(v).iter().map(|&c| c as f32));
    }
    debug_assert_eq!(x.len(), 4 + 3 * (VECTORS - 1));
    x
}

/// Whether a success flag may differ at `x` because Meta-World v3 changed the test:
/// button-press-topdown succeeds within 0.024 of the hole there, within 0.02 in v2 (mpdt).
fn in_v3_success_band(kind: MetaTask, x: &[f32]) -> bool {
    // obj z is input 6, the target's (vector 8) z input 30 (see flat_inputs).
    kind == MetaTask::ButtonPressTopdown && (0.02..=0.024).contains(&(x[30] - x[6]).abs())
}

/// mpdt's reward and success of `kind` on a [`flat_inputs`] vector.
fn evaluate(kind: MetaTask, x: &[f32]) -> Outcome {
    let v = |i: usize| Vector::new(x[4 + 3 * i], x[5 + 3 * i], x[6 + 3 * i]);
    match kind.scene() {
        MetaTaskScene::Fixture(f) => f.evaluate(&FixtureState {
            obj: v(0),
            obj_init: v(1),
            tcp: v(2),
            tcp_init: v(3),
            target: v(8),
            anchor: v(9),
            grip: x[0],
            hand: v(10),
            opening: x[1],
            q: x[2],
            press_depth: x[3],
        }),
        MetaTaskScene::Object(o) => o.evaluate(&ObjectState {
            caging: caging_input(x[0], v),
            opening: x[1],
            target: v(8),
            // The collision boxes' corners come as (zero, one) pairs.
            head: v(11),
            head_init: v(16),
            prisms: [[v(12), v(13)], [v(14), v(15)]],
        }),
        MetaTaskScene::Puck(_) => unreachable!("ML1's scenes are checked in sawyer.rs"),
    }
}

/// Check 2 for ML10: on the five test tasks of each added meta-task, Meta-World v3's env
/// (`reward_function_version` v2) with mpdt's frozen draw runs its scripted policy for 500
/// steps; mpdt's reward of every step, from what Meta-World's reward read there, agrees with
/// Meta-World's within 1e-5 plus the f32 input-rounding allowance, and the success flags
/// agree. A row per meta-task also compares mpdt's task parameter c with `_target_pos`.
pub fn check_rewards(report: &mut Report, ml10: &Ml10) {
    for (m, table) in ml10.tables().iter().enumerate() {
        let kind = table.kind;
        let Some(env) = env_name(kind) else { continue };
        let positions = &table.test;
        let answer = python::metaworld_job(
            &format!("ml10-{env}-rewards"),
            &json!({"kind": "rewards", "env": env, "steps": 500,
                    "tasks": positions.iter().map(|&k| &table.draws[k]).collect::<Vec<_>>()}),
        );
        let (mut tally, mut flips, mut c_error) = (RewardTally::default(), 0u32, 0.0f64);
        let (mut head_gap, mut banded) = (0.0f64, 0u32);
        for (episode, &k) in answer["episodes"]
            .as_array()
            .expect("episodes")
            .iter()
            .zip(positions)
        {
            let task = &ml10.spec().tasks[m * TASKS_PER_META_TASK + k];
            assert_eq!(task.split, Split::Test, "{} position {k}", kind.id());
            let c = Vector::new(task.param[0], task.param[1], task.param[2]);
            // v3 reads peg_head_pos_init before placing the peg: after the first episode, where
            // the previous one left it. Its reward reads that value, so the check feeds it;
            // mpdt's env uses the first reset's (PEG_HEAD_INIT).
            if kind == MetaTask::PegInsertSide {
                let head = floats(&episode["peg_head_init"]);
                head_gap = head_gap.max(position_error(Vector::from_array(PEG_HEAD_INIT), &head));
            }
            for step in episode["steps"].as_array().expect("steps") {
                let theirs = step["reward"].as_f64().expect("reward");
                let x = flat_inputs(kind, episode, step);
                let ours = evaluate(kind, &x);
                tally.add(&x, theirs, |x| evaluate(kind, x).reward);
                c_error = c_error.max(position_error(c, &floats(&step["target"])));
                if ours.success != step["success"].as_bool().expect("success") {
                    if in_v3_success_band(kind, &x) {
                        banded += 1;
                    } else {
                        flips += 1;
                    }
                }
            }
        }
        tally.row(
            report,
            format!("ml10 {} (test positions {positions:?})", kind.id()),
            env,
        );
        if kind == MetaTask::PegInsertSide {
            report.side_by_side(
                "2 reward",
                format!(
                    "ml10 {}: max coordinate gap between Meta-World v3's peg_head_pos_init (read before the peg is placed, so where the previous episode left it) and mpdt's {PEG_HEAD_INIT:?}, m; the rows above feed v3's",
                    kind.id()
                ),
                num(head_gap),
                num(0.0),
            );
        }
        report.within(
            "2 reward",
            format!(
                "ml10 {}: steps whose success flag differs{}",
                kind.id(),
                if kind == MetaTask::ButtonPressTopdown {
                    format!(" beyond the {banded} with the button 0.02-0.024 from the hole (v3 raised v2's success threshold 0.02 to 0.024)")
                } else {
                    String::new()
                }
            ),
            f64::from(flips),
            0.0,
            0.0,
        );
        report.within(
            "2 reward",
            format!(
                "ml10 {}: max |c − _target_pos| over those steps (mpdt's task parameter against the goal Meta-World's reward reads), m",
                kind.id()
            ),
            c_error,
            0.0,
            1e-4,
        );
    }
}

/// Check 4 for ML10: Meta-World's scripted policy on Meta-World's env and mpdt's on rapier, on
/// the 50 frozen draws of each added meta-task (goal visible to both policies).
pub fn check_experts(report: &mut Report, ml10: &Ml10) {
    for (m, table) in ml10.tables().iter().enumerate() {
        let Some(env) = env_name(table.kind) else {
            continue;
        };
        let expert = ScriptedTask::for_meta_task(table.kind);
        let ours: Vec<Option<usize>> = (0..TASKS_PER_META_TASK)
            .map(|k| first_success(ml10, m * TASKS_PER_META_TASK + k, expert))
            .collect();
        let answer = python::metaworld_job(
            &format!("ml10-{env}-experts"),
            &json!({"kind": "experts", "env": env, "tasks": table.draws}),
        );
        expert_rows(
            report,
            &format!("ml10 {}", table.kind.id()),
            env,
            &ours,
            &answer,
        );
    }
}
