//! Masked action MSE (kzl `seq_trainer.py`: `action_preds[mask > 0]` vs targets, `F.mse_loss`).

use crate::scalar::Scalar;

/// Mean of `(pred − target)²` over the valid `(step, dim)` entries (`mask[step] > 0`); writes
/// `dpred = ∂loss/∂pred` (zero at padded steps). Returns 0 with zero gradient if nothing is valid.
pub fn masked_mse<T: Scalar>(
    dpred: &mut [T],
    pred: &[T],
    target: &[T],
    mask: &[T],
    act_dim: usize,
) -> f64 {
    let valid = mask.iter().filter(|&&m| m > T::ZERO).count();
    let denom = (valid * act_dim).max(1) as f64;
    let scale = T::from_f64(2.0 / denom);
    let mut sum = 0.0;
    for (((d, p), y), &m) in dpred
        .chunks_exact_mut(act_dim)
        .zip(pred.chunks_exact(act_dim))
        .zip(target.chunks_exact(act_dim))
        .zip(mask)
    {
        for ((d, &p), &y) in d.iter_mut().zip(p).zip(y) {
            if m > T::ZERO {
                let e = p - y;
                sum += (e * e).to_f64();
                *d = scale * e;
            } else {
                *d = T::ZERO;
            }
        }
    }
    sum / denom
}
