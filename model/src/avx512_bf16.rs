//! The AVX512-BF16 GEMM: `out (=|+=) alpha · a · b` with both operands rounded to bfloat16 and
//! multiplied with f32 accumulation by `vdpbf16ps` (AMD Zen 4/5, Intel Cooper Lake and later).
//!
//! `vdpbf16ps acc, x, y` adds to each f32 lane `l` the two products `x[2l]·y[2l] + x[2l+1]·y[2l+1]`
//! (Intel 64 and IA-32 Architectures Software Developer's Manual, vol. 2A, VDPBF16PS). So both
//! operands are packed as *pairs* of bf16 along the reduction dimension k, one pair per 32-bit
//! slot: `b` in blocks of [`NR`] columns, `[k/2][NR]` pairs (the "VNNI" layout), `a` in panels of
//! [`MR`] rows whose pairs are broadcast to all lanes. A micro-kernel holds an `MR × NR` f32 tile
//! in 24 of the 32 vector registers. k is cut into blocks of `2·KCP` so that one `b` block
//! (`KCP × NR` pairs, 16 KiB) stays in L1 while every row panel streams past it.
//!
//! Rounding is the hardware's (`vcvtne2ps2bf16`): to nearest even, NaN stays NaN, and a denormal
//! input becomes a signed zero. The scalar packing paths (operands that are contiguous in neither
//! direction) round the same way, so a product does not depend on its operands' strides. The
//! result equals an f32 product of the rounded operands up to summation order, which depends only
//! on the shape: the kernel is deterministic.

use faer::{Accum, MatMut, MatRef};
use std::cell::RefCell;

/// Rows of `a` per micro-kernel tile.
const MR: usize = 12;
/// Rows of `a` packed at once when its columns are contiguous (20 panels, 120 KiB), so that each
/// column is read in one sweep instead of `MR` values at a time.
const MC: usize = 20 * MR;
/// Columns of `b` per micro-kernel tile: two 16-lane vectors.
const NR: usize = 32;
/// k pairs per block: the row-panel stride, a compile-time constant so that the micro-kernel
/// addresses every row by displacement.
const KCP: usize = 128;

/// Whether this CPU (and OS) runs the kernel: AVX-512F, AVX-512BW (the 16-bit shuffles of the
/// packing) and AVX512-BF16.
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512bf16")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The bf16 bits of `v` as `vcvtneps2bf16` rounds it: to nearest even, quiet NaN, denormals to
/// signed zero.
pub fn bf16_bits(v: f32) -> u16 {
    let bits = v.to_bits();
    if v.is_nan() {
        ((bits >> 16) | 0x40) as u16
    } else if v.is_subnormal() {
        ((bits >> 16) & 0x8000) as u16
    } else {
        let rounded = bits.wrapping_add(0x7fff + ((bits >> 16) & 1));
        (rounded >> 16) as u16
    }
}

thread_local! {
    /// Packed operands of the calling thread's current product: (`a` panel, `b` block).
    static PACKED: RefCell<(Vec<u32>, Vec<u32>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// `out (=|+=) alpha · a · b` (`a [m×k]`, `b [k×n]`, any strides) on bf16-rounded operands with f32
/// accumulation, sequentially. Panics if [`available`] is false.
pub fn product(
    out: MatMut<'_, f32>,
    acc: Accum,
    a: MatRef<'_, f32>,
    b: MatRef<'_, f32>,
    alpha: f32,
) {
    assert!(
        available(),
        "the AVX512-BF16 kernel needs avx512f, avx512bw and avx512bf16"
    );
    assert!(
        a.nrows() == out.nrows() && b.ncols() == out.ncols() && a.ncols() == b.nrows(),
        "bf16 product shapes: out {}×{}, a {}×{}, b {}×{}",
        out.nrows(),
        out.ncols(),
        a.nrows(),
        a.ncols(),
        b.nrows(),
        b.ncols()
    );
    #[cfg(target_arch = "x86_64")]
    PACKED.with(|p| {
        let (ap, bp) = &mut *p.borrow_mut();
        // SAFETY: the CPU has the features (asserted above); every pointer below stays inside
        // the views, whose strides faer guarantees.
        unsafe { x86::product(out, acc, a, b, alpha, ap, bp) }
    });
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{KCP, MC, MR, NR, bf16_bits};
    use faer::{Accum, MatMut, MatRef};
    use std::arch::x86_64::*;

    /// Where one row panel keeps its pairs: row-major (`[MR][KCP]`, from rows contiguous in k) or
    /// pair-major (`[kcp][MR]`, from columns contiguous in m).
    #[derive(Clone, Copy, PartialEq)]
    enum Panel {
        RowMajor,
        PairMajor,
    }

    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    pub(super) unsafe fn product(
        mut out: MatMut<'_, f32>,
        acc: Accum,
        a: MatRef<'_, f32>,
        b: MatRef<'_, f32>,
        alpha: f32,
        ap: &mut Vec<u32>,
        bp: &mut Vec<u32>,
    ) {
        unsafe {
            let (m, n, k) = (out.nrows(), out.ncols(), a.ncols());
            if m == 0 || n == 0 {
                return;
            }
            if k == 0 {
                if matches!(acc, Accum::Replace) {
                    out.fill(0.0);
                }
                return;
            }
            let layout = if a.col_stride() == 1 || a.row_stride() != 1 {
                Panel::RowMajor
            } else {
                Panel::PairMajor
            };
            let blocks = n.div_ceil(NR);
            ap.resize(MC * KCP, 0);
            bp.resize(blocks * KCP * NR, 0);
            let mut tile = [0f32; MR * NR];
            for k0 in (0..k).step_by(2 * KCP) {
                let kc = (2 * KCP).min(k - k0);
                let kcp = kc.div_ceil(2);
                let add = k0 > 0 || matches!(acc, Accum::Add);
                pack_b(bp, b.subrows(k0, kc), kcp);
                for i1 in (0..m).step_by(MC) {
                    let mc = MC.min(m - i1);
                    if layout == Panel::PairMajor {
                        pack_a_pairs(ap, a.submatrix(i1, k0, mc, kc), kcp);
                    }
                    for (q, i0) in (i1..i1 + mc).step_by(MR).enumerate() {
                        let mr = MR.min(m - i0);
                        let panel = match layout {
                            Panel::RowMajor => {
                                pack_a_rows(ap, a.submatrix(i0, k0, mr, kc), kcp);
                                ap.as_ptr()
                            }
                            Panel::PairMajor => ap.as_ptr().add(q * MR * KCP),
                        };
                        for j in 0..blocks {
                            let b_blk = bp.as_ptr().add(j * KCP * NR);
                            match layout {
                                Panel::RowMajor => {
                                    tile_kernel::<KCP, 1>(panel, b_blk, kcp, &mut tile)
                                }
                                Panel::PairMajor => {
                                    tile_kernel::<1, MR>(panel, b_blk, kcp, &mut tile)
                                }
                            }
                            let nc = NR.min(n - j * NR);
                            let dst = out.as_mut().submatrix_mut(i0, j * NR, mr, nc);
                            write_tile(dst, &tile, alpha, add);
                        }
                    }
                }
            }
        }
    }

    /// The `MR × NR` tile `Σ_p a_pairs(i, p) · b_pairs(p, j)` over `kcp` pairs, with the pair of row
    /// `i` at `a + i·SI + p·SKP` (32-bit slots) and `b` packed `[kcp][NR]`.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    #[inline]
    unsafe fn tile_kernel<const SI: usize, const SKP: usize>(
        a: *const u32,
        b: *const u32,
        kcp: usize,
        tile: &mut [f32; MR * NR],
    ) {
        unsafe {
            let mut c = [[_mm512_setzero_ps(); 2]; MR];
            for p in 0..kcp {
                let b0: __m512bh = std::mem::transmute(_mm512_loadu_si512(b.add(p * NR).cast()));
                let b1: __m512bh =
                    std::mem::transmute(_mm512_loadu_si512(b.add(p * NR + 16).cast()));
                for (i, ci) in c.iter_mut().enumerate() {
                    let pair = *a.add(i * SI + p * SKP) as i32;
                    let x: __m512bh = std::mem::transmute(_mm512_set1_epi32(pair));
                    ci[0] = _mm512_dpbf16_ps(ci[0], x, b0);
                    ci[1] = _mm512_dpbf16_ps(ci[1], x, b1);
                }
            }
            for (i, ci) in c.iter().enumerate() {
                _mm512_storeu_ps(tile.as_mut_ptr().add(i * NR), ci[0]);
                _mm512_storeu_ps(tile.as_mut_ptr().add(i * NR + 16), ci[1]);
            }
        }
    }

    /// `dst (= | +=) alpha · tile` on the tile's first `dst.nrows() × dst.ncols()` entries.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    unsafe fn write_tile(mut dst: MatMut<'_, f32>, tile: &[f32; MR * NR], alpha: f32, add: bool) {
        unsafe {
            let (rows, cols) = (dst.nrows(), dst.ncols());
            if dst.col_stride() == 1 {
                let va = _mm512_set1_ps(alpha);
                for r in 0..rows {
                    let row = dst.as_mut().row_mut(r).as_ptr_mut();
                    for h in 0..2 {
                        let c0 = h * 16;
                        if c0 >= cols {
                            break;
                        }
                        let mask = lanes(cols - c0);
                        let t = _mm512_loadu_ps(tile.as_ptr().add(r * NR + c0));
                        let v = if add {
                            _mm512_fmadd_ps(va, t, _mm512_maskz_loadu_ps(mask, row.add(c0)))
                        } else {
                            _mm512_mul_ps(va, t)
                        };
                        _mm512_mask_storeu_ps(row.add(c0), mask, v);
                    }
                }
            } else {
                for r in 0..rows {
                    for c in 0..cols {
                        let v = alpha * tile[r * NR + c];
                        let d = &mut dst[(r, c)];
                        *d = if add { *d + v } else { v };
                    }
                }
            }
        }
    }

    /// The mask of the first `min(n, 16)` lanes.
    fn lanes(n: usize) -> __mmask16 {
        if n >= 16 { 0xffff } else { (1u16 << n) - 1 }
    }

    /// Interleaves the bf16 roundings of `lo` and `hi` lane by lane: slot `l` of the result holds
    /// the pair (`lo[l]`, `hi[l]`), `lo` in the low half.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    #[inline]
    unsafe fn pairs(lo: __m512, hi: __m512) -> __m512i {
        unsafe {
            // cvtne2ps puts lo's 16 bf16 in the low 256 bits and hi's above them
            let both: __m512i = std::mem::transmute(_mm512_cvtne2ps_pbh(hi, lo));
            let idx = _mm512_set_epi16(
                31, 15, 30, 14, 29, 13, 28, 12, 27, 11, 26, 10, 25, 9, 24, 8, 23, 7, 22, 6, 21, 5,
                20, 4, 19, 3, 18, 2, 17, 1, 16, 0,
            );
            _mm512_permutexvar_epi16(idx, both)
        }
    }

    /// The bf16 roundings of the `min(left, 32)` contiguous values at `src`, zero past them, in
    /// order: 16 pairs of consecutive values.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    #[inline]
    unsafe fn run_pairs(src: *const f32, left: usize) -> __m512i {
        unsafe {
            let (lo, hi) = if left >= 32 {
                (_mm512_loadu_ps(src), _mm512_loadu_ps(src.add(16)))
            } else {
                // a masked-off lane is not read, so its address may lie past the run
                let hi =
                    _mm512_maskz_loadu_ps(lanes(left.saturating_sub(16)), src.wrapping_add(16));
                (_mm512_maskz_loadu_ps(lanes(left), src), hi)
            };
            std::mem::transmute::<__m512bh, __m512i>(_mm512_cvtne2ps_pbh(hi, lo))
        }
    }

    /// Packs `a [mr × kc]` row-major, row `r` at `ap[r·KCP..]`, zero rows up to `MR`.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    unsafe fn pack_a_rows(ap: &mut [u32], a: MatRef<'_, f32>, kcp: usize) {
        unsafe {
            let (mr, kc) = (a.nrows(), a.ncols());
            for r in 0..MR {
                let dst = &mut ap[r * KCP..r * KCP + kcp];
                if r >= mr {
                    dst.fill(0);
                } else if a.col_stride() == 1 {
                    let src = a.row(r).as_ptr();
                    for (q, d) in dst.chunks_mut(16).enumerate() {
                        let v = run_pairs(src.add(32 * q), kc - 32 * q);
                        _mm512_mask_storeu_epi32(d.as_mut_ptr().cast(), lanes(d.len()), v);
                    }
                } else {
                    for (p, d) in dst.iter_mut().enumerate() {
                        *d = scalar_pair(a, r, 2 * p, kc);
                    }
                }
            }
        }
    }

    /// Packs `a [mc × kc]`, whose columns are contiguous, in panels of `MR` rows, panel `q` at
    /// `ap[q·MR·KCP..]` pair-major: pair `p` of its row `r` at `p·MR + r`, zero rows up to `MR`.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    unsafe fn pack_a_pairs(ap: &mut [u32], a: MatRef<'_, f32>, kcp: usize) {
        unsafe {
            let (mc, kc) = (a.nrows(), a.ncols());
            for p in 0..kcp {
                let c0 = a.col(2 * p).as_ptr();
                let c1 = (2 * p + 1 < kc).then(|| a.col(2 * p + 1).as_ptr());
                for (q, r0) in (0..mc).step_by(MR).enumerate() {
                    let mask = lanes((mc - r0).min(MR));
                    let lo = _mm512_maskz_loadu_ps(mask, c0.add(r0));
                    let hi = match c1 {
                        Some(c1) => _mm512_maskz_loadu_ps(mask, c1.add(r0)),
                        None => _mm512_setzero_ps(),
                    };
                    let dst = ap.as_mut_ptr().add(q * MR * KCP + p * MR);
                    _mm512_mask_storeu_epi32(dst.cast(), lanes(MR), pairs(lo, hi));
                }
            }
        }
    }

    /// Packs `b [kc × n]` in blocks of `NR` columns, block `j` at `bp[j·KCP·NR..]` as `[kcp][NR]`
    /// pairs, zero columns past `n`.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    unsafe fn pack_b(bp: &mut [u32], b: MatRef<'_, f32>, kcp: usize) {
        unsafe {
            let (kc, n) = (b.nrows(), b.ncols());
            for (j, blk) in bp.chunks_mut(KCP * NR).enumerate() {
                let j0 = j * NR;
                let nc = NR.min(n - j0);
                let blk = &mut blk[..kcp * NR];
                if b.col_stride() == 1 {
                    pack_b_rows(blk, b.subcols(j0, nc), kcp);
                } else if b.row_stride() == 1 {
                    pack_b_cols(blk, b.subcols(j0, nc), kcp);
                } else {
                    for (p, dst) in blk.chunks_exact_mut(NR).enumerate() {
                        for (c, d) in dst.iter_mut().enumerate() {
                            *d = if c < nc {
                                scalar_pair(b.transpose(), j0 + c, 2 * p, kc)
                            } else {
                                0
                            };
                        }
                    }
                }
            }
        }
    }

    /// [`pack_b`] of one block `b [kc × nc]` whose rows are contiguous: rows `2p` and `2p + 1`
    /// interleaved.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    unsafe fn pack_b_rows(blk: &mut [u32], b: MatRef<'_, f32>, kcp: usize) {
        unsafe {
            let (kc, nc) = (b.nrows(), b.ncols());
            for (p, dst) in blk.chunks_exact_mut(NR).enumerate().take(kcp) {
                let r0 = b.row(2 * p).as_ptr();
                let r1 = (2 * p + 1 < kc).then(|| b.row(2 * p + 1).as_ptr());
                for c0 in [0, 16] {
                    let mask = lanes(nc.saturating_sub(c0));
                    // a masked-off lane is not read, so its address may lie past the row
                    let lo = _mm512_maskz_loadu_ps(mask, r0.wrapping_add(c0));
                    let hi = match r1 {
                        Some(r1) => _mm512_maskz_loadu_ps(mask, r1.wrapping_add(c0)),
                        None => _mm512_setzero_ps(),
                    };
                    _mm512_storeu_si512(dst.as_mut_ptr().add(c0).cast(), pairs(lo, hi));
                }
            }
        }
    }

    /// [`pack_b`] of one block `b [kc × nc]` whose columns are contiguous: each column's pairs are
    /// adjacent values, so 16 columns × 16 pairs are converted as 16 rows and transposed.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    unsafe fn pack_b_cols(blk: &mut [u32], b: MatRef<'_, f32>, kcp: usize) {
        unsafe {
            let (kc, nc) = (b.nrows(), b.ncols());
            for c0 in [0, 16] {
                for q in 0..kcp.div_ceil(16) {
                    let v0 = 32 * q;
                    let mut rows = [_mm512_setzero_si512(); 16];
                    for (i, row) in rows.iter_mut().enumerate().take(nc.saturating_sub(c0)) {
                        *row = run_pairs(b.col(c0 + i).as_ptr().add(v0), kc - v0);
                    }
                    let pairs = transpose16(rows);
                    for (p, v) in pairs.iter().enumerate().take(kcp - 16 * q) {
                        let dst = blk.as_mut_ptr().add((16 * q + p) * NR + c0);
                        _mm512_storeu_si512(dst.cast(), *v);
                    }
                }
            }
        }
    }

    /// The transpose of a 16 × 16 matrix of 32-bit values held as 16 rows: 32- and 64-bit unpacks
    /// within 128-bit lanes, then two rounds of lane shuffles.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    #[inline]
    unsafe fn transpose16(r: [__m512i; 16]) -> [__m512i; 16] {
        let mut t = [_mm512_setzero_si512(); 16];
        for i in 0..8 {
            t[2 * i] = _mm512_unpacklo_epi32(r[2 * i], r[2 * i + 1]);
            t[2 * i + 1] = _mm512_unpackhi_epi32(r[2 * i], r[2 * i + 1]);
        }
        // u[4g + s]: in lane L, column 4L + s of rows 4g..4g + 4
        let mut u = [_mm512_setzero_si512(); 16];
        for g in 0..4 {
            let (lo, hi) = (t[4 * g], t[4 * g + 1]);
            let (lo2, hi2) = (t[4 * g + 2], t[4 * g + 3]);
            u[4 * g] = _mm512_unpacklo_epi64(lo, lo2);
            u[4 * g + 1] = _mm512_unpackhi_epi64(lo, lo2);
            u[4 * g + 2] = _mm512_unpacklo_epi64(hi, hi2);
            u[4 * g + 3] = _mm512_unpackhi_epi64(hi, hi2);
        }
        let mut out = [_mm512_setzero_si512(); 16];
        for s in 0..4 {
            let even_a = _mm512_shuffle_i32x4::<0x88>(u[s], u[4 + s]);
            let odd_a = _mm512_shuffle_i32x4::<0xdd>(u[s], u[4 + s]);
            let even_b = _mm512_shuffle_i32x4::<0x88>(u[8 + s], u[12 + s]);
            let odd_b = _mm512_shuffle_i32x4::<0xdd>(u[8 + s], u[12 + s]);
            out[s] = _mm512_shuffle_i32x4::<0x88>(even_a, even_b);
            out[8 + s] = _mm512_shuffle_i32x4::<0xdd>(even_a, even_b);
            out[4 + s] = _mm512_shuffle_i32x4::<0x88>(odd_a, odd_b);
            out[12 + s] = _mm512_shuffle_i32x4::<0xdd>(odd_a, odd_b);
        }
        out
    }

    /// The pair (`m[r, c]`, `m[r, c+1]`) as one 32-bit slot, zero past column `cols`.
    fn scalar_pair(m: MatRef<'_, f32>, r: usize, c: usize, cols: usize) -> u32 {
        let lo = u32::from(bf16_bits(m[(r, c)]));
        let hi = if c + 1 < cols {
            u32::from(bf16_bits(m[(r, c + 1)]))
        } else {
            0
        };
        lo | (hi << 16)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `bf16_bits` widened back to f32: the value the kernel multiplies.
    fn round(v: f32) -> f32 {
        f32::from_bits(u32::from(bf16_bits(v)) << 16)
    }

    #[test]
    fn scalar_rounding_is_to_nearest_even_and_flushes_denormals() {
        assert_eq!(round(1.0 + 2f32.powi(-8)), 1.0);
        assert_eq!(round(1.0 + 3.0 * 2f32.powi(-8)), 1.0 + 2f32.powi(-6));
        assert_eq!(
            round(-1.0 - 2f32.powi(-8) - 2f32.powi(-20)),
            -1.0 - 2f32.powi(-7)
        );
        assert_eq!(round(f32::MAX), f32::INFINITY);
        assert!(round(f32::NAN).is_nan());
        assert_eq!(
            round(-f32::MIN_POSITIVE / 4.0).to_bits(),
            (-0.0f32).to_bits()
        );
        // on normal values it is the `half` crate's rounding (the portable kernel's)
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..10_000 {
            let v = f32::from_bits(rng.random::<u32>());
            if v.is_normal() {
                assert_eq!(
                    round(v).to_bits(),
                    half::bf16::from_f32(v).to_f32().to_bits(),
                    "{v:e}"
                );
            }
        }
    }

    /// The hardware kernel equals an f64 product of the bf16-rounded operands up to f32 summation
    /// order, for operands contiguous along rows, along columns or neither, row- and column-major
    /// outputs, odd shapes, the edges of its 12-row and 32-column tiles and of its 256-long k
    /// blocks, both accumulation modes and any alpha.
    #[test]
    fn hardware_kernel_is_the_product_of_rounded_operands() {
        if !available() {
            eprintln!(
                "AVX512-BF16 absent on this CPU: the hardware kernel was not run \
                 (matmul's tests check the portable reference)"
            );
            return;
        }
        eprintln!("AVX512-BF16 present: testing the hardware kernel");
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let shapes = [
            (1, 1, 1),
            (12, 32, 2),
            (13, 33, 3),
            (11, 31, 257),
            (25, 65, 256),
            (40, 128, 513),
            (7, 3, 128),
            (100, 17, 31),
        ];
        for (si, &(m, n, k)) in shapes.iter().enumerate() {
            let a_buf: Vec<f32> = (0..4 * m * k)
                .map(|_| rng.random_range(-2.0..2.0))
                .collect();
            let b_buf: Vec<f32> = (0..4 * k * n)
                .map(|_| rng.random_range(-2.0..2.0))
                .collect();
            let init: Vec<f32> = (0..m * n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let alpha = if si % 2 == 0 { 1.0 } else { -0.75 };
            // (row stride, column stride): contiguous along rows, along columns, neither
            let a_strides = [(k as isize, 1), (1, m as isize), (2, 4 * m as isize)];
            let b_strides = [(n as isize, 1), (1, k as isize), (2, 4 * k as isize)];
            for (ars, acs) in a_strides {
                for (brs, bcs) in b_strides {
                    // SAFETY: every view stays inside its buffer of 4·rows·cols values
                    let a = unsafe { MatRef::from_raw_parts(a_buf.as_ptr(), m, k, ars, acs) };
                    let b = unsafe { MatRef::from_raw_parts(b_buf.as_ptr(), k, n, brs, bcs) };
                    for (add, row_major) in
                        [(false, true), (true, true), (false, false), (true, false)]
                    {
                        let mut out = init.clone();
                        let view = if row_major {
                            MatMut::from_row_major_slice_mut(&mut out, m, n)
                        } else {
                            MatMut::from_column_major_slice_mut(&mut out, m, n)
                        };
                        let accum = if add { Accum::Add } else { Accum::Replace };
                        product(view, accum, a, b, alpha);
                        let at = |i: usize, j: usize| if row_major { i * n + j } else { j * m + i };
                        for i in 0..m {
                            for j in 0..n {
                                let (mut want, mut bound) = (0f64, 0f64);
                                for p in 0..k {
                                    let t =
                                        f64::from(round(a[(i, p)])) * f64::from(round(b[(p, j)]));
                                    want += t;
                                    bound += t.abs();
                                }
                                let base = if add { f64::from(init[at(i, j)]) } else { 0.0 };
                                let want = base + f64::from(alpha) * want;
                                let tol = (k as f64 + 2.0)
                                    * f64::from(f32::EPSILON)
                                    * (bound + base.abs());
                                let got = f64::from(out[at(i, j)]);
                                assert!(
                                    (got - want).abs() <= tol,
                                    "{m}×{k}×{n} a strides ({ars},{acs}) b ({brs},{bcs}) add {add} \
                                     row-major out {row_major} ({i},{j}): got {got} want {want} ±{tol}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// The hardware conversion `vcvtne2ps2bf16` rounds as [`bf16_bits`] does, specials included.
    #[test]
    fn hardware_rounding_matches_the_scalar_one() {
        if !available() {
            eprintln!("AVX512-BF16 absent on this CPU: the hardware rounding was not compared");
            return;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(10);
        let mut values: Vec<f32> = (0..4096)
            .map(|_| f32::from_bits(rng.random::<u32>()))
            .collect();
        values.extend([
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            f32::MIN_POSITIVE / 3.0,
            1.0 + 2f32.powi(-8),
        ]);
        // v·1 through the packing of a and of b: each is rounded by the hardware
        let one = [1.0f32];
        for &v in &values {
            let x = [v];
            for (a, b) in [(&x, &one), (&one, &x)] {
                let mut out = [0.0f32];
                product(
                    MatMut::from_row_major_slice_mut(&mut out, 1, 1),
                    Accum::Replace,
                    MatRef::from_row_major_slice(a, 1, 1),
                    MatRef::from_row_major_slice(b, 1, 1),
                    1.0,
                );
                let want = round(v);
                // the f32 accumulator starts at +0, so -0 comes out as +0
                let same = out[0] == want || (out[0].is_nan() && want.is_nan());
                assert!(same, "{v:e}: hardware {:e}, scalar {want:e}", out[0]);
            }
        }
    }
}
