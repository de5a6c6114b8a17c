//! SAC gradient checks in `f64` against central finite differences (the same layer code as
//! training, see `layers/grad_check.rs`), and seed determinism of the learner.

use super::*;
use crate::layers::grad_check::{check_grads, check_grads_piecewise, rand_vec};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hash::{Hash, Hasher};

const OBS: usize = 3;
const ACT: usize = 2;
const ROWS: usize = 6;
const HIDDEN: [usize; 2] = [8, 7];

/// Standard-normal-ish noise wide enough that some actions reach the tanh tails.
fn noise(rng: &mut ChaCha8Rng, rows: usize) -> Vec<f64> {
    rand_vec(rng, rows * ACT).iter().map(|v| 2.0 * v).collect()
}

#[test]
fn tanh_gaussian_sample_and_log_prob_gradients_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let actor = Actor::new(OBS, &HIDDEN, ACT);
    let params: Vec<f64> = actor.net().init(&mut rng);
    let obs = rand_vec(&mut rng, ROWS * OBS);
    let eps = noise(&mut rng, ROWS);
    let daction = rand_vec(&mut rng, ROWS * ACT);
    let dlog_prob = rand_vec(&mut rng, ROWS);
    // Σ a ⊙ da + Σ log π ⊙ dlog π: its gradient is exactly the actor's backward (llm.c trick)
    let f = |p: &[f64]| {
        let mut c = ActorCache::default();
        actor.sample(p, &mut c, &obs, &eps);
        let v = c
            .action()
            .iter()
            .zip(&daction)
            .map(|(a, d)| a * d)
            .sum::<f64>()
            + c.log_prob()
                .iter()
                .zip(&dlog_prob)
                .map(|(l, d)| l * d)
                .sum::<f64>();
        (v, c.kink_signature())
    };
    let mut cache = ActorCache::default();
    actor.sample(&params, &mut cache, &obs, &eps);
    let mut grads = vec![0.0; params.len()];
    actor.backward(&params, &mut grads, &mut cache, &daction, &dlog_prob);
    check_grads_piecewise("actor.sample", &params, &grads, f);
}

#[test]
fn critic_loss_gradient_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let critic = TwinCritic::new(OBS, &HIDDEN, ACT);
    let params: Vec<f64> = critic.init(&mut rng);
    let obs = rand_vec(&mut rng, ROWS * OBS);
    let act = rand_vec(&mut rng, ROWS * ACT);
    let target = rand_vec(&mut rng, ROWS);
    let f = |p: &[f64]| {
        let mut ws = LossWorkspace::default();
        let mut g = vec![0.0; p.len()];
        let (l1, l2) = critic_loss(&critic, p, &mut g, &mut ws, &obs, &act, &target);
        (l1 + l2, ws.critic.kink_signature())
    };
    let mut ws = LossWorkspace::default();
    let mut grads = vec![0.0; params.len()];
    critic_loss(&critic, &params, &mut grads, &mut ws, &obs, &act, &target);
    check_grads_piecewise("critic_loss", &params, &grads, f);
}

#[test]
fn actor_loss_gradient_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let actor = Actor::new(OBS, &HIDDEN, ACT);
    let critic = TwinCritic::new(OBS, &HIDDEN, ACT);
    let actor_params: Vec<f64> = actor.net().init(&mut rng);
    let critic_params: Vec<f64> = critic.init(&mut rng);
    // enough rows that each critic is the smaller one somewhere (asserted below)
    let rows = 24;
    let obs = rand_vec(&mut rng, rows * OBS);
    let eps = noise(&mut rng, rows);
    let alpha = 0.7;
    let loss = |p: &[f64], g: &mut [f64], ws: &mut LossWorkspace<f64>| {
        actor_loss(&actor, &critic, p, g, &critic_params, ws, &obs, &eps, alpha)
    };
    // the piece: both networks' ReLU patterns and which Q is the minimum in each row
    let f = |p: &[f64]| {
        let mut ws = LossWorkspace::default();
        let v = loss(p, &mut vec![0.0; p.len()], &mut ws);
        let mut h = std::collections::hash_map::DefaultHasher::new();
        ws.actor.kink_signature().hash(&mut h);
        ws.critic.kink_signature().hash(&mut h);
        for (q1, q2) in ws.critic.q(0).iter().zip(ws.critic.q(1)) {
            (q1 <= q2).hash(&mut h);
        }
        (v, h.finish())
    };
    let mut ws = LossWorkspace::default();
    let mut grads = vec![0.0; actor_params.len()];
    loss(&actor_params, &mut grads, &mut ws);
    let mins: Vec<bool> = (0..rows)
        .map(|r| ws.critic.q(0)[r] <= ws.critic.q(1)[r])
        .collect();
    assert!(
        mins.contains(&true) && mins.contains(&false),
        "both critics should be the minimum somewhere, so both ∂Q/∂a paths are checked"
    );
    check_grads_piecewise("actor_loss", &actor_params, &grads, f);
}

#[test]
fn alpha_loss_gradient_matches_finite_differences() {
    let log_prob = [-1.5, 0.25, 2.0];
    let (_, grad) = alpha_loss(0.3, &log_prob, -2.0);
    check_grads("alpha_loss", &[0.3], &[grad], |la| {
        alpha_loss(la[0], &log_prob, -2.0).0
    });
}

fn tiny_config(seed: u64) -> SacConfig {
    SacConfig::default()
        .seed(seed)
        .hidden(vec![16, 16])
        .batch_size(8)
        .learning_starts(30)
}

/// Runs `sac` for `steps` steps on `x' = x + a/2` with reward `−|x'|` from `x`; returns the
/// final state.
fn drive(sac: &mut Sac, mut x: [f32; 1], steps: usize) -> [f32; 1] {
    for _ in 0..steps {
        let a = sac.act(&x);
        let next = [(x[0] + 0.5 * a[0]).clamp(-1.0, 1.0)];
        sac.observe(&x, &a, -next[0].abs(), &next, false);
        x = next;
    }
    x
}

/// The agent's deterministic actions at a few probe states, as bits.
fn probe(sac: &mut Sac) -> Vec<u32> {
    sac.act_deterministic(&[-0.8, -0.1, 0.3, 0.9])
        .iter()
        .map(|v| v.to_bits())
        .collect()
}

/// Runs a tiny agent for 120 steps and probes it.
fn short_run(seed: u64) -> Vec<u32> {
    let mut sac = Sac::new(tiny_config(seed), 1, 1);
    drive(&mut sac, [0.5], 120);
    probe(&mut sac)
}

#[test]
fn a_seed_gives_bit_identical_learners() {
    assert_eq!(short_run(4), short_run(4));
    assert_ne!(short_run(4), short_run(5));
}

#[test]
fn a_saved_state_continues_bit_identically() {
    // stop past the warm-up with a buffer that has wrapped (capacity 50), then go on both ways
    let mut sac = Sac::new(tiny_config(6).buffer_size(50), 1, 1);
    let x = drive(&mut sac, [0.5], 70);
    let mut file = StateFile::new("sac.safetensors");
    sac.save_state(&mut file);
    let bytes = file.to_bytes().unwrap();
    let mut restored =
        Sac::load_state(&StateFile::from_bytes(&bytes, "sac.safetensors").unwrap()).unwrap();
    assert_eq!(restored.steps(), 70);
    let (a, b) = (drive(&mut sac, x, 60), drive(&mut restored, x, 60));
    assert_eq!(a[0].to_bits(), b[0].to_bits());
    assert_eq!(probe(&mut sac), probe(&mut restored));
    let (mut again, mut again_restored) = (StateFile::new("a"), StateFile::new("a"));
    sac.save_state(&mut again);
    restored.save_state(&mut again_restored);
    assert_eq!(again, again_restored);

    let mut broken = StateFile::from_bytes(&bytes, "sac.safetensors").unwrap();
    broken.tensors.get_mut("sac.actor").unwrap().pop();
    let err = Sac::load_state(&broken).unwrap_err().to_string();
    assert!(
        err.contains("sac.safetensors") && err.contains("sac.actor"),
        "{err}"
    );
    let err = StateFile::from_bytes(b"junk", "x.safetensors")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("x.safetensors"), "{err}");
}
