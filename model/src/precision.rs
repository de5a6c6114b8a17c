//! Which arithmetic the DT's matrix products use: `--precision f32|bf16|auto` and the kernel it
//! resolves to on this CPU.
//!
//! `bf16` is mixed precision as PyTorch's CPU autocast does it: the operands of every linear layer
//! and attention product (forward and backward) are rounded to bfloat16 (round to nearest even)
//! and multiplied with f32 accumulation; LayerNorm, softmax, the loss, gradient norm, clipping,
//! AdamW and the master weights stay f32. One difference from autocast: a product's result stays
//! f32 (what a bf16 kernel's f32 accumulators hold) instead of being rounded to bf16 for storage.
//!
//! Kernels: [`Kernel::F32`] is faer's f32 GEMM. [`Kernel::Bf16Portable`] is the exact reference of
//! any bf16 kernel and runs on every CPU: it rounds the operands and calls the same faer f32 GEMM,
//! so its results equal a hardware bf16 kernel's up to f32 summation order; it is slower than f32
//! (it copies operands). [`Kernel::Avx512Bf16`] is the hardware kernel (`vdpbf16ps`) where the CPU
//! has AVX512-BF16; on an AMD EPYC Zen 5 it multiplies the DT's linear-layer shapes 1.6–1.9× as
//! fast as faer's f32 (docs/performance.md). An AMX (`tdpbf16ps`) kernel is not written: no
//! machine this was developed on had AMX.

use serde::{Deserialize, Serialize};

/// The precision asked for on the command line and recorded in `config.toml` and checkpoints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// f32 everywhere: the exact reference, bit-identical across releases.
    #[default]
    F32,
    /// bf16 operands with f32 accumulation in the linear and attention products.
    Bf16,
    /// f32 for now on every CPU (see [`Precision::resolve`]).
    Auto,
}

/// The GEMM implementation a [`Precision`] resolves to on one CPU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kernel {
    /// faer's f32 GEMM.
    #[default]
    F32,
    /// bf16-rounded operands through faer's f32 GEMM: the portable bf16 reference.
    Bf16Portable,
    /// `vdpbf16ps` on AVX512-BF16 CPUs (AMD Zen 4/5, Intel Cooper Lake and later).
    Avx512Bf16,
}

impl Precision {
    /// Its name as written in `config.toml` and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "f32",
            Self::Bf16 => "bf16",
            Self::Auto => "auto",
        }
    }

    /// The kernel this precision runs on this CPU. `bf16` always runs: on the AVX512-BF16
    /// kernel where the CPU has it, on the portable kernel elsewhere. `auto` stays f32 even where
    /// the hardware kernel is faster: the `standard` preset asks for `auto`, and its studies are
    /// resumed on whatever machine a session gets, so resolving `auto` per machine would train
    /// one study's runs on different kernels. It may pick bf16 once a study pins the kernel its
    /// first run resolved.
    pub fn resolve(self) -> Kernel {
        match self {
            Self::F32 | Self::Auto => Kernel::F32,
            Self::Bf16 if crate::avx512_bf16::available() => Kernel::Avx512Bf16,
            Self::Bf16 => Kernel::Bf16Portable,
        }
    }
}

impl Kernel {
    /// Name in benchmark rows, reports and logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "faer-f32",
            Self::Bf16Portable => "bf16-portable",
            Self::Avx512Bf16 => "avx512bf16",
        }
    }

    /// The arithmetic of its operands (`f32` or `bf16`).
    pub fn precision(self) -> Precision {
        match self {
            Self::F32 => Precision::F32,
            Self::Bf16Portable | Self::Avx512Bf16 => Precision::Bf16,
        }
    }

    /// Whether operands are rounded to bf16 before the product.
    pub fn rounds(self) -> bool {
        self.precision() == Precision::Bf16
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_and_auto_stay_f32_and_bf16_runs_on_the_hardware_kernel_where_there_is_one() {
        let hardware = crate::avx512_bf16::available();
        eprintln!("AVX512-BF16 kernel available: {hardware}");
        assert_eq!(Precision::F32.resolve(), Kernel::F32);
        assert_eq!(Precision::Auto.resolve(), Kernel::F32);
        let bf16 = if hardware {
            Kernel::Avx512Bf16
        } else {
            Kernel::Bf16Portable
        };
        assert_eq!(Precision::Bf16.resolve(), bf16);
        assert_eq!(Kernel::Bf16Portable.precision(), Precision::Bf16);
        assert_eq!(Kernel::Avx512Bf16.precision(), Precision::Bf16);
        assert!(!Kernel::F32.rounds() && Kernel::Avx512Bf16.rounds());
    }

    #[test]
    fn names_round_trip_through_toml() {
        #[derive(Serialize, Deserialize)]
        struct W {
            p: Precision,
        }
        for p in [Precision::F32, Precision::Bf16, Precision::Auto] {
            let s = toml::to_string(&W { p }).unwrap();
            assert_eq!(s.trim(), format!("p = \"{}\"", p.name()));
            assert_eq!(toml::from_str::<W>(&s).unwrap().p, p);
        }
    }
}
