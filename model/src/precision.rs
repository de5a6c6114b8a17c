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
//! so its results equal a hardware bf16 kernel's up to f32 summation order. It is slower than
//! f32 (it copies operands); AMX (`tdpbf16ps`) and AVX512-BF16 (`vdpbf16ps`) kernels, the ones that
//! would be faster, are not written yet, so `auto` resolves to f32 everywhere for now.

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
    /// bf16 where this CPU has a bf16 kernel faster than f32 (none exists yet), f32 otherwise.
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

    /// The kernel this precision runs on this CPU. `bf16` always runs (on the portable kernel
    /// where no hardware kernel exists); `auto` picks a bf16 kernel only where one is faster than
    /// f32, and since no hardware bf16 kernel exists yet that is nowhere: f32 on every CPU. The
    /// CPU's features ([`crate::CpuFeatures`]) will decide once AMX or AVX512-BF16 kernels exist.
    pub fn resolve(self) -> Kernel {
        match self {
            Self::F32 | Self::Auto => Kernel::F32,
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
        }
    }

    /// The arithmetic of its operands (`f32` or `bf16`).
    pub fn precision(self) -> Precision {
        match self {
            Self::F32 => Precision::F32,
            Self::Bf16Portable => Precision::Bf16,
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
    fn f32_and_auto_stay_f32_and_bf16_always_runs() {
        assert_eq!(Precision::F32.resolve(), Kernel::F32);
        assert_eq!(Precision::Auto.resolve(), Kernel::F32);
        assert_eq!(Precision::Bf16.resolve(), Kernel::Bf16Portable);
        assert_eq!(Kernel::Bf16Portable.precision(), Precision::Bf16);
        assert!(!Kernel::F32.rounds());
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
