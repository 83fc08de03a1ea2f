//! The six-rod fast solve on AVX2 lanes against the scalar solve, bit for
//! bit (here, not in `kinematics`, which knows nothing of the lanes).

use rand::{RngExt, SeedableRng};

use crate::kinematics::CHAINS;
use crate::kinematics::real::Real;
use crate::kinematics::six_rod::{self, Solved, fast};
use crate::mc::simd::{self, Isa, LANES, SixRodLanes, TestIsa};

/// Four trials' pairs, each field's lanes side by side.
struct Four([[fast::Pair; CHAINS]; LANES]);

impl SixRodLanes for Four {
    fn pairs<T: Real>(&self, lane: usize) -> [fast::PairOf<T>; CHAINS] {
        let pair = |i: usize| {
            let at = |f: &dyn Fn(&fast::Pair) -> f64| T::load(&self.0.map(|p| f(&p[i]))[lane..]);
            fast::PairOf {
                carriage: [0, 1, 2].map(|k| at(&|p| p.carriage[k])),
                carriage_half: [0, 1, 2].map(|k| at(&|p| p.carriage_half[k])),
                joint: [0, 1].map(|k| at(&|p| p.joint[k])),
                joint_half: [0, 1].map(|k| at(&|p| p.joint_half[k])),
                length: at(&|p| p.length),
                mismatch: at(&|p| p.mismatch),
            }
        };
        [pair(0), pair(1), pair(2)]
    }
}

/// The bits of a solve's P, R and ratios.
fn bits(s: &Solved) -> Vec<u64> {
    let (p, r, q) = (s.pose.p_mm, s.pose.r, s.ratios);
    let ratios = [q.roll, q.pitch, q.twist, q.tilt, q.one_minus_nz];
    let all = p.iter().chain(r.iter().flatten()).chain(&ratios);
    all.map(|x| x.to_bits()).collect()
}

#[test]
fn the_fast_solve_on_avx2_lanes_is_the_scalar_solve_bit_for_bit() {
    let test =
        "mc::simd::six_rod_tests::the_fast_solve_on_avx2_lanes_is_the_scalar_solve_bit_for_bit";
    let Some([_, TestIsa::Avx2(avx2)]) = simd::avx2_against_baseline(test) else {
        return;
    };
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(43);
    let (mut accepted, mut refused, mut mixed) = (0, 0, 0);
    for group in 0..4000 {
        // mostly mixed kinds in one vector; every fifth group one kind
        let kinds: [usize; LANES] = if group % 5 == 0 {
            [group / 5 % 6; LANES]
        } else {
            std::array::from_fn(|_| rng.random_range(0..6))
        };
        let pairs = kinds.map(|k| six_rod::tests::lanes_trial(&mut rng, k));
        let lanes = avx2.six_rod_fast(&Four(pairs));
        let scalar = simd::Portable.six_rod_fast(&Four(pairs));
        for l in 0..LANES {
            let (lane, one) = (lanes[l], scalar[l]);
            let what = format!("group {group} lane {l} (kind {})", kinds[l]);
            assert_eq!(lane.ok, one.ok, "{what}");
            // the scalar path is the fast solve of the trial alone
            assert_eq!(one.ok, fast::solve(&pairs[l]).1, "{what}");
            assert_eq!(bits(&one), bits(&Solved::of(&pairs[l])), "{what}");
            // P, R and the ratios, NaN or not, accepted or not
            assert_eq!(bits(&lane), bits(&one), "{what}");
        }
        let ok = scalar.iter().filter(|s| s.ok).count();
        accepted += ok;
        refused += LANES - ok;
        mixed += usize::from(ok > 0 && ok < LANES);
    }
    // the cases happened: accepted and refused lanes, and both in one vector
    assert!(
        accepted > 4000 && refused > 2000 && mixed > 1000,
        "{accepted} {refused} {mixed}"
    );
}
