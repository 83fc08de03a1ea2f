//! The one SIMD dispatch of the Monte Carlo code.
//!
//! [`dispatch`] looks at the CPU once per [`Kernel`] (a block of trials, a
//! piece of the pilot) and runs it with an [`Isa`] value: the baseline's or
//! AVX2's. The kernel's own loops are compiled for that instruction set,
//! and through the value it calls the trial evaluation and the chunk
//! statistics compiled for it too. There is no FMA, so every path rounds
//! alike and gives the same bits.
//!
//! The six-rod fast solve runs four trials at a time through
//! [`Isa::six_rod_fast`]: on the baseline one after the other, on AVX2 in
//! the four lanes of a vector (`f64x4`), the same bits.
//!
//! The trial evaluation stays a function of its own per instruction set:
//! inlined into the block's loop it took 18 % more instructions (callgrind,
//! `run thesis`). A value of [`Avx2`] exists only where the CPU has AVX2,
//! which is what makes its paths safe to call.

#[cfg(target_arch = "x86_64")]
mod f64x4;
#[cfg(test)]
mod six_rod_tests;

use crate::kinematics::CHAINS;
use crate::kinematics::real::Real;
use crate::kinematics::six_rod::{Solved, fast};
use crate::mc::kernel::{Aim, Scratch, Trials};
use crate::mc::plan::Plan;
use crate::mc::stats::{Moments, chunk_pass_portable};

/// Trials per call of [`Isa::six_rod_fast`].
pub(crate) const LANES: usize = 4;

/// [`LANES`] trials of the six-rod fast solve: their pairs on any
/// [`Real`], lane by lane from trial `lane` of the group (the baseline
/// asks for each trial on f64, AVX2 for all four from lane 0).
pub(crate) trait SixRodLanes {
    fn pairs<T: Real>(&self, lane: usize) -> [fast::PairOf<T>; CHAINS];
}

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

    /// [`Solved::of`] the [`LANES`] trials of `group` (`[l]` is lane l's
    /// pose, its ratios and acceptance), bit for bit.
    fn six_rod_fast<G: SixRodLanes>(self, group: &G) -> [Solved; LANES];

    /// `trials`' evaluation of a chunk ([`Trials::evaluate`]) compiled for
    /// this instruction set.
    fn evaluate<T: Trials, A: Aim>(
        self,
        trials: &T,
        plan: &Plan,
        config: usize,
        aim: &A,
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
    fn six_rod_fast<G: SixRodLanes>(self, group: &G) -> [Solved; LANES] {
        [
            Solved::of(&group.pairs(0)),
            Solved::of(&group.pairs(1)),
            Solved::of(&group.pairs(2)),
            Solved::of(&group.pairs(3)),
        ]
    }

    #[inline(always)]
    fn evaluate<T: Trials, A: Aim>(
        self,
        trials: &T,
        plan: &Plan,
        config: usize,
        aim: &A,
        scratch: &mut Scratch,
        n: usize,
    ) -> usize {
        evaluate_portable(trials, plan, config, aim, scratch, n)
    }
}

#[inline(never)]
fn evaluate_portable<T: Trials, A: Aim>(
    trials: &T,
    plan: &Plan,
    config: usize,
    aim: &A,
    scratch: &mut Scratch,
    n: usize,
) -> usize {
    trials.evaluate(Portable, plan, config, aim, scratch, n)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
fn evaluate_avx2<T: Trials, A: Aim>(
    isa: Avx2,
    trials: &T,
    plan: &Plan,
    config: usize,
    aim: &A,
    scratch: &mut Scratch,
    n: usize,
) -> usize {
    trials.evaluate(isa, plan, config, aim, scratch, n)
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
    fn six_rod_fast<G: SixRodLanes>(self, group: &G) -> [Solved; LANES] {
        // SAFETY: an `Avx2` exists only if the CPU has AVX2.
        unsafe { f64x4::solve_six_rod(group) }
    }

    #[inline(always)]
    fn evaluate<T: Trials, A: Aim>(
        self,
        trials: &T,
        plan: &Plan,
        config: usize,
        aim: &A,
        scratch: &mut Scratch,
        n: usize,
    ) -> usize {
        // SAFETY: an `Avx2` exists only if the CPU has AVX2.
        unsafe { evaluate_avx2(self, trials, plan, config, aim, scratch, n) }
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
