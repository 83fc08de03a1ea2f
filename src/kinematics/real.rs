//! A number for straight-line kinematics written once: [`f64`] itself, or
//! several f64 side by side in the lanes of a vector register
//! (`mc::simd`'s four-lane AVX2 type). Every operation is the IEEE one of
//! each lane, correctly rounded (no fused multiply-add), so a lane gives
//! the bits of the same code on [`f64`].
//!
//! Branches become masks: a comparison gives a [`Real::Mask`] (a `bool`
//! on [`f64`], one per lane on a vector) and [`Real::select`] picks per
//! lane.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// A number of the kernels' straight-line code (see the module).
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The result of a comparison: per lane.
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;

    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// The lanes from the first elements of `x`, lane 0 first (panics
    /// where `x` is shorter than the lanes).
    fn load(x: &[f64]) -> Self;
    /// The correctly rounded square root.
    fn sqrt(self) -> Self;
    /// |self|.
    fn abs(self) -> Self;
    /// self's magnitude with the sign of `sign`.
    fn copysign(self, sign: Self) -> Self;
    /// max(self, 0), and 0 where self is NaN (as `f64::max(self, 0.0)`;
    /// the sign of a zero result is not specified).
    fn max_zero(self) -> Self;
    /// self ≤ other (false where either is NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// self > other (false where either is NaN).
    fn gt(self, other: Self) -> Self::Mask;
    /// self ≥ other (false where either is NaN).
    fn ge(self, other: Self) -> Self::Mask;
    /// self ≠ other (true where either is NaN).
    fn ne(self, other: Self) -> Self::Mask;
    /// Neither infinite nor NaN.
    fn is_finite(self) -> Self::Mask;
    /// `a` where `m` holds, else `b`, per lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// [`Real::select`] of masks.
    fn select_mask(m: Self::Mask, a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Whether `m` holds in some lane.
    fn any(m: Self::Mask) -> bool;
    /// A mask that holds in every lane.
    fn all_lanes() -> Self::Mask;
}

impl Real for f64 {
    type Mask = bool;

    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn load(x: &[f64]) -> f64 {
        x[0]
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: f64) -> f64 {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn max_zero(self) -> f64 {
        self.max(0.0)
    }
    #[inline(always)]
    fn le(self, other: f64) -> bool {
        self <= other
    }
    #[inline(always)]
    fn gt(self, other: f64) -> bool {
        self > other
    }
    #[inline(always)]
    fn ge(self, other: f64) -> bool {
        self >= other
    }
    #[inline(always)]
    fn ne(self, other: f64) -> bool {
        self != other
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn select(m: bool, a: f64, b: f64) -> f64 {
        if m { a } else { b }
    }
    #[inline(always)]
    fn select_mask(m: bool, a: bool, b: bool) -> bool {
        if m { a } else { b }
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn all_lanes() -> bool {
        true
    }
}

/// 3-vectors of [`Real`]s.
#[inline(always)]
pub fn cross<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// a·b, summed left to right.
#[inline(always)]
pub fn dot<T: Real>(a: [T; 3], b: [T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a − b.
#[inline(always)]
pub fn sub<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
