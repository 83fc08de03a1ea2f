//! The one SIMD dispatch of the Monte Carlo code.
//!
//! [`dispatch`] looks at the CPU once per [`Kernel`] (a block of trials, a
//! piece of the pilot) and runs it with an [`Isa`] value: the baseline's or
//! AVX2's. The kernel's own loops are compiled for that instruction set,
//! and through the value it calls the trial evaluation and the chunk
//! statistics compiled for it too. There is no FMA, so every path rounds
//! alike and gives the same bits.
//!
//! The trial evaluation stays a function of its own per instruction set:
//! inlined into the block's loop it took 18 % more instructions (callgrind,
//! `run thesis`). A value of [`Avx2`] exists only where the CPU has AVX2,
//! which is what makes its paths safe to call.

use crate::mc::kernel::{self, Nominal, Scratch};
use crate::mc::plan::Plan;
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

    /// [`kernel::evaluate`] compiled for this instruction set.
    fn evaluate(
        self,
        plan: &Plan,
        config: usize,
        nominal: &Nominal,
        scratch: &mut Scratch,
        n: usize,
    ) -> usize;
}

/// The build's baseline instruction set.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Portable;

impl Isa for Portable {
    #[inline(always)]
    fn chunk_pass(self, xs: &[f64], lo: f64, inv_width: f64, slots: &mut [i32]) -> Moments {
        chunk_pass_portable(xs, lo, inv_width, slots)
    }

    #[inline(always)]
    fn evaluate(
        self,
        plan: &Plan,
        config: usize,
        nominal: &Nominal,
        scratch: &mut Scratch,
        n: usize,
    ) -> usize {
        evaluate_portable(plan, config, nominal, scratch, n)
    }
}

#[inline(never)]
fn evaluate_portable(
    plan: &Plan,
    config: usize,
    nominal: &Nominal,
    scratch: &mut Scratch,
    n: usize,
) -> usize {
    kernel::evaluate(plan, config, nominal, scratch, n)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
fn evaluate_avx2(
    plan: &Plan,
    config: usize,
    nominal: &Nominal,
    scratch: &mut Scratch,
    n: usize,
) -> usize {
    kernel::evaluate(plan, config, nominal, scratch, n)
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

    #[inline(always)]
    fn evaluate(
        self,
        plan: &Plan,
        config: usize,
        nominal: &Nominal,
        scratch: &mut Scratch,
        n: usize,
    ) -> usize {
        // SAFETY: an `Avx2` exists only if the CPU has AVX2.
        unsafe { evaluate_avx2(plan, config, nominal, scratch, n) }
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

/// An instruction set a test runs a kernel on (the tests compare AVX2 with
/// the baseline, bit for bit).
#[cfg(test)]
#[derive(Clone, Copy, Debug)]
pub(crate) enum TestIsa {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx2(Avx2),
}

#[cfg(test)]
impl TestIsa {
    pub(crate) fn run<K: Kernel>(self, kernel: K) -> K::Output {
        match self {
            TestIsa::Baseline => kernel.run(Portable),
            // SAFETY: an `Avx2` proves the CPU has AVX2.
            #[cfg(target_arch = "x86_64")]
            TestIsa::Avx2(avx2) => unsafe { run_avx2(kernel, avx2) },
        }
    }
}

/// The baseline and AVX2, for `test` to compare. `None` where this CPU has
/// no AVX2, after saying on standard error (written past the test
/// harness's capture, so that it shows) that `test` is skipped: the
/// baseline against itself would prove nothing. With
/// `DELTATOL_REQUIRE_AVX2` set, no AVX2 fails the test instead.
#[cfg(test)]
pub(crate) fn avx2_against_baseline(test: &str) -> Option<[TestIsa; 2]> {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx2) = Avx2::detect() {
        return Some([TestIsa::Baseline, TestIsa::Avx2(avx2)]);
    }
    assert!(
        std::env::var_os("DELTATOL_REQUIRE_AVX2").is_none(),
        "{test}: this CPU has no AVX2 (DELTATOL_REQUIRE_AVX2 is set)"
    );
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "test {test} ... SKIPPED: this CPU has no AVX2, and the baseline against itself proves nothing"
    );
    None
}
