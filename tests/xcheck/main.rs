//! The cross-check against MuJoCo and PyTorch: `cargo test --features xcheck --test xcheck`.
//!
//! The same MJCF and URDF files from `assets/` run in mpdt (rapier) and in MuJoCo, mpdt's
//! Meta-World rewards and experts meet Meta-World's own envs and scripted policies on the same
//! task positions (ML1's three problems and the seven meta-tasks ML10 adds), and the same DT
//! weights and batch run in mpdt's model and in a PyTorch reference (the Python side in this
//! folder, in a venv the harness installs itself). Every comparison is a row of
//! `target/xcheck/report.md` with mpdt's value, the reference's and the tolerance; rows without
//! a tolerance are reported, not asserted. The test fails after writing the report if an
//! asserted row is out of tolerance.

mod ml10;
mod python;
mod sawyer;

use std::fmt::Write as _;

use data_gen::{GenConfig, Quality, generate};
use model::{
    AdamW, Batch, Checkpoint, Context, DecisionTransformer, Mode, ModelConfig, ParamIndex, Policy,
    PromptBatch, PromptKind, Scalar, StateStats, TrainConfig, Workspace, synthetic_batch,
};
use physics_envs::tasks::ml1::{Ml1, Ml1Kind};
use physics_envs::tasks::ml10::Ml10;
use physics_envs::tasks::{ant_dir::AntDir, cheetah_vel::CheetahVel};
use physics_envs::{Env, EnvOptions, Problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{Dtype, TensorView};
use serde_json::{Value, json};

/// One line of the report.
struct Row {
    check: &'static str,
    quantity: String,
    mpdt: String,
    mujoco: String,
    tolerance: String,
    pass: Option<bool>,
}

#[derive(Default)]
struct Report {
    rows: Vec<Row>,
}

impl Report {
    /// A row asserted as |mpdt − mujoco| ≤ tol.
    fn within(&mut self, check: &'static str, quantity: String, mpdt: f64, mujoco: f64, tol: f64) {
        self.rows.push(Row {
            check,
            quantity,
            mpdt: num(mpdt),
            mujoco: num(mujoco),
            tolerance: format!("±{}", num(tol)),
            pass: Some((mpdt - mujoco).abs() <= tol),
        });
    }

    /// A row asserted by the caller (`pass`), with values and tolerance as the caller shows them.
    fn asserted(
        &mut self,
        check: &'static str,
        quantity: String,
        mpdt: String,
        reference: String,
        tolerance: String,
        pass: bool,
    ) {
        self.rows.push(Row {
            check,
            quantity,
            mpdt,
            mujoco: reference,
            tolerance,
            pass: Some(pass),
        });
    }

    /// A row reported side by side, not asserted.
    fn side_by_side(
        &mut self,
        check: &'static str,
        quantity: String,
        mpdt: String,
        mujoco: String,
    ) {
        self.rows.push(Row {
            check,
            quantity,
            mpdt,
            mujoco,
            tolerance: "reported".into(),
            pass: None,
        });
    }

    fn markdown(&self) -> String {
        let mut s = String::from(
            "# mpdt against MuJoCo and PyTorch\n\nWritten by `cargo test --features xcheck --test \
             xcheck`. Checks 1–5: the same MJCF and URDF files in both engines, the reference \
             is MuJoCo (for the Sawyer's rewards and experts, Meta-World v3 on MuJoCo with \
             mpdt's task positions); check 6: the same DT weights and batch, the reference is \
             PyTorch (float64). Python stack as pinned in `tests/xcheck/requirements.txt`.\n\n\
             | check | quantity | mpdt | reference | tolerance | result |\n|---|---|---|---|---|---|\n",
        );
        for r in &self.rows {
            let result = match r.pass {
                Some(true) => "ok",
                Some(false) => "**FAIL**",
                None => "—",
            };
            // A `|` inside a cell (|Δreward|) would end the cell.
            let cells: [&str; 6] = [
                r.check,
                &r.quantity,
                &r.mpdt,
                &r.mujoco,
                &r.tolerance,
                result,
            ];
            let cells = cells.map(|c| c.replace('|', "\\|"));
            let _ = writeln!(s, "| {} |", cells.join(" | "));
        }
        s
    }
}

/// A number for the report: plain for ordinary sizes, scientific for tiny ones.
fn num(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-2 {
        format!("{x:.2e}")
    } else {
        format!("{x:.4}")
    }
}

fn random_action(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

fn asset(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// Check 1: masses and body frames at several joint configurations.
fn check_model(
    report: &mut Report,
    name: &'static str,
    model: &physics_envs::robots::articulated::ArticulatedModel,
    file: &str,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let configs: Vec<Vec<f32>> = (0..4)
        .map(|i| {
            let mut q = model.qpos0();
            if i > 0 {
                for x in q.iter_mut() {
                    *x += rng.random_range(-0.3..0.3);
                }
            }
            q
        })
        .collect();
    let answer = python::job(
        &format!("{name}-model"),
        &json!({"kind": "model", "model": asset(file), "qpos": configs}),
    );
    let (mut mass_err, mut pos_err) = (0.0f64, 0.0f64);
    let mut total = (0.0f64, 0.0f64);
    for (c, q) in configs.iter().enumerate() {
        let sim = model.build(q, &vec![0.0; model.nv()]);
        for (body, mass, pose) in sim.bodies() {
            let theirs = &answer["configs"][c][&body];
            let xpos = floats(&theirs["xpos"]);
            let d = (0..3)
                .map(|k| (f64::from(pose.translation[k]) - xpos[k]).abs())
                .fold(0.0, f64::max);
            pos_err = pos_err.max(d);
            if c == 0 {
                let m = answer["masses"][&body].as_f64().expect("mass");
                mass_err = mass_err.max((f64::from(mass) - m).abs() / m);
                total.0 += f64::from(mass);
                total.1 += m;
            }
        }
    }
    report.within(
        "1 model",
        format!("{name}: total mass, kg"),
        total.0,
        total.1,
        1e-3 * total.1,
    );
    report.within(
        "1 model",
        format!("{name}: max relative body-mass error"),
        mass_err,
        0.0,
        1e-3,
    );
    report.within(
        "1 model",
        format!("{name}: max body-frame position error over 4 configurations, m"),
        pos_err,
        0.0,
        1e-4,
    );
}

/// The protocol of a random-policy comparison: the problem's reset noise and episode length.
struct Protocol {
    frame_skip: usize,
    length: usize,
    healthy_z: Option<[f32; 2]>,
}

/// Mean and standard deviation.
fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Check 3: zero-action settle, random-policy statistics and open-loop replay.
fn check_dynamics(
    report: &mut Report,
    name: &'static str,
    problem: &dyn Problem,
    nominal: Box<dyn Env>,
    file: &str,
    body_z: impl Fn(&[f32]) -> f32,
    protocol: &Protocol,
) {
    let spec = problem.spec();
    let act_dim = spec.act_dim;
    // Settle from the nominal pose under zero action.
    let answer = python::job(
        &format!("{name}-settle"),
        &json!({"kind": "settle", "model": asset(file), "body": "torso", "steps": 200, "frame_skip": protocol.frame_skip}),
    );
    let theirs = floats(&answer["heights"]);
    let ours = settle_heights(nominal, &body_z);
    // The settled height is asserted (issue 5's target); the way there is reported: the ant's
    // feet slide out sooner in rapier than in MuJoCo.
    for t in [10, 50] {
        report.side_by_side(
            "3 dynamics",
            format!("{name}: torso z after {t} zero-action steps from qpos0, m"),
            num(f64::from(ours[t - 1])),
            num(theirs[t - 1]),
        );
    }
    report.within(
        "3 dynamics",
        format!("{name}: torso z after 200 zero-action steps from qpos0, m"),
        f64::from(ours[199]),
        theirs[199],
        0.05,
    );

    // Random policy: x-velocity (Δx / env dt) and, for the ant, early termination.
    let episodes = 100;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut vx, mut lengths, mut terminated) = (Vec::new(), Vec::new(), 0);
    for e in 0..episodes {
        let mut env = problem.make_env(0, EnvOptions::default()).unwrap();
        env.reset(e);
        let mut t = 0;
        loop {
            let x0 = env.privileged().qpos[0];
            let step = env.step(&random_action(&mut rng, act_dim)).unwrap();
            let dt = (protocol.frame_skip as f32) * 0.01;
            vx.push(f64::from((env.privileged().qpos[0] - x0) / dt));
            t += 1;
            terminated += usize::from(step.terminated);
            if step.done() {
                break;
            }
        }
        lengths.push(t as f64);
    }
    let answer = python::job(
        &format!("{name}-random"),
        &json!({"kind": "random", "model": asset(file), "seed": 7, "episodes": 500,
                "qpos_noise": 0.1, "qvel_std": 0.1, "length": protocol.length,
                "frame_skip": protocol.frame_skip, "healthy_z": protocol.healthy_z}),
    );
    let (ours_m, ours_s) = mean_std(&vx);
    let (theirs_m, theirs_s) = mean_std(&floats(&answer["vx"]));
    report.side_by_side(
        "3 dynamics",
        format!("{name}: random-policy x-velocity mean / std, m/s ({episodes} vs 500 episodes)"),
        format!("{} / {}", num(ours_m), num(ours_s)),
        format!("{} / {}", num(theirs_m), num(theirs_s)),
    );
    if protocol.healthy_z.is_some() {
        let theirs_len = mean_std(&floats(&answer["lengths"])).0;
        let theirs_term = answer["terminated"].as_f64().unwrap() / 500.0;
        report.side_by_side(
            "3 dynamics",
            format!("{name}: random-policy early termination rate / mean episode length"),
            format!(
                "{:.0} % / {:.1}",
                100.0 * terminated as f64 / episodes as f64,
                mean_std(&lengths).0
            ),
            format!("{:.0} % / {:.1}", 100.0 * theirs_term, theirs_len),
        );
    }

    // Open-loop replay from an identical state: the qpos error after 1, 5 and 20 steps.
    let mut env = problem.make_env(0, EnvOptions::default()).unwrap();
    env.reset(123);
    let start = env.privileged();
    let actions: Vec<Vec<f32>> = (0..20).map(|_| random_action(&mut rng, act_dim)).collect();
    let mut ours = Vec::new();
    for a in &actions {
        env.step(a).unwrap();
        ours.push(env.privileged().qpos);
    }
    let answer = python::job(
        &format!("{name}-replay"),
        &json!({"kind": "replay", "model": asset(file), "qpos": start.qpos, "qvel": start.qvel,
                "actions": actions, "frame_skip": protocol.frame_skip}),
    );
    let errors: Vec<String> = [1, 5, 20]
        .iter()
        .map(|&t| {
            let theirs = floats(&answer["qpos"][t - 1]);
            let e = ours[t - 1]
                .iter()
                .zip(&theirs)
                .map(|(a, b)| (f64::from(*a) - b).abs())
                .fold(0.0, f64::max);
            num(e)
        })
        .collect();
    report.side_by_side(
        "3 dynamics",
        format!("{name}: open-loop replay from one state, max |Δqpos| after 1 / 5 / 20 steps"),
        errors.join(" / "),
        "(reference)".into(),
    );
}

/// Torso heights over 200 zero-action steps of `env`, placed in the nominal pose.
fn settle_heights(mut env: Box<dyn Env>, body_z: &impl Fn(&[f32]) -> f32) -> Vec<f32> {
    let zero = vec![0.0; env.act_dim()];
    (0..200)
        .map(|_| body_z(&env.step(&zero).unwrap().obs))
        .collect()
}

/// Check 2: mpdt's reward functions on Gymnasium's MuJoCo transitions agree with the
/// references' rewards built from Gymnasium's own terms (x/y velocity from the torso origin,
/// control cost of the raw action): cheetah-vel −|v_x − v_goal| − 0.05·Σa², ant-dir
/// v·(cos θ, sin θ) − 0.5·Σa² + 1.
fn check_rewards(report: &mut Report, cheetah: &CheetahVel, ant: &AntDir) {
    let steps = |answer: &Value| answer["steps"].as_array().expect("steps").clone();
    let pair = |v: &Value| {
        let f = floats(v);
        [f[0] as f32, f[1] as f32]
    };
    let action = |v: &Value| floats(v).iter().map(|&x| x as f32).collect::<Vec<_>>();

    let task = 15;
    let goal = f64::from(cheetah.spec().tasks[task].param[0]);
    let env = cheetah.task_env(task).unwrap();
    let answer = python::job(
        "cheetah-rewards",
        &json!({"kind": "gym", "env": "HalfCheetah-v5", "model": asset("assets/cheetah_vel/half_cheetah.xml"),
                "seed": 5, "steps": 400, "positions": "qpos", "kwargs": {"ctrl_cost_weight": 0.05, "reset_noise_scale": 0.1}}),
    );
    let worst = steps(&answer)
        .iter()
        .map(|s| {
            let ours = env.reward(
                pair(&s["before"])[0],
                pair(&s["after"])[0],
                &action(&s["action"]),
            );
            let reference = -(s["x_velocity"].as_f64().unwrap() - goal).abs()
                + s["reward_ctrl"].as_f64().unwrap();
            (f64::from(ours) - reference).abs()
        })
        .fold(0.0, f64::max);
    report.within(
        "2 reward",
        format!("cheetah-vel (task {task}): max |Δreward| over 400 Gymnasium steps"),
        worst,
        0.0,
        1e-5,
    );

    let task = 6;
    let theta = f64::from(ant.spec().tasks[task].param[0]);
    let env = ant.task_env(task).unwrap();
    let answer = python::job(
        "ant-rewards",
        &json!({"kind": "gym", "env": "Ant-v5", "model": asset("assets/ant_dir/ant.xml"),
                "seed": 5, "steps": 400, "positions": "xpos", "kwargs": {"ctrl_cost_weight": 0.5, "contact_cost_weight": 0.0,
                "healthy_reward": 1.0, "healthy_z_range": [0.2, 1.0], "reset_noise_scale": 0.1,
                "include_cfrc_ext_in_observation": false}}),
    );
    let worst = steps(&answer)
        .iter()
        .map(|s| {
            let ours = env.reward(pair(&s["before"]), pair(&s["after"]), &action(&s["action"]));
            let forward = s["x_velocity"].as_f64().unwrap() * theta.cos()
                + s["y_velocity"].as_f64().unwrap() * theta.sin();
            let reference = forward + s["reward_ctrl"].as_f64().unwrap() + 1.0;
            (f64::from(ours) - reference).abs()
        })
        .fold(0.0, f64::max);
    report.within(
        "2 reward",
        format!("ant-dir (task {task}): max |Δreward| over 400 Gymnasium steps"),
        worst,
        0.0,
        1e-5,
    );
}

/// Check 5: numpy loads every dataset file mpdt writes, with the D4RL keys and shapes.
fn check_datasets(report: &mut Report) {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for (id, quality) in [
        ("maze2d", Quality::Expert),
        ("cheetah-vel", Quality::Random),
        ("ant-dir", Quality::Random),
    ] {
        let out = dir.path().join(id);
        let cfg = GenConfig::new(id, quality)
            .episodes(1)
            .prompt_episodes(1)
            .random_episodes(1);
        generate(&cfg, &out, &indicatif::ProgressBar::hidden()).unwrap();
        let dataset = data_gen::Dataset::open(&out).unwrap();
        let manifest = dataset.manifest();
        for t in &manifest.tasks {
            files.push((
                out.join(&t.file),
                manifest.obs_dim,
                manifest.act_dim,
                t.transitions,
            ));
        }
    }
    let paths: Vec<String> = files.iter().map(|f| f.0.display().to_string()).collect();
    let answer = python::job("datasets", &json!({"kind": "npz", "files": paths}));
    let mut bad = 0;
    for ((path, obs, act, n), key) in files.iter().zip(&paths) {
        let shapes = &answer["files"][key];
        let expect = [
            ("observations", vec![*n, *obs]),
            ("actions", vec![*n, *act]),
            ("rewards", vec![*n]),
            ("terminals", vec![*n]),
            ("timeouts", vec![*n]),
        ];
        for (k, shape) in expect {
            let got: Vec<usize> = shapes[k]
                .as_array()
                .map(|a| a.iter().map(|v| v.as_u64().unwrap() as usize).collect())
                .unwrap_or_default();
            if got != shape {
                bad += 1;
                eprintln!(
                    "{}: {k} has shape {got:?}, expected {shape:?}",
                    path.display()
                );
            }
        }
    }
    report.within(
        "5 data",
        format!("D4RL keys with the manifest's shapes, {} .npz files (maze2d, cheetah-vel, ant-dir): mismatches", files.len()),
        f64::from(bad),
        0.0,
        0.0,
    );
}

/// Loss and parameter gradients of `model` on `batch`, dropout off.
fn loss_and_grads<T: Scalar>(model: &DecisionTransformer<T>, batch: &Batch<T>) -> (f64, Vec<T>) {
    let mut ws = Workspace::new(&model.config, batch.rows);
    model.forward(&mut ws, batch, Mode::Eval).unwrap();
    let loss = model.loss(&mut ws, batch);
    let mut grads = vec![T::ZERO; model.params.len()];
    model.backward(&mut ws, batch, &mut grads, Mode::Eval);
    (loss, grads)
}

/// Writes `grads` (in `index`'s layout) as a safetensors file of F64 tensors under the
/// parameters' names.
fn write_grads<T: Scalar>(path: &std::path::Path, index: &ParamIndex, grads: &[T]) {
    let owned: Vec<(String, Vec<usize>, Vec<u8>)> = index
        .tensors
        .iter()
        .map(|t| {
            let bytes = grads[t.range.clone()]
                .iter()
                .flat_map(|g| g.to_f64().to_le_bytes())
                .collect();
            (t.name.clone(), t.shape.clone(), bytes)
        })
        .collect();
    let views = owned.iter().map(|(n, s, b)| {
        (
            n.clone(),
            TensorView::new(Dtype::F64, s.clone(), b).unwrap(),
        )
    });
    std::fs::write(path, safetensors::serialize(views, None).unwrap()).unwrap();
}

/// A batch as JSON: `Batch`'s flat row-major buffers under their field names.
fn batch_json(batch: &Batch<f32>) -> Value {
    json!({
        "rows": batch.rows, "states": batch.states, "actions": batch.actions, "rtg": batch.rtg,
        "timesteps": batch.timesteps, "mask": batch.mask, "task": batch.task,
        "prompt": batch.prompt.as_ref().map(|p| json!({
            "steps": p.steps, "states": p.states, "actions": p.actions, "rtg": p.rtg,
            "timesteps": p.timesteps, "mask": p.mask,
        })),
    })
}

/// The largest `‖g_mpdt − g_torch‖ / ‖g_torch‖` over the tensors of a `torch_dt.py` answer
/// (`{name: [‖g_mpdt − g_torch‖, ‖g_torch‖]}`) and the tensor where it occurs; a tensor whose
/// reference gradient is zero counts with its absolute difference, and NaN as infinity.
fn worst_tensor(norms: &Value) -> (f64, String) {
    norms
        .as_object()
        .expect("per-tensor norms")
        .iter()
        .map(|(name, v)| {
            let [diff, norm] = floats(v)[..] else {
                panic!("{name}: expected [diff, norm]")
            };
            let r = if norm > 0.0 { diff / norm } else { diff };
            (if r.is_nan() { f64::INFINITY } else { r }, name.clone())
        })
        .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
}

/// Check 6: mpdt's DT (f32, as it trains; and f64) and the PyTorch reference of `torch_dt.py`
/// (float64) on the same checkpoint and batch, dropout off: relative loss difference and the
/// largest per-tensor relative gradient difference, to 1e-4 for f32 and 1e-10 for f64.
/// Paper-size model (H 128, 3 layers, 1 head, K 20, S 20, A 6), 16 rows of which 4 are
/// left-padded (their trajectory prompts too); Task-Learned-DT also with 4 heads.
fn check_dt_parity(report: &mut Report) {
    let dir = python::cache_dir().join("dt");
    std::fs::create_dir_all(&dir).unwrap();
    for (kind, heads) in [
        (PromptKind::Dt, 1),
        (PromptKind::TaskLearnedDt { tokens: 5 }, 1),
        (
            PromptKind::TrajectoryDt {
                episodes: 1,
                steps: 5,
            },
            1,
        ),
        (PromptKind::TaskLearnedDt { tokens: 5 }, 4),
    ] {
        let name = match heads {
            1 => kind.method().to_string(),
            h => format!("{}-{h}heads", kind.method()),
        };
        let cfg = ModelConfig::new(20, 6, 1).prompt(kind).heads(heads);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let model = DecisionTransformer::<f32>::new(cfg.clone(), &mut rng).unwrap();
        let batch = synthetic_batch(&cfg, 16, 4, &mut rng);
        let checkpoint = dir.join(format!("{name}.safetensors"));
        Checkpoint {
            optimizer: AdamW::new(model.params.len()),
            stats: StateStats {
                mean: vec![0.0; cfg.state_dim],
                std: vec![1.0; cfg.state_dim],
            },
            train_config: TrainConfig::new(cfg.clone()),
            iteration: 0,
            step: 0,
            model: model.clone(),
        }
        .save(&checkpoint)
        .unwrap();
        let batch_file = dir.join(format!("{name}-batch.json"));
        std::fs::write(&batch_file, batch_json(&batch).to_string()).unwrap();
        let (loss32, grads32) = loss_and_grads(&model, &batch);
        let params64 = model.params.iter().map(|&p| f64::from(p)).collect();
        let model64 = DecisionTransformer::<f64>::from_params(cfg.clone(), params64).unwrap();
        let (loss64, grads64) = loss_and_grads(&model64, &batch.cast::<f64>());
        let (file32, file64) = (
            dir.join(format!("{name}-grads-f32.safetensors")),
            dir.join(format!("{name}-grads-f64.safetensors")),
        );
        write_grads(&file32, &model.index, &grads32);
        write_grads(&file64, &model.index, &grads64);
        let answer = python::torch_job(
            &format!("dt-{name}"),
            &json!({"checkpoint": checkpoint, "batch": batch_file,
                    "grads": {"f32": file32, "f64": file64}}),
        );
        let torch_loss = answer["loss"].as_f64().expect("loss");
        let rel = |loss: f64| (loss - torch_loss).abs() / torch_loss.abs();
        let tensors = model.index.tensors.len();
        let (g32, at32) = worst_tensor(&answer["grads"]["f32"]);
        let (g64, _) = worst_tensor(&answer["grads"]["f64"]);
        report.within(
            "6 DT parity",
            format!(
                "{name}: loss, relative difference (mpdt f32 {loss32:.6}, torch {torch_loss:.6})"
            ),
            rel(loss32),
            0.0,
            1e-4,
        );
        report.within(
            "6 DT parity",
            format!(
                "{name}: gradients, max over {tensors} tensors of ‖g_mpdt − g_torch‖ / ‖g_torch‖ (mpdt f32; largest at `{at32}`)"
            ),
            g32,
            0.0,
            1e-4,
        );
        // f64 against float64 leaves only summation-order rounding, so any modelling difference
        // the f32 tolerance cannot see (a LayerNorm epsilon of 1e-6 instead of 1e-5 moves the
        // gradients by ~1e-5 on this batch) shows up here.
        report.within(
            "6 DT parity",
            format!(
                "{name}: mpdt in f64, the larger of the two relative differences (loss {}, gradients {})",
                num(rel(loss64)),
                num(g64)
            ),
            rel(loss64).max(g64),
            0.0,
            1e-10,
        );
    }
}

/// Check 7: `python/mpdt_torch.py` loads a checkpoint with the `safetensors` package and acts as
/// `model::Policy::act` does, in float32 and float64: three prompt kinds (paper-size model,
/// S 20, A 6), contexts of 3, 20 and 27 steps (left-padded, complete, cut to K = 20), raw
/// observations normalised by non-trivial statistics, returns-to-go divided by an RTG scale of 7,
/// one context's timesteps running past `max_ep_len` (clipped), a trajectory prompt with a
/// padded step.
fn check_torch_actions(report: &mut Report) {
    let dir = python::cache_dir().join("act");
    std::fs::create_dir_all(&dir).unwrap();
    let (s, a) = (20, 6);
    for kind in [
        PromptKind::Dt,
        PromptKind::TaskLearnedDt { tokens: 5 },
        PromptKind::TrajectoryDt {
            episodes: 1,
            steps: 5,
        },
    ] {
        let name = kind.method().to_string();
        let cfg = ModelConfig::new(s, a, 1).prompt(kind);
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let model = DecisionTransformer::<f32>::new(cfg.clone(), &mut rng).unwrap();
        let stats = StateStats {
            mean: (0..s).map(|_| rng.random_range(-1.0..1.0)).collect(),
            std: (0..s).map(|_| rng.random_range(0.5..2.0)).collect(),
        };
        let mut train_config = TrainConfig::new(cfg.clone());
        train_config.rtg_scale = 7.0;
        let checkpoint = dir.join(format!("{name}.safetensors"));
        Checkpoint {
            optimizer: AdamW::new(model.params.len()),
            stats: stats.clone(),
            train_config: train_config.clone(),
            iteration: 0,
            step: 0,
            model: model.clone(),
        }
        .save(&checkpoint)
        .unwrap();
        struct Raw {
            states: Vec<f32>,
            actions: Vec<f32>,
            rtg: Vec<f32>,
            timesteps: Vec<usize>,
            task: Vec<f32>,
            prompt: PromptBatch<f32>,
        }
        let raws: Vec<Raw> = [3usize, 20, 27]
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                let start = if i == 2 { cfg.max_ep_len - 10 } else { i * 5 };
                let p = 5;
                let mut prompt_mask = vec![1.0; p];
                prompt_mask[0] = 0.0;
                Raw {
                    states: (0..n * s).map(|_| rng.random_range(-3.0..3.0)).collect(),
                    actions: (0..n * a).map(|_| rng.random_range(-1.0..1.0)).collect(),
                    rtg: (0..n).map(|_| rng.random_range(0.0..50.0)).collect(),
                    timesteps: (start..start + n).collect(),
                    task: vec![rng.random_range(-1.0..1.0)],
                    prompt: PromptBatch {
                        steps: p,
                        states: (0..p * s).map(|_| rng.random_range(-2.0..2.0)).collect(),
                        actions: (0..p * a).map(|_| rng.random_range(-1.0..1.0)).collect(),
                        rtg: (0..p).map(|_| rng.random_range(0.0..5.0)).collect(),
                        timesteps: (0..p).collect(),
                        mask: prompt_mask,
                    },
                }
            })
            .collect();
        let contexts: Vec<Context<'_>> = raws
            .iter()
            .map(|r| Context {
                states: &r.states,
                actions: &r.actions,
                rtg: &r.rtg,
                timesteps: &r.timesteps,
                task: &r.task,
                prompt: Some(&r.prompt),
            })
            .collect();
        let ours = Policy::new(model, stats, train_config)
            .act(&contexts)
            .unwrap();
        let as_json: Vec<Value> = raws
            .iter()
            .map(|r| {
                json!({"states": r.states, "actions": r.actions, "rtg": r.rtg,
                       "timesteps": r.timesteps, "task": r.task,
                       "prompt": {"states": r.prompt.states, "actions": r.prompt.actions,
                                  "rtg": r.prompt.rtg, "timesteps": r.prompt.timesteps,
                                  "mask": r.prompt.mask}})
            })
            .collect();
        let file = dir.join(format!("{name}-contexts.json"));
        std::fs::write(&file, Value::from(as_json).to_string()).unwrap();
        let answer = python::torch_job(
            &format!("act-{name}"),
            &json!({"checkpoint": checkpoint, "act": file}),
        );
        for precision in ["f32", "f64"] {
            let theirs: Vec<f64> = answer[precision]
                .as_array()
                .expect("one action list per context")
                .iter()
                .flat_map(floats)
                .collect();
            assert_eq!(theirs.len(), ours.len(), "{name}: actions per context");
            let worst = ours
                .iter()
                .zip(&theirs)
                .map(|(&x, &y)| (f64::from(x) - y).abs())
                .fold(0.0, f64::max);
            report.within(
                "7 PyTorch actions",
                format!(
                    "{name}: max |a_mpdt − a_torch| over {} contexts × {a} (mpdt f32, mpdt_torch {precision})",
                    raws.len()
                ),
                worst,
                0.0,
                1e-5,
            );
        }
    }
}

/// Fails with every row of `report` that is out of tolerance.
fn assert_passed(report: &Report) {
    let failed: Vec<String> = report
        .rows
        .iter()
        .filter(|r| r.pass == Some(false))
        .map(|r| {
            format!(
                "{}: {} (mpdt {}, reference {}, {})",
                r.check, r.quantity, r.mpdt, r.mujoco, r.tolerance
            )
        })
        .collect();
    assert!(
        failed.is_empty(),
        "out of tolerance:\n{}",
        failed.join("\n")
    );
}

fn main_checks() -> Report {
    let mut report = Report::default();
    let cheetah = CheetahVel::load().unwrap();
    let ant = AntDir::load().unwrap();
    check_model(
        &mut report,
        "cheetah",
        cheetah.model(),
        "assets/cheetah_vel/half_cheetah.xml",
    );
    check_model(&mut report, "ant", ant.model(), "assets/ant_dir/ant.xml");
    let ml1: Vec<Ml1> = Ml1Kind::ALL
        .into_iter()
        .map(|kind| Ml1::load(kind).unwrap())
        .collect();
    sawyer::check_model(&mut report, ml1[0].model());
    check_rewards(&mut report, &cheetah, &ant);
    sawyer::check_rewards(&mut report, &ml1);
    let ml10 = Ml10::load().unwrap();
    ml10::check_geometry(&mut report, &ml10);
    ml10::check_rewards(&mut report, &ml10);
    let mut cheetah_nominal = cheetah.task_env(0).unwrap();
    cheetah_nominal.set_state(&cheetah.model().qpos0(), &vec![0.0; cheetah.model().nv()]);
    let mut ant_nominal = ant.task_env(0).unwrap();
    ant_nominal.set_state(&ant.model().qpos0(), &vec![0.0; ant.model().nv()]);
    check_dynamics(
        &mut report,
        "cheetah",
        &cheetah,
        Box::new(cheetah_nominal),
        "assets/cheetah_vel/half_cheetah.xml",
        |obs| obs[19],
        &Protocol {
            frame_skip: 5,
            length: 200,
            healthy_z: None,
        },
    );
    check_dynamics(
        &mut report,
        "ant",
        &ant,
        Box::new(ant_nominal),
        "assets/ant_dir/ant.xml",
        |obs| obs[0],
        &Protocol {
            frame_skip: 5,
            length: 200,
            healthy_z: Some([0.2, 1.0]),
        },
    );
    sawyer::check_dynamics(&mut report, &ml1);
    sawyer::check_experts(&mut report, &ml1);
    ml10::check_experts(&mut report, &ml10);
    check_datasets(&mut report);
    check_dt_parity(&mut report);
    check_torch_actions(&mut report);
    report
}

#[test]
fn xcheck_report() {
    let report = main_checks();
    let dir = python::cache_dir();
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("report.md");
    std::fs::write(&path, report.markdown()).unwrap();
    eprintln!("wrote {}", path.display());
    assert_passed(&report);
}

/// Runs some of the checks into a report of their own, prints it and fails if a row is out of
/// tolerance: the quick runs below, which write no `report.md`.
fn run_alone(checks: impl FnOnce(&mut Report)) {
    let mut report = Report::default();
    checks(&mut report);
    eprintln!("{}", report.markdown());
    assert_passed(&report);
}

/// ML10's fixture geometry alone (part of check 1), for a quick run:
/// `cargo test --features xcheck --test xcheck fixture_geometry`.
#[test]
fn fixture_geometry_matches_metaworld() {
    run_alone(|report| ml10::check_geometry(report, &Ml10::load().unwrap()));
}

/// Check 4 for ML10 alone (both engines' scripted experts on the seven added meta-tasks), for a
/// quick run after a change of ML10's physics:
/// `cargo test --features xcheck --test xcheck ml10_experts`.
#[test]
fn ml10_experts_match_metaworld() {
    run_alone(|report| ml10::check_experts(report, &Ml10::load().unwrap()));
}

/// Check 7 alone (python/mpdt_torch.py against mpdt's policy), for a quick run:
/// `cargo test --features xcheck --test xcheck torch_policy`.
#[test]
fn torch_policy_acts_as_mpdt() {
    run_alone(check_torch_actions);
}
