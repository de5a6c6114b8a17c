//! SAC learns an easy continuous-control problem within seconds: a 2-D point mass that must
//! reach and stay at the origin.
//!
//! Scene (written here: the model crate knows no simulator): position `p ∈ [−1, 1]²`, action
//! `a ∈ [−1, 1]²`, `p' = clamp(p + 0.2·a)`, reward `−‖p'‖`, start uniform in the square,
//! episodes of 20 steps ended by truncation only (so the buffer stores `done = false`).
//! The untrained deterministic policy scores about −16; SAC reaches about −1.6 after 3000 steps
//! (seeds 1–3; −3.6 ± 0.3 at step 1500), in under two seconds.

use model::sac::{Sac, SacConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const HORIZON: usize = 20;

fn step(p: [f32; 2], a: &[f32]) -> ([f32; 2], f32) {
    let next = [
        (p[0] + 0.2 * a[0]).clamp(-1.0, 1.0),
        (p[1] + 0.2 * a[1]).clamp(-1.0, 1.0),
    ];
    (next, -(next[0] * next[0] + next[1] * next[1]).sqrt())
}

fn start(rng: &mut ChaCha8Rng) -> [f32; 2] {
    [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]
}

/// Mean return of the deterministic policy over `episodes` fixed starts.
fn evaluate(sac: &mut Sac, episodes: usize) -> f32 {
    let mut rng = ChaCha8Rng::seed_from_u64(999);
    let mut total = 0.0;
    for _ in 0..episodes {
        let mut p = start(&mut rng);
        for _ in 0..HORIZON {
            let a = sac.act_deterministic(&p);
            let (next, r) = step(p, &a);
            total += r;
            p = next;
        }
    }
    total / episodes as f32
}

#[test]
fn sac_reaches_the_origin_on_a_point_mass() {
    // small networks and batch keep the test to seconds; everything else is CleanRL's default
    let cfg = SacConfig::default()
        .seed(1)
        .hidden(vec![64, 64])
        .batch_size(64)
        .learning_starts(400);
    let mut sac = Sac::new(cfg, 2, 2);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let before = evaluate(&mut sac, 20);
    let mut p = start(&mut rng);
    let mut curve = Vec::new();
    for t in 1..=3000 {
        let a = sac.act(&p);
        let (next, r) = step(p, &a);
        sac.observe(&p, &a, r, &next, false);
        p = if t % HORIZON == 0 {
            start(&mut rng)
        } else {
            next
        };
        if t % 500 == 0 {
            curve.push((t, evaluate(&mut sac, 20)));
        }
    }
    eprintln!("untrained {before:.2}; (step, return): {curve:?}");
    let last = curve.last().unwrap().1;
    assert!(
        last > -3.0,
        "SAC should reach the origin: return {last} (untrained {before})"
    );
}
