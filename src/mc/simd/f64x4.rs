//! Four f64 in an AVX register: a [`Real`] whose lanes are four trials.
//!
//! Every operation is the lane's IEEE one (`vaddpd`, `vmulpd`, `vdivpd`,
//! `vsqrtpd`: correctly rounded, no FMA), a sign-bit mask for `abs`,
//! `copysign` and negation (as the compiler does it for f64), ordered
//! comparisons (unordered for ≠, as `!=` on f64), and `vmaxpd(x, 0)` for
//! [`Real::max_zero`] (0 where x is NaN, as `f64::max(x, 0.0)`). So each
//! lane gives the bits of the same code on f64.
//!
//! The type is private to `mc::simd`, and every value of it is made and
//! used inside [`super::Avx2`]'s methods, which exist only where the CPU
//! has AVX2: that is what makes the intrinsics below safe to call. They
//! are inlined into those methods (`#[target_feature(enable = "avx2")]`),
//! so no `__m256d` crosses a call.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use super::{LANES, SixRodLanes};
use crate::kinematics::real::Real;
use crate::kinematics::six_rod::{Pose, RatiosOf, Solved, fast};

/// Four lanes of f64.
#[derive(Clone, Copy)]
pub(super) struct F64x4(__m256d);

/// A per-lane mask: all ones or all zeros in each lane.
#[derive(Clone, Copy)]
pub(super) struct Mask4(__m256d);

impl F64x4 {
    /// The lanes, lowest first.
    #[inline(always)]
    pub(super) fn lanes(self) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: the module's invariant; a store of four f64 into four.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }
}

impl Mask4 {
    /// Whether each lane holds, lowest first.
    #[inline(always)]
    pub(super) fn lanes(self) -> [bool; 4] {
        // SAFETY: the module's invariant.
        let bits = unsafe { _mm256_movemask_pd(self.0) };
        [bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, bits & 8 != 0]
    }
}

/// The sign bit in every lane.
#[inline(always)]
fn sign_bits() -> __m256d {
    // SAFETY: the module's invariant.
    unsafe { _mm256_set1_pd(-0.0) }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $intrinsic:ident, $type:ident) => {
        impl $trait for $type {
            type Output = $type;
            #[inline(always)]
            fn $method(self, other: $type) -> $type {
                // SAFETY: the module's invariant.
                $type(unsafe { $intrinsic(self.0, other.0) })
            }
        }
    };
}

binary!(Add, add, _mm256_add_pd, F64x4);
binary!(Sub, sub, _mm256_sub_pd, F64x4);
binary!(Mul, mul, _mm256_mul_pd, F64x4);
binary!(Div, div, _mm256_div_pd, F64x4);
binary!(BitAnd, bitand, _mm256_and_pd, Mask4);
binary!(BitOr, bitor, _mm256_or_pd, Mask4);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        // SAFETY: the module's invariant.
        F64x4(unsafe { _mm256_xor_pd(self.0, sign_bits()) })
    }
}

impl Not for Mask4 {
    type Output = Mask4;
    #[inline(always)]
    fn not(self) -> Mask4 {
        // SAFETY: the module's invariant.
        Mask4(unsafe { _mm256_xor_pd(self.0, F64x4::all_lanes().0) })
    }
}

impl F64x4 {
    /// The comparison `P` of each lane.
    #[inline(always)]
    fn compare<const P: i32>(self, other: F64x4) -> Mask4 {
        // SAFETY: the module's invariant.
        Mask4(unsafe { _mm256_cmp_pd::<P>(self.0, other.0) })
    }
}

impl Real for F64x4 {
    type Mask = Mask4;

    #[inline(always)]
    fn splat(x: f64) -> F64x4 {
        // SAFETY: the module's invariant.
        F64x4(unsafe { _mm256_set1_pd(x) })
    }
    #[inline(always)]
    fn load(x: &[f64]) -> F64x4 {
        let x = &x[..4];
        // SAFETY: the module's invariant; an unaligned load of the four f64
        // of `x` (the slicing checked that there are four).
        F64x4(unsafe { _mm256_loadu_pd(x.as_ptr()) })
    }
    #[inline(always)]
    fn sqrt(self) -> F64x4 {
        // SAFETY: the module's invariant.
        F64x4(unsafe { _mm256_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> F64x4 {
        // SAFETY: the module's invariant.
        F64x4(unsafe { _mm256_andnot_pd(sign_bits(), self.0) })
    }
    #[inline(always)]
    fn copysign(self, sign: F64x4) -> F64x4 {
        // SAFETY: the module's invariant.
        F64x4(unsafe {
            _mm256_or_pd(
                _mm256_andnot_pd(sign_bits(), self.0),
                _mm256_and_pd(sign_bits(), sign.0),
            )
        })
    }
    #[inline(always)]
    fn max_zero(self) -> F64x4 {
        // SAFETY: the module's invariant. vmaxpd returns its second
        // operand (0) where either is NaN.
        F64x4(unsafe { _mm256_max_pd(self.0, _mm256_setzero_pd()) })
    }
    #[inline(always)]
    fn le(self, other: F64x4) -> Mask4 {
        self.compare::<_CMP_LE_OQ>(other)
    }
    #[inline(always)]
    fn gt(self, other: F64x4) -> Mask4 {
        self.compare::<_CMP_GT_OQ>(other)
    }
    #[inline(always)]
    fn ge(self, other: F64x4) -> Mask4 {
        self.compare::<_CMP_GE_OQ>(other)
    }
    #[inline(always)]
    fn ne(self, other: F64x4) -> Mask4 {
        self.compare::<_CMP_NEQ_UQ>(other)
    }
    #[inline(always)]
    fn is_finite(self) -> Mask4 {
        self.abs().le(F64x4::splat(f64::MAX))
    }
    #[inline(always)]
    fn select(m: Mask4, a: F64x4, b: F64x4) -> F64x4 {
        // SAFETY: the module's invariant. blendv takes its second operand
        // where the mask's sign bit is set.
        F64x4(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
    }
    #[inline(always)]
    fn select_mask(m: Mask4, a: Mask4, b: Mask4) -> Mask4 {
        // SAFETY: as `select`.
        Mask4(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
    }
    #[inline(always)]
    fn any(m: Mask4) -> bool {
        // SAFETY: the module's invariant.
        unsafe { _mm256_movemask_pd(m.0) != 0 }
    }
    #[inline(always)]
    fn all_lanes() -> Mask4 {
        // SAFETY: the module's invariant.
        Mask4(unsafe { _mm256_castsi256_pd(_mm256_set1_epi64x(-1)) })
    }
}

/// [`Solved::of`] the four trials of `group`, one per lane: trial l's
/// pose, ratios and acceptance are `[l]` of the result, bit for bit
/// [`Solved::of`]'s.
#[target_feature(enable = "avx2")]
pub(super) fn solve_six_rod<G: SixRodLanes>(group: &G) -> [Solved; LANES] {
    let (p, r, ok) = fast::solve_of(&group.pairs::<F64x4>(0));
    let q = RatiosOf::of(&r);
    // each entry's lanes, stored (no closures: they would be functions of
    // their own, compiled without AVX)
    let p = [p[0].lanes(), p[1].lanes(), p[2].lanes()];
    let mut rows = [[[0.0; LANES]; 3]; 3];
    for i in 0..3 {
        rows[i] = [r[i][0].lanes(), r[i][1].lanes(), r[i][2].lanes()];
    }
    let q = [
        q.roll.lanes(),
        q.pitch.lanes(),
        q.twist.lanes(),
        q.tilt.lanes(),
        q.one_minus_nz.lanes(),
    ];
    let ok = ok.lanes();
    let mut out = [Solved {
        pose: Pose {
            p_mm: [0.0; 3],
            r: [[0.0; 3]; 3],
        },
        ratios: RatiosOf::default(),
        ok: false,
    }; LANES];
    for (l, o) in out.iter_mut().enumerate() {
        let entry = |i: usize, j: usize| rows[i][j][l];
        *o = Solved {
            pose: Pose {
                p_mm: [p[0][l], p[1][l], p[2][l]],
                r: [
                    [entry(0, 0), entry(0, 1), entry(0, 2)],
                    [entry(1, 0), entry(1, 1), entry(1, 2)],
                    [entry(2, 0), entry(2, 1), entry(2, 2)],
                ],
            },
            ratios: RatiosOf {
                roll: q[0][l],
                pitch: q[1][l],
                twist: q[2][l],
                tilt: q[3][l],
                one_minus_nz: q[4][l],
            },
            ok: ok[l],
        };
    }
    out
}
