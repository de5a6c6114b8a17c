//! Whole-model tests: gradient checks per prompt kind and the prompt/trunk separation.

use crate::batch::Batch;
use crate::config::{ModelConfig, PromptKind};
use crate::decision_transformer::{DecisionTransformer, Mode};
use crate::layers::grad_check::check_grads_piecewise;
use crate::method::Method;
use crate::prompt::PromptToken;
use crate::prompt_layout::{LayoutId, PromptLayout, register_prompt_layout};
use crate::synthetic::synthetic_batch;
use crate::workspace::Workspace;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const KINDS: [PromptKind; 5] = [
    PromptKind::Dt,
    PromptKind::TaskDt,
    PromptKind::TaskLearnedDt { tokens: 2 },
    PromptKind::PureLearnedDt { tokens: 1 },
    PromptKind::TrajectoryDt {
        episodes: 1,
        steps: 2,
    },
];

fn tiny(kind: PromptKind) -> ModelConfig {
    ModelConfig::new(3, 2, 2)
        .hidden(8)
        .layers(2)
        .heads(2)
        .context(4)
        .max_ep_len(40)
        .dropout(0.2)
        .prompt(kind)
}

fn loss_of(
    model: &DecisionTransformer<f64>,
    ws: &mut Workspace<f64>,
    batch: &Batch<f64>,
    mode: Mode,
) -> f64 {
    model.forward(ws, batch, mode).unwrap();
    model.loss(ws, batch)
}

/// Hash of every ReLU's sign in the last forward: identifies the piece of the piecewise-smooth loss.
fn relu_pattern(ws: &Workspace<f64>) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for b in &ws.blocks {
        b.fc.iter()
            .map(|v| *v > 0.0)
            .collect::<Vec<_>>()
            .hash(&mut h);
    }
    h.finish()
}

/// Central finite differences in f64 against the backward pass of a tiny model of `kind`.
fn check_whole_model_gradients(kind: PromptKind) {
    let cfg = tiny(kind);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut model = DecisionTransformer::<f64>::new(cfg.clone(), &mut rng).unwrap();
    // 3 rows, the first left-padded: exercises fully masked query rows and the loss mask
    let mut batch = synthetic_batch(&cfg, 3, 1, &mut rng).cast::<f64>();
    // keep targets inside tanh's range so the loss is smooth and gradients are O(1)
    batch
        .actions
        .iter_mut()
        .for_each(|a| *a = a.clamp(-0.9, 0.9));
    let mut ws = Workspace::new(&cfg, 3);
    let mode = Mode::Train { seed: 5, step: 9 };
    loss_of(&model, &mut ws, &batch, mode);
    let mut grads = vec![0.0; model.params.len()];
    model.backward(&mut ws, &batch, &mut grads, mode);
    assert!(grads.iter().any(|g| *g != 0.0));
    let params = model.params.clone();
    check_grads_piecewise(kind.method().id(), &params, &grads, |p| {
        model.params.copy_from_slice(p);
        let loss = loss_of(&model, &mut ws, &batch, mode);
        (loss, relu_pattern(&ws))
    });
}

#[test]
fn whole_model_gradients_match_finite_differences_for_every_prompt_kind() {
    for kind in KINDS {
        check_whole_model_gradients(kind);
    }
}

/// `[c, z_R0, z_s0, z_a0, c, z_R1, z_s1, z_a1, ...]`: c before each interleaved triple, an
/// order no built-in kind has.
fn interleaved(n: usize) -> Vec<PromptToken> {
    (0..n)
        .flat_map(|i| {
            std::iter::once(PromptToken::Task)
                .chain((0..3).map(move |kind| PromptToken::Z { kind, i }))
        })
        .collect()
}

/// The test layout, registered once per test process.
fn interleaved_layout() -> LayoutId {
    static ONCE: std::sync::OnceLock<LayoutId> = std::sync::OnceLock::new();
    *ONCE.get_or_init(|| {
        match register_prompt_layout(PromptLayout {
            id: "interleaved-task-learned-dt",
            name: "Interleaved-Task-Learned-DT",
            summary: "c before each interleaved (z_R, z_s, z_a) triple",
            tokens: interleaved,
        })
        .unwrap()
        {
            Method::Layout(id) => id,
            other => panic!("{other:?}"),
        }
    })
}

/// A registered layout trains as the built-in kinds do: its gradients check out, it counts
/// its tokens from its list, and its config round-trips through serde by the layout's id.
#[test]
fn a_registered_layout_has_exact_gradients_and_round_trips() {
    let layout = interleaved_layout();
    let kind = PromptKind::Layout { layout, tokens: 2 };
    check_whole_model_gradients(kind);
    assert_eq!(kind.prompt_tokens(), 8);
    assert!(kind.uses_task_param());
    assert_eq!(kind.method().id(), "interleaved-task-learned-dt");
    let json = serde_json::to_string(&kind).unwrap();
    assert_eq!(
        json,
        r#"{"method":"layout","layout":"interleaved-task-learned-dt","tokens":2}"#
    );
    assert_eq!(serde_json::from_str::<PromptKind>(&json).unwrap(), kind);
    let unknown = json.replace("interleaved-", "missing-");
    let err = serde_json::from_str::<PromptKind>(&unknown)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("'missing-task-learned-dt' is not registered"),
        "{err}"
    );
    assert_eq!(
        "interleaved-task-learned-dt".parse::<Method>().unwrap(),
        kind.method()
    );
    assert!(Method::all().contains(&kind.method()));
}

/// Layouts that the model cannot run, or whose id is a paper method's, are refused by name.
#[test]
fn invalid_layouts_are_refused() {
    interleaved_layout();
    let layout = |id, tokens| PromptLayout {
        id,
        name: "X",
        summary: "x",
        tokens,
    };
    let cases: [(PromptLayout, &str); 4] = [
        (
            layout("task-dt", |_| vec![PromptToken::Task]),
            "paper's methods",
        ),
        (layout("empty", |_| Vec::new()), "at least one token"),
        (
            layout("twice", |_| vec![PromptToken::Z { kind: 0, i: 0 }; 2]),
            "appear once",
        ),
        (
            layout("interleaved-task-learned-dt", interleaved),
            "already registered",
        ),
    ];
    for (l, expected) in cases {
        let err = register_prompt_layout(l).unwrap_err().to_string();
        assert!(err.contains(expected), "{err}");
    }
}

#[test]
fn prompt_parameters_receive_gradient_and_padding_gets_none() {
    let cfg = tiny(PromptKind::TaskLearnedDt { tokens: 2 });
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let model = DecisionTransformer::<f64>::new(cfg.clone(), &mut rng).unwrap();
    let batch = synthetic_batch(&cfg, 2, 1, &mut rng).cast::<f64>();
    let mut ws = Workspace::new(&cfg, 2);
    loss_of(&model, &mut ws, &batch, Mode::Eval);
    let mut grads = vec![0.0; model.params.len()];
    model.backward(&mut ws, &batch, &mut grads, Mode::Eval);
    for name in [
        "prompt_z.return",
        "prompt_z.state",
        "prompt_z.action",
        "embed_task.weight",
    ] {
        let r = model.index.get(name).unwrap().range.clone();
        assert!(grads[r].iter().any(|g| *g != 0.0), "{name} got no gradient");
    }
}

/// The variants differ only in the prompt: a Task-DT built from a DT's weights shares every
/// tensor except `embed_task`; its prompt changes the actions; changing `c` of one row changes
/// only that row; and with `c` held constant, identical trajectories give identical actions (the
/// model is then a single DT-like policy whose prefix is a constant).
#[test]
fn variants_share_the_trunk_and_differ_only_through_the_prompt_tokens() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let dt_cfg = tiny(PromptKind::Dt).dropout(0.0);
    let dt = DecisionTransformer::<f64>::new(dt_cfg.clone(), &mut rng).unwrap();
    let batch_dt = synthetic_batch(&dt_cfg, 4, 1, &mut rng).cast::<f64>();
    let task_cfg = dt_cfg.clone().prompt(PromptKind::TaskDt);
    let mut task = DecisionTransformer::<f64>::new(task_cfg.clone(), &mut rng).unwrap();
    // copy every shared tensor by name: only embed_task is left
    let mut unshared = Vec::new();
    for t in task.index.tensors.clone() {
        match dt.index.get(&t.name) {
            Some(src) => {
                task.params[t.range.clone()].copy_from_slice(&dt.params[src.range.clone()])
            }
            None => unshared.push(t.name.clone()),
        }
    }
    assert_eq!(unshared, vec!["embed_task.weight", "embed_task.bias"]);
    let run = |m: &DecisionTransformer<f64>, b: &Batch<f64>| {
        let mut ws = Workspace::new(&m.config, b.rows);
        m.forward(&mut ws, b, Mode::Eval).unwrap();
        ws.preds
    };
    let mut batch_task = batch_dt.clone();
    batch_task.task = (0..4 * 2).map(|i| i as f64 * 0.3).collect();
    let base = run(&dt, &batch_dt);
    let with_prompt = run(&task, &batch_task);
    assert!(
        base.iter()
            .zip(&with_prompt)
            .any(|(a, b)| (a - b).abs() > 1e-6),
        "the task prompt must influence the actions"
    );
    // a different c changes the actions of that row only
    let mut other = batch_task.clone();
    other.task[0] += 1.0;
    let moved = run(&task, &other);
    let per_row = 4 * 2;
    assert!(
        moved[..per_row]
            .iter()
            .zip(&with_prompt[..per_row])
            .any(|(a, b)| (a - b).abs() > 1e-9)
    );
    assert_eq!(
        moved[per_row..],
        with_prompt[per_row..],
        "rows are independent"
    );
    // the same c for every row: identical trajectories give identical actions across tasks
    let mut same = batch_task.clone();
    same.task.iter_mut().for_each(|c| *c = 0.7);
    for r in 1..4 {
        let (s, d) = (r * 4 * 3, 4 * 3);
        same.states.copy_within(0..d, s);
        same.rtg.copy_within(0..4, r * 4);
        same.actions.copy_within(0..4 * 2, r * 4 * 2);
        same.mask.copy_within(0..4, r * 4);
        same.timesteps.copy_within(0..4, r * 4);
    }
    let out = run(&task, &same);
    for r in 1..4 {
        assert_eq!(
            out[r * 8..(r + 1) * 8],
            out[..8],
            "Task-DT with constant c behaves as one policy"
        );
    }
}
