//! Central finite-difference gradient checking in `f64` (test only).
//!
//! Layers are checked with llm.c's trick: the scalar `Σ out ⊙ dout` for a random `dout` has
//! gradient exactly the layer's backward of `dout`. In `f64` with step 1e-5 the central
//! difference has truncation error O(h²)·f‴ ≈ 1e-10 and rounding error ≈ 1e-16/h ≈ 1e-11, so a
//! bound `|a − n| ≤ 1e-6·max(|a|, |n|) + 1e-7` leaves a wide margin yet catches any wrong term.
//! The absolute part is needed because the attention masks add −1e4 to scores: `s − 1e4` keeps
//! only ulp(1e4) ≈ 1.8e-12 of `s`, which after dividing by 2h is ≈ 1e-7 of noise in the numeric
//! derivative (observed: up to 1.5e-8).

use rand::Rng;

/// Finite-difference step.
const H: f64 = 1e-5;

/// Uniform `[-1, 1)` test vector.
pub fn rand_vec(rng: &mut impl Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

/// Asserts `analytic ≈ ∂f/∂x` by central differences at every coordinate of `x`.
pub fn check_grads(name: &str, x: &[f64], analytic: &[f64], f: impl FnMut(&[f64]) -> f64) {
    check_grads_at(name, x, analytic, (0..x.len()).collect(), f);
}

/// As [`check_grads`] but only at the coordinates `idx` (for large tensors).
pub fn check_grads_at(
    name: &str,
    x: &[f64],
    analytic: &[f64],
    idx: Vec<usize>,
    mut f: impl FnMut(&[f64]) -> f64,
) {
    assert_eq!(x.len(), analytic.len(), "{name}: gradient length");
    let mut xp = x.to_vec();
    for i in idx {
        let orig = xp[i];
        xp[i] = orig + H;
        let up = f(&xp);
        xp[i] = orig - H;
        let down = f(&xp);
        xp[i] = orig;
        let num = (up - down) / (2.0 * H);
        let err = (analytic[i] - num).abs();
        let tol = 1e-6 * analytic[i].abs().max(num.abs()) + 1e-7;
        assert!(
            err <= tol,
            "{name}[{i}]: analytic {} numeric {num} err {err:e} > tol {tol:e}",
            analytic[i]
        );
    }
}

/// As [`check_grads`] for a piecewise-smooth `f` returning `(value, piece)` where `piece`
/// identifies the linear region (e.g. a hash of all ReLU signs). Coordinates whose `±h` probes
/// land in different pieces straddle a kink, where the derivative is undefined; they are skipped,
/// and the check fails if more than 5 % are.
pub fn check_grads_piecewise(
    name: &str,
    x: &[f64],
    analytic: &[f64],
    mut f: impl FnMut(&[f64]) -> (f64, u64),
) {
    let mut straddling = 0;
    let mut xp = x.to_vec();
    let mut smooth = Vec::new();
    for i in 0..x.len() {
        let orig = xp[i];
        xp[i] = orig + H;
        let up = f(&xp).1;
        xp[i] = orig - H;
        let down = f(&xp).1;
        xp[i] = orig;
        if up == down {
            smooth.push(i)
        } else {
            straddling += 1
        }
    }
    assert!(
        straddling * 20 <= x.len(),
        "{name}: {straddling} of {} coordinates straddle a kink",
        x.len()
    );
    check_grads_at(name, x, analytic, smooth, |v| f(v).0);
}
