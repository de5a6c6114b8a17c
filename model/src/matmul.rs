//! Row-major GEMM helpers over faer, parallelised by hand.
//!
//! All activations are token-major `[rows × features]` slices and weights are stored `[out × in]`
//! (PyTorch/llm.c layout). faer is always called with `Par::Seq` into preallocated outputs; the
//! parallelism comes from rayon over row chunks (forward and input gradient) or over blocks of
//! output rows (weight gradient), as measured fastest with `mpdt bench train`. Every split depends only on
//! the shape, never on the thread count, so results are bit-identical for any rayon pool size.
//!
//! Every product goes through [`product`], which runs it on the [`Kernel`] the run's precision
//! resolved to.

use crate::avx512_bf16;
use crate::precision::Kernel;
use crate::scalar::Scalar;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use rayon::prelude::*;
use std::any::TypeId;

/// `out (=|+=) alpha · a · b` on `kernel`, sequentially (`Par::Seq`), leaving the vector upper
/// state clean. [`Kernel::Bf16Portable`] multiplies bf16-rounded copies of `a` and `b` with f32
/// accumulation, the exact reference of a hardware bf16 kernel up to summation order;
/// [`Kernel::Avx512Bf16`] is that hardware kernel for `f32` (the `f64` gradient-check builds run
/// the portable reference instead).
pub fn product<T: Scalar>(
    kernel: Kernel,
    out: MatMut<'_, T>,
    acc: Accum,
    a: MatRef<'_, T>,
    b: MatRef<'_, T>,
    alpha: T,
) {
    match kernel {
        Kernel::F32 => matmul(out, acc, a, b, alpha, Par::Seq),
        Kernel::Avx512Bf16 if TypeId::of::<T>() == TypeId::of::<f32>() => {
            // SAFETY: `T` is `f32`, so the views are reinterpreted as what they are.
            let (out, a, b, alpha) =
                unsafe { (cast_mut(out), cast(a), cast(b), *(&raw const alpha).cast()) };
            avx512_bf16::product(out, acc, a, b, alpha);
        }
        Kernel::Bf16Portable | Kernel::Avx512Bf16 => {
            let a = rounded(a);
            let b = rounded(b);
            matmul(out, acc, a.as_ref(), b.as_ref(), alpha, Par::Seq);
        }
    }
    clear_upper_state();
}

/// `m` as a view of `U`.
///
/// # Safety
/// `T` and `U` must be the same type.
unsafe fn cast<T, U>(m: MatRef<'_, T>) -> MatRef<'_, U> {
    unsafe {
        MatRef::from_raw_parts(
            m.as_ptr().cast(),
            m.nrows(),
            m.ncols(),
            m.row_stride(),
            m.col_stride(),
        )
    }
}

/// `m` as a mutable view of `U`.
///
/// # Safety
/// `T` and `U` must be the same type.
unsafe fn cast_mut<T, U>(m: MatMut<'_, T>) -> MatMut<'_, U> {
    unsafe {
        MatMut::from_raw_parts_mut(
            m.as_ptr_mut().cast(),
            m.nrows(),
            m.ncols(),
            m.row_stride(),
            m.col_stride(),
        )
    }
}

/// A bf16-rounded copy of `m`.
fn rounded<T: Scalar>(m: MatRef<'_, T>) -> Mat<T> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)].round_bf16())
}

/// Rows per chunk for row-parallel products: two chunks at least (so two cores are busy at batch
/// 16), about 2048 rows each at large batches. A function of `rows` only (determinism).
pub fn chunk_rows(rows: usize) -> usize {
    let chunks = if rows < 64 { 1 } else { (rows / 2048).max(2) };
    rows.div_ceil(chunks).max(1)
}

/// Clears the upper halves of the vector registers (`vzeroupper`) after a faer product.
///
/// faer's hand-written AVX-512 micro-kernels return with dirty upper register state. The rest of
/// this crate is compiled for baseline x86-64, i.e. legacy-SSE encodings, and every SSE
/// instruction executed while the upper state is dirty pays a merge penalty: in `perf` the scalar
/// loops after a GEMM (softmax, LayerNorm, glibc `expf`) showed up several times slower than
/// their instruction count. Call this after every `matmul` whose caller then runs scalar code.
#[inline]
pub fn clear_upper_state() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked above), which is all `vzeroupper` needs.
        unsafe { zero_upper() }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}

/// Row-major view `[rows × cols]` of a slice.
pub fn view<T: Scalar>(s: &[T], rows: usize, cols: usize) -> MatRef<'_, T> {
    MatRef::from_row_major_slice(s, rows, cols)
}

/// Mutable row-major view `[rows × cols]` of a slice.
pub fn view_mut<T: Scalar>(s: &mut [T], rows: usize, cols: usize) -> MatMut<'_, T> {
    MatMut::from_row_major_slice_mut(s, rows, cols)
}

/// `out[r×n] (=|+=) a[r×k] · b` for any `[k×n]` view `b` (a weight `[n×k]` transposed for the
/// Linear forward `x·Wᵀ`, as stored for its input gradient `dY·W`) on `r = a.len() / k` rows with
/// `Par::Seq`: callers parallelise over row chunks themselves.
pub fn gemm_rows<T: Scalar>(kernel: Kernel, out: &mut [T], acc: Accum, a: &[T], b: MatRef<'_, T>) {
    let (k, n) = (b.nrows(), b.ncols());
    let r = a.len() / k.max(1);
    product(kernel, view_mut(out, r, n), acc, view(a, r, k), b, T::ONE);
}

/// `out[m×n] (=|+=) a[m×k] · b[k×n]`: the Linear input gradient `dY·W`.
#[allow(clippy::too_many_arguments)]
pub fn gemm_ab<T: Scalar>(
    kernel: Kernel,
    out: &mut [T],
    acc: Accum,
    a: &[T],
    b: &[T],
    m: usize,
    k: usize,
    n: usize,
) {
    assert!(
        out.len() == m * n && a.len() == m * k && b.len() == k * n,
        "gemm_ab shapes"
    );
    let rows = chunk_rows(m);
    out.par_chunks_mut(rows * n)
        .zip(a.par_chunks(rows * k))
        .for_each(|(o, a)| gemm_rows(kernel, o, acc, a, view(b, k, n)));
}

/// `out[n×k] += aᵀ · b` with `a [m×n]`, `b [m×k]`: the Linear weight gradient `dYᵀ·X`, reduced
/// over all `m` rows in one product per block of output rows (no partial buffers).
pub fn gemm_atb_acc<T: Scalar>(
    kernel: Kernel,
    out: &mut [T],
    a: &[T],
    b: &[T],
    m: usize,
    n: usize,
    k: usize,
) {
    assert!(
        out.len() == n * k && a.len() == m * n && b.len() == m * k,
        "gemm_atb shapes"
    );
    let blocks = if n >= 32 { 2 } else { 1 };
    let per = n.div_ceil(blocks);
    let a = view(a, m, n);
    let b = view(b, m, k);
    out.par_chunks_mut(per * k).enumerate().for_each(|(i, o)| {
        let r = o.len() / k.max(1);
        let lhs = a.subcols(i * per, r).transpose();
        product(kernel, view_mut(o, r, k), Accum::Add, lhs, b, T::ONE);
    });
}

/// Sequential column sums `out[n] += Σ_rows a[rows×n]` in row order (a chunk's bias gradient).
pub fn col_sum_seq<T: Scalar>(out: &mut [T], a: &[T], n: usize) {
    for row in a.chunks_exact(n) {
        for (d, &v) in out.iter_mut().zip(row) {
            *d += v;
        }
    }
}

/// Column sums `out[n] += Σ_rows a[rows×n]` (bias gradients), in a fixed row order.
pub fn col_sum_acc<T: Scalar>(out: &mut [T], a: &[T], n: usize) {
    let blocks = if n >= 64 { 2 } else { 1 };
    let per = n.div_ceil(blocks);
    out.par_chunks_mut(per).enumerate().for_each(|(i, o)| {
        let (c0, len) = (i * per, o.len());
        for row in a.chunks_exact(n) {
            for (d, &v) in o.iter_mut().zip(&row[c0..c0 + len]) {
                *d += v;
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Naive triple loop: `c[m×n] = Σ_p a(i,p) b(p,j)` with accessor closures.
    fn naive(
        m: usize,
        n: usize,
        kk: usize,
        a: impl Fn(usize, usize) -> f64,
        b: impl Fn(usize, usize) -> f64,
    ) -> Vec<f64> {
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..kk).map(|p| a(i, p) * b(p, j)).sum();
            }
        }
        c
    }

    fn rand_vec(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
        (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
    }

    fn assert_close(got: &[f64], want: &[f64]) {
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() <= 1e-12 * (1.0 + w.abs()), "got {g} want {w}");
        }
    }

    /// Shapes straddle faer's tile sizes (15/16/17, 127/128/129) and the row-chunk boundary.
    const SHAPES: [(usize, usize, usize); 6] = [
        (15, 16, 17),
        (16, 17, 15),
        (127, 128, 129),
        (129, 3, 64),
        (4097, 17, 33),
        (1, 129, 1),
    ];

    #[test]
    fn gemm_rows_matches_naive_replace_and_add() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for (m, k, n) in SHAPES {
            let a = rand_vec(&mut rng, m * k);
            let b = rand_vec(&mut rng, n * k);
            let c0 = rand_vec(&mut rng, m * n);
            let want = naive(m, n, k, |i, p| a[i * k + p], |p, j| b[j * k + p]);
            let mut out = c0.clone();
            gemm_rows(
                Kernel::F32,
                &mut out,
                Accum::Replace,
                &a,
                view(&b, n, k).transpose(),
            );
            assert_close(&out, &want);
            let mut out = c0.clone();
            gemm_rows(
                Kernel::F32,
                &mut out,
                Accum::Add,
                &a,
                view(&b, n, k).transpose(),
            );
            let want_add: Vec<f64> = want.iter().zip(&c0).map(|(w, c)| w + c).collect();
            assert_close(&out, &want_add);
        }
    }

    #[test]
    fn gemm_ab_and_atb_match_naive() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for (m, k, n) in SHAPES {
            let a = rand_vec(&mut rng, m * k);
            let b = rand_vec(&mut rng, k * n);
            let mut out = vec![0.0; m * n];
            gemm_ab(Kernel::F32, &mut out, Accum::Replace, &a, &b, m, k, n);
            assert_close(
                &out,
                &naive(m, n, k, |i, p| a[i * k + p], |p, j| b[p * n + j]),
            );
            // aᵀ·b with a [m×k], b [m×n] → [k×n]
            let b2 = rand_vec(&mut rng, m * n);
            let init = rand_vec(&mut rng, k * n);
            let mut out = init.clone();
            gemm_atb_acc(Kernel::F32, &mut out, &a, &b2, m, k, n);
            let want = naive(k, n, m, |i, p| a[p * k + i], |p, j| b2[p * n + j]);
            let want: Vec<f64> = want.iter().zip(&init).map(|(w, c)| w + c).collect();
            assert_close(&out, &want);
        }
    }

    /// The portable bf16 kernel equals an f64 product of the bf16-rounded operands up to f32
    /// summation order (products of two bf16 values are exact in f32), on odd shapes, tile edges
    /// and strided, transposed operands; and it differs from the f32 product, so it did round.
    #[test]
    fn bf16_portable_is_the_f32_product_of_rounded_operands() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for (m, k, n) in SHAPES {
            let a: Vec<f32> = (0..m * k).map(|_| rng.random_range(-1.0..1.0)).collect();
            // b stored [n×k] and used transposed: a strided operand
            let b: Vec<f32> = (0..n * k).map(|_| rng.random_range(-1.0..1.0)).collect();
            let r = |v: f32| f64::from(v.round_bf16());
            let want = naive(m, n, k, |i, p| r(a[i * k + p]), |p, j| r(b[j * k + p]));
            let bound = naive(
                m,
                n,
                k,
                |i, p| r(a[i * k + p]).abs(),
                |p, j| r(b[j * k + p]).abs(),
            );
            let mut got = vec![0.0f32; m * n];
            gemm_rows(
                Kernel::Bf16Portable,
                &mut got,
                Accum::Replace,
                &a,
                view(&b, n, k).transpose(),
            );
            let mut f32_out = vec![0.0f32; m * n];
            gemm_rows(
                Kernel::F32,
                &mut f32_out,
                Accum::Replace,
                &a,
                view(&b, n, k).transpose(),
            );
            for ((g, w), s) in got.iter().zip(&want).zip(&bound) {
                let tol = k as f64 * f64::from(f32::EPSILON) * s;
                assert!(
                    (f64::from(*g) - w).abs() <= tol,
                    "got {g} want {w} (±{tol})"
                );
            }
            if k > 1 {
                assert_ne!(got, f32_out, "{m}×{k}×{n}: bf16 rounded nothing");
            }
        }
    }

    #[test]
    fn col_sum_matches_naive() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for (rows, n) in [(7, 129), (1, 1), (100, 64)] {
            let a = rand_vec(&mut rng, rows * n);
            let mut out = vec![1.0; n];
            col_sum_acc(&mut out, &a, n);
            for j in 0..n {
                let want = 1.0 + (0..rows).map(|r| a[r * n + j]).sum::<f64>();
                assert!((out[j] - want).abs() < 1e-12);
            }
        }
    }
}
