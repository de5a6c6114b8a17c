//! The floating-point type the layers are generic over.
//!
//! Training runs in `f32`; the finite-difference gradient checks run the very same layer code in
//! `f64`, so their tolerance can be tight (1e-6 relative) instead of the ~1e-2 an `f32` central
//! difference would need.

use std::fmt::Debug;
use std::iter::Sum;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// Real scalar usable by every layer: faer-compatible and closed under the few maths functions the
/// model needs. Implemented for `f32` (training) and `f64` (gradient checks).
pub trait Scalar:
    faer::traits::ComplexField
    + Copy
    + Send
    + Sync
    + Default
    + Debug
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Sum
    + 'static
{
    /// Additive identity.
    const ZERO: Self;
    /// Multiplicative identity.
    const ONE: Self;
    /// Lossy conversion from `f64` (used for constants and initialisation).
    fn from_f64(v: f64) -> Self;
    /// Widening conversion to `f64` (used for reductions that are reported, e.g. the loss).
    fn to_f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Natural exponential.
    fn exp(self) -> Self;
    /// Natural logarithm (SAC's tanh-Gaussian log-probability).
    fn ln(self) -> Self;
    /// Hyperbolic tangent (the action head's squashing, kzl `action_tanh=True`).
    fn tanh(self) -> Self;
    /// Larger of two values.
    fn max(self, other: Self) -> Self;
    /// Whether the value is neither infinite nor NaN.
    fn is_finite(self) -> bool;
    /// The nearest bfloat16 value (round to nearest even, NaN stays NaN), widened back: a bf16
    /// product's operand ([`crate::Precision::Bf16`]). `half` does the rounding; from `f64` it
    /// goes through `f32` first (a double rounding only the f64 test builds can see).
    fn round_bf16(self) -> Self;
}

macro_rules! impl_scalar {
    ($t:ty, $round:expr) => {
        impl Scalar for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            #[inline(always)]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline(always)]
            fn exp(self) -> Self {
                <$t>::exp(self)
            }
            #[inline(always)]
            fn ln(self) -> Self {
                <$t>::ln(self)
            }
            #[inline(always)]
            fn tanh(self) -> Self {
                <$t>::tanh(self)
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                <$t>::max(self, other)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline(always)]
            fn round_bf16(self) -> Self {
                $round(self)
            }
        }
    };
}

impl_scalar!(f32, |v| half::bf16::from_f32(v).to_f32());
impl_scalar!(f64, |v| half::bf16::from_f64(v).to_f64());

#[cfg(test)]
mod tests {
    use super::Scalar;

    #[test]
    fn bf16_rounding_is_to_nearest_even() {
        // 1 + 2⁻⁸ lies halfway between bf16 neighbours 1 and 1 + 2⁻⁷: ties go to the even one (1)
        assert_eq!((1.0f32 + 2f32.powi(-8)).round_bf16(), 1.0);
        // 1 + 3·2⁻⁸ is halfway between 1 + 2⁻⁷ (odd) and 1 + 2⁻⁶ (even)
        assert_eq!(
            (1.0f32 + 3.0 * 2f32.powi(-8)).round_bf16(),
            1.0 + 2f32.powi(-6)
        );
        // just above a tie rounds up, truncation would not
        assert_eq!(
            (1.0f32 + 2f32.powi(-8) + 2f32.powi(-20)).round_bf16(),
            1.0 + 2f32.powi(-7)
        );
        assert_eq!((-3.0f64).round_bf16(), -3.0);
        assert!(f32::NAN.round_bf16().is_nan());
        assert_eq!(f32::INFINITY.round_bf16(), f32::INFINITY);
    }
}
