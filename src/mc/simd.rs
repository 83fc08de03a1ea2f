//! The one SIMD dispatch of the Monte Carlo code.
//!
//! A [`Kernel`] (a block of trials, a piece of the pilot) is compiled twice:
//! for the build's baseline and for AVX2, picked at run time once per call
//! by [`dispatch`]. Everything it runs is `#[inline(always)]`, so the whole
//! trial loop is compiled for the instruction set it runs on. There is no
//! FMA, so both compilations round alike and give the same bits.
//!
//! The instruction set is also a value, an [`Isa`], for the few places that
//! are written in intrinsics: a value of [`Avx2`] exists only where the CPU
//! has AVX2, which is what makes them safe to call.

use crate::mc::stats::{Moments, chunk_pass_portable};

/// Work compiled for each instruction set.
pub(crate) trait Kernel {
    type Output;
    /// Runs the work; implementations are `#[inline(always)]`.
    fn run<I: Isa>(self, isa: I) -> Self::Output;
}

/// An instruction set: what the intrinsics paths need to know.
pub(crate) trait Isa: Copy {
    /// Moments of `xs` and the histogram slot of each (see
    /// [`crate::mc::stats::chunk_pass_portable`]: the same bits on every path).
    fn chunk_pass(self, xs: &[f64], lo: f64, inv_width: f64, slots: &mut [i32]) -> Moments;
}

/// The build's baseline instruction set.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Portable;

impl Isa for Portable {
    #[inline(always)]
    fn chunk_pass(self, xs: &[f64], lo: f64, inv_width: f64, slots: &mut [i32]) -> Moments {
        chunk_pass_portable(xs, lo, inv_width, slots)
    }
}

/// Proof that the CPU has AVX2: made only by [`Avx2::detect`].
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx2(());

#[cfg(target_arch = "x86_64")]
impl Avx2 {
    pub fn detect() -> Option<Avx2> {
        std::arch::is_x86_feature_detected!("avx2").then_some(Avx2(()))
    }
}

#[cfg(target_arch = "x86_64")]
impl Isa for Avx2 {
    #[inline(always)]
    fn chunk_pass(self, xs: &[f64], lo: f64, inv_width: f64, slots: &mut [i32]) -> Moments {
        // SAFETY: an `Avx2` exists only if the CPU has AVX2.
        unsafe { crate::mc::stats::chunk_pass_avx2(xs, lo, inv_width, slots) }
    }
}

/// Runs `kernel` compiled for the best instruction set of this CPU.
pub(crate) fn dispatch<K: Kernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx2) = Avx2::detect() {
        // SAFETY: `avx2` proves the CPU has AVX2.
        return unsafe { run_avx2(kernel, avx2) };
    }
    kernel.run(Portable)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2<K: Kernel>(kernel: K, isa: Avx2) -> K::Output {
    kernel.run(isa)
}
