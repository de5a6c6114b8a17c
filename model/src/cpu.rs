//! The CPU's matrix-arithmetic features, read at run time, so that every benchmark row says what
//! kind of machine produced it: the same step runs 2× apart on machines of one kind (AVX2 only,
//! AVX-512, AMX), and bf16 kernels can only run where the CPU has them.
//!
//! AVX2, FMA, AVX-512F and AVX512-BF16 come from `is_x86_feature_detected!` (which also checks
//! that the OS saves the registers). AMX has no stable detection macro, so its bits are read from
//! CPUID leaf 7, sub-leaf 0, EDX: bit 22 AMX-BF16, bit 24 AMX-TILE (Intel 64 and IA-32
//! Architectures Software Developer's Manual, vol. 2A, CPUID). Using AMX also needs the OS to
//! grant the tile state per process; that is the kernel's business, not detection's.

use serde::Serialize;

/// What the CPU offers for dense f32 and bf16 products.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct CpuFeatures {
    /// 256-bit integer and float vectors.
    pub avx2: bool,
    /// Fused multiply-add.
    pub fma: bool,
    /// 512-bit vectors.
    pub avx512f: bool,
    /// `vdpbf16ps`: bf16 dot products into f32 (Cooper Lake, Sapphire Rapids, AMD Zen 4/5).
    pub avx512_bf16: bool,
    /// AMX tiles (CPUID only).
    pub amx_tile: bool,
    /// `tdpbf16ps`: bf16 tile products into f32 (CPUID only).
    pub amx_bf16: bool,
}

impl CpuFeatures {
    /// The features of the CPU this runs on (all false off x86-64).
    pub fn detect() -> Self {
        detect()
    }

    /// The features present, as a space-separated list (`"avx2 fma"`), `"none"` if none.
    pub fn names(&self) -> String {
        let all = [
            ("avx2", self.avx2),
            ("fma", self.fma),
            ("avx512f", self.avx512f),
            ("avx512_bf16", self.avx512_bf16),
            ("amx_tile", self.amx_tile),
            ("amx_bf16", self.amx_bf16),
        ];
        let on: Vec<&str> = all.iter().filter(|f| f.1).map(|f| f.0).collect();
        if on.is_empty() {
            "none".into()
        } else {
            on.join(" ")
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn detect() -> CpuFeatures {
    use std::arch::x86_64::{__cpuid, __cpuid_count};
    // leaf 7 is read only if the maximum leaf (leaf 0's EAX) reaches it
    let edx7 = if __cpuid(0).eax >= 7 {
        __cpuid_count(7, 0).edx
    } else {
        0
    };
    CpuFeatures {
        avx2: std::arch::is_x86_feature_detected!("avx2"),
        fma: std::arch::is_x86_feature_detected!("fma"),
        avx512f: std::arch::is_x86_feature_detected!("avx512f"),
        avx512_bf16: std::arch::is_x86_feature_detected!("avx512bf16"),
        amx_tile: edx7 & (1 << 24) != 0,
        amx_bf16: edx7 & (1 << 22) != 0,
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn detect() -> CpuFeatures {
    CpuFeatures::default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_agrees_with_the_standard_library_and_names_what_it_found() {
        let f = CpuFeatures::detect();
        #[cfg(target_arch = "x86_64")]
        assert_eq!(f.avx2, std::arch::is_x86_feature_detected!("avx2"));
        // AMX-BF16 is defined only on top of AMX-TILE
        assert!(!f.amx_bf16 || f.amx_tile, "{f:?}");
        let names = f.names();
        assert_eq!(names == "none", f == CpuFeatures::default(), "{names}");
        eprintln!("this CPU: {names}");
        let only = CpuFeatures {
            avx2: true,
            amx_bf16: true,
            ..CpuFeatures::default()
        };
        assert_eq!(only.names(), "avx2 amx_bf16");
    }
}
