//! The ML10 rows for the seven meta-tasks ML10 adds to ML1's three (reach, push and
//! pick-place are ML1's rewards and experts, checked in `sawyer.rs`): the fixtures' geometry,
//! joints, link inertia and sites at reset against Meta-World's compiled model (check 1),
//! mpdt's v2 rewards and
//! success tests on Meta-World v3's own transitions of its scripted policies (check 2), mpdt's
//! task parameter against Meta-World's `_target_pos`, and the scripted experts on both
//! simulators with the same frozen draws (check 4). The Meta-World side is `metaworld_side.py`.

use physics_envs::robots::fixture::ColliderSpec;
use physics_envs::tasks::ml1::Outcome;
use physics_envs::tasks::ml10::{MetaTask, MetaTaskScene, Ml10, TASKS_PER_META_TASK};
use physics_envs::tasks::ml10_fixture::FixtureState;
use physics_envs::tasks::ml10_object::{ObjectState, PEG_HEAD_INIT};
use physics_envs::{Problem, Split};
use rapier3d::prelude::{Pose, Vector};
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

/// A world-frame bounding box (min, max).
type Aabb = ([f64; 3], [f64; 3]);

fn aabb_of(v: &Value) -> Aabb {
    let corner = |c: &Value| {
        let f = floats(c);
        [f[0], f[1], f[2]]
    };
    (corner(&v["min"]), corner(&v["max"]))
}

/// The largest coordinate gap between two boxes' corners.
fn corner_gap(a: &Aabb, b: &Aabb) -> f64 {
    (0..3)
        .map(|k| (a.0[k] - b.0[k]).abs().max((a.1[k] - b.1[k]).abs()))
        .fold(0.0, f64::max)
}

/// The world-frame box of each collider in `colliders`, on a body at `pose`.
fn collider_boxes(colliders: &[ColliderSpec], pose: Pose) -> Vec<Aabb> {
    colliders
        .iter()
        .map(|c| {
            let b = c.builder();
            let aabb = b.shape.compute_aabb(&(pose * b.position));
            let f = |v: Vector| v.to_array().map(f64::from);
            (f(aabb.mins), f(aabb.maxs))
        })
        .collect()
}

/// Matches each box of `ours` to the nearest unused one of `theirs` and returns the largest
/// corner gap of those pairs.
fn matched_gap(ours: &[Aabb], theirs: &Value) -> f64 {
    let mut free: Vec<Aabb> = theirs
        .as_array()
        .expect("geoms")
        .iter()
        .map(aabb_of)
        .collect();
    let mut worst = 0.0f64;
    for b in ours {
        let Some((i, gap)) = free
            .iter()
            .map(|t| corner_gap(b, t))
            .enumerate()
            .min_by(|x, y| x.1.total_cmp(&y.1))
        else {
            break;
        };
        worst = worst.max(gap);
        free.swap_remove(i);
    }
    worst
}

/// Rows comparing one group of colliders (the housing's or the link's) with MuJoCo's.
fn geom_rows(report: &mut Report, what: String, ours: &[Aabb], theirs: &Value, other: &Value) {
    let count = theirs.as_array().expect("geoms").len();
    report.asserted(
        "1 model",
        format!("{what}: collision geoms (mpdt, MuJoCo; MuJoCo's of other shapes: {other})"),
        ours.len().to_string(),
        count.to_string(),
        "equal".into(),
        ours.len() == count,
    );
    report.within(
        "1 model",
        format!("{what}: world bounding boxes matched one to one, max corner gap, m"),
        matched_gap(ours, theirs),
        0.0,
        GEOMETRY_TOLERANCE,
    );
}

/// Geometry is typed from the XML to 0.1 mm or better.
const GEOMETRY_TOLERANCE: f64 = 1e-4;

/// Check 1 for ML10's fixtures: where the first test task's reset puts each fixture, in mpdt
/// and in Meta-World v3's compiled model. The collision geoms' world bounding boxes of the
/// housing and of the link are matched one to one (each mpdt collider to the nearest unused
/// MuJoCo geom); the origins of the parts and the link that are MuJoCo bodies, the joint's
/// world anchor and axis, nominal range, damping, stiffness and spring reference, the link's
/// mass, centre of mass and principal inertia, and the named sites are compared.
pub fn check_geometry(report: &mut Report, ml10: &Ml10) {
    for (m, table) in ml10.tables().iter().enumerate() {
        let Some(env) = env_name(table.kind) else {
            continue;
        };
        let index = m * TASKS_PER_META_TASK + table.test[0];
        let Some(fixture) = ml10.fixture_at_reset(index).expect("task exists") else {
            continue;
        };
        let (spec, anchor) = (fixture.fixture.spec(), fixture.fixture.anchor());
        let parts: Vec<(&str, Pose)> = spec
            .part
            .iter()
            .map(|p| {
                let pose = anchor * Pose::from_translation(Vector::from_array(p.pos));
                (p.name.as_str(), pose)
            })
            .collect();
        let housing: Vec<Aabb> = spec
            .part
            .iter()
            .zip(&parts)
            .flat_map(|(p, (_, pose))| collider_boxes(&p.colliders, *pose))
            .collect();
        let joints: Vec<&String> = spec.link.iter().map(|l| &l.joint.name).collect();
        let names: Vec<&String> = spec
            .part
            .iter()
            .map(|p| &p.name)
            .chain(spec.link.iter().map(|l| &l.name))
            .collect();
        let site_names: Vec<&String> = spec
            .sites
            .keys()
            .chain(spec.link.iter().flat_map(|l| l.sites.keys()))
            .collect();
        let answer = python::metaworld_job(
            &format!("ml10-{env}-geometry"),
            &json!({"kind": "geometry", "env": env, "tasks": [&table.draws[table.test[0]]],
                    "bodies": names, "link": spec.link.as_ref().map(|l| &l.name),
                    "joints": joints, "sites": site_names}),
        );
        // The link where MuJoCo's reset leaves its joint: a soft limit yields there (the button's
        // spring holds it 0.46 mm past its range), rapier's hard limit does not, so the geometry
        // is compared at MuJoCo's coordinate and the two coordinates are reported.
        let link = spec.link.as_ref().zip(fixture.q).map(|(l, q)| {
            let theirs = answer["joints"][&l.joint.name]["q"].as_f64().expect("q") as f32;
            (l, fixture.fixture.pose_at(theirs), q)
        });
        let mut bodies = parts.clone();
        bodies.extend(link.map(|(l, pose, _)| (l.name.as_str(), pose)));
        let link_sites = link.into_iter().flat_map(|(l, pose, _)| {
            l.sites
                .iter()
                .map(move |(n, p)| (n, pose * Vector::from_array(*p)))
        });
        let sites: Vec<(&String, Vector)> = spec
            .sites
            .iter()
            .map(|(n, p)| (n, anchor * Vector::from_array(*p)))
            .chain(link_sites)
            .collect();
        let name = format!("ml10 {} (task {index})", table.kind.id());
        let mut not_bodies = Vec::new();
        for (body, pose) in &bodies {
            let Some(theirs) = answer["bodies"].get(*body) else {
                not_bodies.push(*body);
                continue;
            };
            report.within(
                "1 model",
                format!("{name}: body {body} world origin, max coordinate gap, m"),
                position_error(pose.translation, &floats(&theirs["pos"])),
                0.0,
                GEOMETRY_TOLERANCE,
            );
        }
        geom_rows(
            report,
            format!(
                "{name}: housing (MuJoCo: the subtree of {} without the link)",
                answer["root"]
            ),
            &housing,
            &answer["housing_geoms"],
            &answer["housing_other_geoms"],
        );
        if let Some((l, pose, q)) = link {
            let theirs = &answer["link"];
            geom_rows(
                report,
                format!("{name}: link {} (MuJoCo: its subtree)", l.name),
                &collider_boxes(&l.colliders, pose),
                &theirs["geoms"],
                &theirs["other_geoms"],
            );
            let j = &l.joint;
            let joint = &answer["joints"][&j.name];
            let axis = fixture.fixture.world_axis();
            let scalar = |key: &str| joint[key].as_f64().expect("a number");
            let range = floats(&joint["range"]);
            report.side_by_side(
                "1 model",
                format!(
                    "{name}: joint {} coordinate at reset (the rows of this link are at MuJoCo's)",
                    j.name
                ),
                num(f64::from(q)),
                num(scalar("q")),
            );
            // MuJoCo's xanchor of a slide joint is where the joint sits at q = 0 (mj_kinematics
            // computes it before applying the slide); a hinge's stays put.
            let zero = fixture.fixture.pose_at(0.0).translation;
            for (what, ours, reference) in [
                (
                    "world anchor (at q = 0), max coordinate gap, m",
                    position_error(zero, &floats(&joint["anchor"])),
                    0.0,
                ),
                (
                    "world axis, max coordinate gap",
                    position_error(axis, &floats(&joint["axis"])),
                    0.0,
                ),
                ("nominal range low", f64::from(j.range[0]), range[0]),
                ("nominal range high", f64::from(j.range[1]), range[1]),
                ("damping", f64::from(j.damping), scalar("damping")),
                (
                    "armature (not simulated)",
                    f64::from(j.armature),
                    scalar("armature"),
                ),
                ("stiffness", f64::from(j.stiffness), scalar("stiffness")),
                (
                    "spring reference",
                    f64::from(j.springref),
                    scalar("springref"),
                ),
            ] {
                report.within(
                    "1 model",
                    format!("{name}: joint {} {what}", j.name),
                    ours,
                    reference,
                    GEOMETRY_TOLERANCE,
                );
            }
            report.within(
                "1 model",
                format!(
                    "{name}: link {} mass (MuJoCo: the body's; its subtree's {}), kg",
                    l.name, theirs["subtree_mass"]
                ),
                f64::from(l.mass),
                theirs["mass"].as_f64().expect("mass"),
                1e-3,
            );
            report.within(
                "1 model",
                format!(
                    "{name}: link {} centre of mass in the link frame, max coordinate gap, m",
                    l.name
                ),
                position_error(Vector::from_array(l.com), &floats(&theirs["com"])),
                0.0,
                GEOMETRY_TOLERANCE,
            );
            let mut ours = l.principal_inertia.map(f64::from);
            let mut reference = floats(&theirs["inertia"]);
            ours.sort_by(f64::total_cmp);
            reference.sort_by(f64::total_cmp);
            let gap = (0..3)
                .map(|k| (ours[k] - reference[k]).abs() / reference[k].max(1e-12))
                .fold(0.0, f64::max);
            report.within(
                "1 model",
                format!(
                    "{name}: link {} principal inertia (sorted), max relative gap",
                    l.name
                ),
                gap,
                0.0,
                1e-2,
            );
        }
        let mut derived = Vec::new();
        for (site, at) in &sites {
            let Some(theirs) = answer["sites"].get(site.as_str()) else {
                derived.push(site.as_str());
                continue;
            };
            report.within(
                "1 model",
                format!("{name}: site {site} world position, max coordinate gap, m"),
                position_error(*at, &floats(theirs)),
                0.0,
                GEOMETRY_TOLERANCE,
            );
        }
        report.side_by_side(
            "1 model",
            format!("{name}: mpdt's part names that are no MuJoCo body (geoms of the anchor body) and named points that are no MuJoCo site (offsets the class's Python code adds), not compared one by one"),
            format!("{not_bodies:?}; {derived:?}"),
            "—".into(),
        );
    }
}
