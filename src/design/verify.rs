//! Brute-force checks of the catalogue (tests only).
//!
//! A regular design of k factors in 2^m runs is a set of k distinct
//! non-zero columns of GF(2)^m (its base-variable masks) of rank m; its
//! words are the subsets of columns that sum (XOR) to zero. Minimum
//! aberration compares word-length patterns (A3, A4, …) lexicographically.
//! Relabelling factors or changing the basis of the run space keeps the
//! pattern, so every design is equivalent to one whose first m columns are
//! the unit vectors: an exhaustive search over the other k − m columns
//! covers all designs.

use super::catalogue::{CATALOGUE, Entry};
use super::term::Term;

fn names(k: usize) -> Vec<String> {
    (0..k).map(|j| format!("f{j}")).collect()
}

fn design_of(entry: &Entry) -> super::FractionalDesign {
    match entry.design(names(entry.factors)) {
        Ok(d) => d,
        Err(e) => panic!("{}-run {}-factor entry: {e}", entry.runs(), entry.factors),
    }
}

/// The columns of an unfolded design.
fn columns(d: &super::FractionalDesign) -> Vec<u32> {
    (0..d.k()).map(|j| d.factor_column(j).0).collect()
}

/// Word-length pattern (A3, A4, …, Ak) of a column set of rank `m`, from
/// the kernel: for each non-basis column, the word it makes with the basis
/// columns that express it.
pub(super) fn wlp(cols: &[u32], m: usize) -> Vec<u64> {
    let k = cols.len();
    // Basis among the columns; `rep[j]` = which basis columns (as factor
    // mask) sum to column j, computed by elimination.
    let mut basis: Vec<(u32, u32)> = Vec::new(); // (reduced vector, factor mask)
    let mut words: Vec<u32> = Vec::new();
    for (j, &c) in cols.iter().enumerate() {
        let mut v = c;
        let mut mask = 1u32 << j;
        for &(b, bm) in &basis {
            if v ^ b < v {
                v ^= b;
                mask ^= bm;
            }
        }
        if v == 0 {
            words.push(mask);
        } else {
            basis.push((v, mask));
            basis.sort_by_key(|b| std::cmp::Reverse(b.0));
        }
    }
    assert_eq!(basis.len(), m, "columns of rank {} ≠ {m}", basis.len());
    let mut counts = vec![0u64; k.max(2) + 1];
    let mut w = 0u32;
    for s in 1u64..1 << words.len() {
        w ^= words[s.trailing_zeros() as usize];
        counts[w.count_ones() as usize] += 1;
    }
    counts.split_off(3)
}

/// (A3, A4) from pairs: a triple sums to zero iff some pair sums to the
/// third column; a 4-word is two pairs with the same sum (3 pairings).
fn a3_a4(cols: &[u32], table: &mut [u32]) -> (u64, u64) {
    table.iter_mut().for_each(|t| *t = 0);
    let mut present = vec![false; table.len()];
    for &c in cols {
        present[c as usize] = true;
    }
    let mut a3 = 0u64;
    for (i, &a) in cols.iter().enumerate() {
        for &b in &cols[i + 1..] {
            let v = (a ^ b) as usize;
            if present[v] {
                a3 += 1;
            }
            table[v] += 1;
        }
    }
    let a4: u64 = table
        .iter()
        .map(|&n| u64::from(n) * u64::from(n.saturating_sub(1)) / 2)
        .sum();
    (a3 / 3, a4 / 3)
}

/// (A3, A4) of a pattern (0 where it is shorter).
fn leading(w: &[u64]) -> (u64, u64) {
    (
        w.first().copied().unwrap_or(0),
        w.get(1).copied().unwrap_or(0),
    )
}

/// Orders two column sets by aberration (smaller is better).
struct Aberration {
    table: Vec<u32>,
    m: usize,
}

impl Aberration {
    fn new(m: usize) -> Self {
        Aberration {
            table: vec![0; 1 << m],
            m,
        }
    }
    /// Whether `cols` has less aberration than the pattern `best`.
    fn better(&mut self, cols: &[u32], best: &[u64]) -> Option<Vec<u64>> {
        if a3_a4(cols, &mut self.table) > leading(best) {
            return None;
        }
        let w = wlp(cols, self.m);
        (w.as_slice() < best).then_some(w)
    }
}

/// Minimum word-length pattern over every design of `k` factors in 2^m
/// runs, by exhaustive search, and how many column sets reach it.
fn exhaustive_minimum(m: usize, k: usize) -> (Vec<u64>, usize) {
    let candidates: Vec<u32> = (1u32..1 << m).filter(|c| c.count_ones() >= 2).collect();
    let units: Vec<u32> = (0..m).map(|i| 1 << i).collect();
    let extra = k - m;
    let mut idx: Vec<usize> = (0..extra).collect();
    let mut cols: Vec<u32> = units.clone();
    cols.extend(idx.iter().map(|&i| candidates[i]));
    let mut best = wlp(&cols, m);
    let mut count = 0usize;
    let mut ab = Aberration::new(m);
    loop {
        for (slot, &i) in cols[m..].iter_mut().zip(&idx) {
            *slot = candidates[i];
        }
        if a3_a4(&cols, &mut ab.table) <= leading(&best) {
            let w = wlp(&cols, m);
            match w.cmp(&best) {
                std::cmp::Ordering::Less => {
                    best = w;
                    count = 1;
                }
                std::cmp::Ordering::Equal => count += 1,
                std::cmp::Ordering::Greater => {}
            }
        }
        // Next combination of `extra` out of the candidates.
        let mut i = extra;
        loop {
            if i == 0 {
                return (best, count);
            }
            i -= 1;
            if idx[i] < candidates.len() - extra + i {
                break;
            }
        }
        idx[i] += 1;
        for j in i + 1..extra {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

/// A design one column away (any column replaced by one not in the design,
/// keeping rank m) with less aberration, if there is one.
fn better_neighbour(cols: &[u32], m: usize) -> Option<(usize, u32, Vec<u64>)> {
    let mut ab = Aberration::new(m);
    let base = wlp(cols, m);
    let mut trial = cols.to_vec();
    for j in 0..cols.len() {
        for c in 1u32..1 << m {
            if cols.contains(&c) {
                continue;
            }
            trial[j] = c;
            if rank(&trial) == m
                && let Some(w) = ab.better(&trial, &base)
            {
                return Some((j, c, w));
            }
        }
        trial[j] = cols[j];
    }
    None
}

fn rank(cols: &[u32]) -> usize {
    let mut basis: Vec<u32> = Vec::new();
    for &c in cols {
        let v = basis.iter().fold(c, |v, &b| v.min(v ^ b));
        if v != 0 {
            basis.push(v);
            basis.sort_unstable_by(|a, b| b.cmp(a));
        }
    }
    basis.len()
}

/// Positions with bit `i` clear, for translating a 128-bit set by XOR.
const HALF_MASKS: [u128; 7] = [
    0x5555_5555_5555_5555_5555_5555_5555_5555,
    0x3333_3333_3333_3333_3333_3333_3333_3333,
    0x0F0F_0F0F_0F0F_0F0F_0F0F_0F0F_0F0F_0F0F,
    0x00FF_00FF_00FF_00FF_00FF_00FF_00FF_00FF,
    0x0000_FFFF_0000_FFFF_0000_FFFF_0000_FFFF,
    0x0000_0000_FFFF_FFFF_0000_0000_FFFF_FFFF,
    0x0000_0000_0000_0000_FFFF_FFFF_FFFF_FFFF,
];

/// {x ⊕ c : x ∈ set} for a set of vectors of GF(2)^7 as a bit set.
fn translate(mut set: u128, c: u32) -> u128 {
    for (i, mask) in HALF_MASKS.iter().enumerate() {
        if c >> i & 1 == 1 {
            let s = 1 << i;
            set = ((set & mask) << s) | ((set >> s) & mask);
        }
    }
    set
}

/// The most factors any design in 2^m runs (m ≤ 7) of resolution ≥ `r`
/// (≥ 4) can have, by exhaustive backtracking: the largest set of non-zero
/// columns of GF(2)^m, containing the unit vectors, in which no r − 1 or
/// fewer sum to zero. `sums[s]` holds every sum of at most s chosen
/// columns; a new column must avoid `sums[r − 2]`.
pub(super) fn max_factors(m: usize, r: usize) -> usize {
    assert!(m <= 7 && r >= 4);
    let depth = r - 2;
    let mut sums = vec![1u128; depth + 1]; // {0}
    let add = |sums: &mut Vec<u128>, c: u32| {
        for s in (1..sums.len()).rev() {
            sums[s] |= translate(sums[s - 1], c);
        }
    };
    for i in 0..m {
        add(&mut sums, 1 << i);
    }
    fn dfs(
        sums: &[u128],
        next: u32,
        limit: u32,
        count: usize,
        best: &mut usize,
        add: &dyn Fn(&mut Vec<u128>, u32),
    ) {
        *best = (*best).max(count);
        let forbidden = sums[sums.len() - 1];
        let allowed: Vec<u32> = (next..limit)
            .filter(|&c| c.count_ones() >= 2 && forbidden >> c & 1 == 0)
            .collect();
        if count + allowed.len() <= *best {
            return;
        }
        for (i, &c) in allowed.iter().enumerate() {
            if count + allowed.len() - i <= *best {
                return;
            }
            let mut s = sums.to_vec();
            add(&mut s, c);
            dfs(&s, c + 1, limit, count + 1, best, add);
        }
    }
    let mut best = m;
    dfs(&sums, 1, 1 << m, m, &mut best, &add);
    best
}

/// Largest k with a design of resolution ≥ r in 2^m runs (the full design
/// counts, having no word): III: every non-zero column, 2^m − 1; IV:
/// 2^(m−1) (Margolin 1969: resolution IV needs at least 2k runs; the
/// foldover of the saturated resolution-III design reaches it); V and up:
/// the exhaustive search [`max_factors`]. Both are cross-checked in
/// `theory_bounds_agree_with_exhaustive_search`.
fn max_factors_known(m: usize, r: usize) -> usize {
    match r {
        0..=3 => (1 << m) - 1,
        4 => 1 << (m - 1),
        _ => max_factors(m, r),
    }
}

/// ±1 matrix, brute force: the columns as bit sets over the runs (bit set
/// = high), the resolution as the size of the smallest set of columns
/// whose product is constant, and A3.. by counting constant products of
/// each size up to `up_to`.
fn brute_force(d: &super::FractionalDesign, up_to: usize) -> (Option<u32>, Vec<u64>) {
    let runs = d.runs();
    assert!(runs <= 128);
    let all: u128 = if runs == 128 {
        u128::MAX
    } else {
        (1u128 << runs) - 1
    };
    let cols: Vec<u128> = (0..d.k())
        .map(|j| {
            (0..runs)
                .filter(|&r| d.level(r, j) == 1)
                .fold(0u128, |s, r| s | 1 << r)
        })
        .collect();
    // Balanced columns, distinct runs.
    for c in &cols {
        assert_eq!(c.count_ones() as usize, runs / 2);
    }
    let mut counts = vec![0u64; up_to.saturating_sub(2)];
    let mut resolution = None;
    for order in 1..=up_to.min(d.k()) {
        for t in super::terms_of_order(d.k(), order) {
            // The product's "high" set: the XOR of the columns' low sets, complemented as needed.
            let x = t.factors().fold(0u128, |s, j| s ^ (cols[j] ^ all));
            if x == 0 || x == all {
                resolution.get_or_insert(order as u32);
                if order >= 3 {
                    counts[order - 3] += 1;
                }
            }
        }
    }
    (resolution, counts)
}

#[test]
fn every_entry_has_its_claimed_resolution_and_pattern_by_brute_force() {
    for entry in CATALOGUE {
        let d = design_of(entry);
        let what = format!("{}-run {}-factor entry", entry.runs(), entry.factors);
        assert_eq!(d.runs() as u64, entry.runs(), "{what}");
        assert_eq!(d.resolution(), Some(entry.resolution), "{what}: resolution");
        let wlp_words = d.word_length_pattern();
        assert_eq!(
            wlp_words,
            wlp(&columns(&d), entry.run_bits as usize),
            "{what}"
        );
        let up_to = (entry.resolution as usize + 2).min(entry.factors);
        let (res, counts) = brute_force(&d, up_to);
        assert_eq!(
            res,
            Some(entry.resolution),
            "{what}: brute-force resolution"
        );
        assert_eq!(
            counts[..],
            wlp_words[..counts.len()],
            "{what}: brute-force A3..A{up_to}"
        );
    }
}

#[test]
fn the_catalogue_covers_4_to_128_runs_and_20_factors() {
    for m in 2..=7u32 {
        let top = ((1usize << m) - 1).min(20);
        for k in m as usize + 1..=top {
            assert!(
                super::catalogue::lookup(k, 1 << m).is_some(),
                "{k} factors in {} runs",
                1 << m
            );
        }
    }
    assert_eq!(CATALOGUE.len(), 1 + 4 + 11 + 15 + 14 + 13);
}

#[test]
fn theory_bounds_agree_with_exhaustive_search() {
    // Resolution IV: 2^(m−1) factors (Margolin 1969).
    for m in 2..=6 {
        assert_eq!(max_factors(m, 4), 1 << (m - 1), "m = {m}");
    }
    // Resolution V and up: the largest binary linear codes [k, k − m, d]
    // of Brouwer's tables (codetables.de) and the textbook maxima (Box,
    // Hunter & Hunter; Montgomery Table 8.14): resolution V holds 5
    // factors in 16 runs, 6 in 32, 8 in 64, 11 in 128 ([11,4,5] exists,
    // [12,5,5] does not); resolution VI 9 in 128 ([9,2,6]; no [10,3,6]).
    let known = [
        (4, 5, 5),
        (5, 5, 6),
        (6, 5, 8),
        (7, 5, 11),
        (5, 6, 6),
        (6, 6, 7),
        (7, 6, 9),
        (6, 7, 7),
        (7, 7, 8),
        (7, 8, 8),
        (4, 6, 4),
    ];
    for (m, r, k) in known {
        assert_eq!(max_factors(m, r), k, "{} runs, resolution {r}", 1 << m);
    }
}

#[test]
fn every_entry_has_the_highest_resolution_of_its_size() {
    for entry in CATALOGUE {
        let (m, k, r) = (
            entry.run_bits as usize,
            entry.factors,
            entry.resolution as usize,
        );
        // A resolution above k would need a word longer than k.
        if r < k {
            assert!(
                max_factors_known(m, r + 1) < k,
                "{}-run {k}-factor entry: resolution {} is possible",
                entry.runs(),
                r + 1
            );
        }
    }
}

#[test]
fn selection_by_resolution_takes_the_fewest_runs() {
    for k in 1..=20usize {
        for r in 3..=8u32 {
            let what = format!("{k} factors, resolution {r}");
            match super::catalogue::by_resolution(names(k), r) {
                Ok(d) => {
                    let m = d.run_bits();
                    assert!(d.resolution().is_none_or(|got| got >= r), "{what}");
                    // Nothing in half the runs reaches it (the counts of
                    // `max_factors_known` include the full design).
                    assert!(
                        m <= 1 || max_factors_known(m - 1, r as usize) < k,
                        "{what}: {} runs would do",
                        d.runs() / 2
                    );
                }
                Err(e) => {
                    // Then no design up to 128 runs reaches it, and some
                    // fraction (the half with the word of all k) does.
                    assert!(max_factors_known(7, r as usize) < k, "{what}: {e}");
                    assert!(r as usize <= k, "{what}: {e}");
                }
            }
        }
    }
}

#[test]
fn small_entries_are_minimum_aberration_by_exhaustive_search() {
    for entry in CATALOGUE.iter().filter(|e| {
        e.run_bits <= 4
            || (e.run_bits == 5 && e.factors <= 10)
            || (e.run_bits == 6 && e.factors <= 9)
            || (e.run_bits == 7 && e.factors <= 9)
    }) {
        let d = design_of(entry);
        let m = entry.run_bits as usize;
        let (best, _) = exhaustive_minimum(m, entry.factors);
        assert_eq!(
            d.word_length_pattern(),
            best,
            "{}-run {}-factor entry is not minimum aberration",
            entry.runs(),
            entry.factors
        );
    }
}

#[test]
fn no_entry_is_improved_by_changing_one_column() {
    for entry in CATALOGUE {
        let d = design_of(entry);
        let m = entry.run_bits as usize;
        if let Some((j, c, w)) = better_neighbour(&columns(&d), m) {
            panic!(
                "{}-run {}-factor entry: column {j} → {c:#b} gives {w:?} < {:?}",
                entry.runs(),
                entry.factors,
                d.word_length_pattern()
            );
        }
    }
}

#[test]
fn exhaustive_search_finds_the_known_16_run_designs() {
    // 2^(8-4) resolution IV, A4 = 14, unique; 2^(15-11) saturated.
    assert_eq!(exhaustive_minimum(4, 8), (vec![0, 14, 0, 0, 0, 1], 1));
    assert_eq!(exhaustive_minimum(3, 7).1, 1);
    assert_eq!(wlp(&[1, 2, 4, 7], 3), vec![0, 1]);
    let t = translate(0b1, 5);
    assert_eq!(t, 1 << 5);
    assert_eq!(translate(1 << 127, 127), 1);
    let _ = Term::IDENTITY;
}

/// Expresses a column set of rank m as generators over its first m
/// independent columns, in catalogue letters (base first, then generated).
fn to_generators(cols: &[u32], m: usize) -> Vec<String> {
    // basis: (reduced vector, which base letters (by position) sum to it)
    let mut basis: Vec<(u32, u32)> = Vec::new();
    let mut base_cols = Vec::new();
    let mut rest = Vec::new();
    for &c in cols {
        let reduce = |basis: &[(u32, u32)], c: u32| {
            let mut v = c;
            let mut combo = 0u32;
            for &(b, bc) in basis {
                if v ^ b < v {
                    v ^= b;
                    combo ^= bc;
                }
            }
            (v, combo)
        };
        let (v, combo) = reduce(&basis, c);
        if v != 0 && base_cols.len() < m {
            basis.push((v, combo ^ 1 << base_cols.len()));
            basis.sort_by_key(|b| std::cmp::Reverse(b.0));
            base_cols.push(c);
        } else {
            rest.push(c);
        }
    }
    let letters: Vec<char> = super::catalogue::LETTERS.chars().collect();
    rest.iter()
        .map(|&c| {
            let mut v = c;
            let mut combo = 0u32;
            for &(b, bc) in &basis {
                if v ^ b < v {
                    v ^= b;
                    combo ^= bc;
                }
            }
            assert_eq!(v, 0);
            (0..m)
                .filter(|i| combo >> i & 1 == 1)
                .map(|i| letters[i])
                .collect()
        })
        .collect()
}

/// A random resolution-IV (at least) design of k factors in 2^m runs:
/// the unit vectors, then random columns that make no 3-word, restarting
/// when stuck.
fn random_resolution_iv(m: usize, k: usize, next: &mut impl FnMut() -> u64) -> Vec<u32> {
    loop {
        let mut cols: Vec<u32> = (0..m).map(|i| 1 << i).collect();
        let mut tries = 0;
        while cols.len() < k && tries < 10_000 {
            tries += 1;
            let c = (next() % ((1u64 << m) - 1) + 1) as u32;
            if cols.contains(&c) || cols.iter().any(|&a| cols.contains(&(a ^ c))) {
                continue;
            }
            cols.push(c);
        }
        if cols.len() == k {
            return cols;
        }
    }
}

/// Best-improvement local search over one-column changes.
fn hill_climb(cols: &mut [u32], m: usize) -> Vec<u64> {
    let mut w = wlp(cols, m);
    while let Some((j, c, nw)) = better_neighbour(cols, m) {
        cols[j] = c;
        w = nw;
    }
    w
}

/// A design two columns away with less aberration, if there is one.
fn better_two_away(cols: &[u32], m: usize) -> Option<Vec<u32>> {
    let mut ab = Aberration::new(m);
    let base = wlp(cols, m);
    let outside: Vec<u32> = (1u32..1 << m).filter(|c| !cols.contains(c)).collect();
    let mut trial = cols.to_vec();
    for i in 0..cols.len() {
        for j in i + 1..cols.len() {
            for (x, &a) in outside.iter().enumerate() {
                for &b in &outside[x + 1..] {
                    trial[i] = a;
                    trial[j] = b;
                    if ab.better(&trial, &base).is_some() && rank(&trial) == m {
                        return Some(trial);
                    }
                }
            }
            trial[i] = cols[i];
            trial[j] = cols[j];
        }
    }
    None
}

/// Least aberration found for k factors in 2^m runs: the greedy extension
/// of `start` and `restarts` random resolution-IV starts, each improved by
/// one-column changes, the best then checked against every design two
/// columns away. Returns the design and how often its pattern was reached.
fn search(
    m: usize,
    k: usize,
    start: Option<&[u32]>,
    restarts: usize,
    seed: u64,
) -> (Vec<u32>, Vec<u64>, usize) {
    let mut rng = seed | 1;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let mut best: Option<(Vec<u32>, Vec<u64>)> = None;
    let mut hits = 0;
    let mut consider =
        |cols: Vec<u32>, w: Vec<u64>, best: &mut Option<(Vec<u32>, Vec<u64>)>| match best {
            Some((_, b)) if w > *b => {}
            Some((_, b)) if w == *b => hits += 1,
            _ => {
                *best = Some((cols, w));
                hits = 1;
            }
        };
    if let Some(start) = start {
        let mut options: Vec<(Vec<u32>, Vec<u64>)> = (1u32..1 << m)
            .filter(|c| !start.contains(c))
            .map(|c| {
                let mut t = start.to_vec();
                t.push(c);
                let w = wlp(&t, m);
                (t, w)
            })
            .collect();
        options.sort_by(|a, b| a.1.cmp(&b.1));
        if let Some((mut cols, _)) = options.into_iter().next() {
            let w = hill_climb(&mut cols, m);
            consider(cols, w, &mut best);
        }
    }
    for _ in 0..restarts {
        let mut cols = random_resolution_iv(m, k, &mut next);
        let w = hill_climb(&mut cols, m);
        consider(cols, w, &mut best);
    }
    let (mut cols, _) = best.unwrap_or_default();
    while let Some(better) = better_two_away(&cols, m) {
        cols = better;
        hill_climb(&mut cols, m);
    }
    let w = wlp(&cols, m);
    (cols, w, hits)
}

/// Search for good 128-run designs of 17 to 20 factors, calibrated first
/// on the published minimum-aberration designs of 64 runs (13 to 20
/// factors) and 128 runs (12 to 16), which it must find again. Prints
/// catalogue lines. `cargo test --release --lib search_128_runs --
/// --ignored --nocapture` (about a minute).
#[test]
#[ignore]
fn search_128_runs() {
    for (m, k) in (13..=20).map(|k| (6, k)).chain((12..=16).map(|k| (7, k))) {
        let published =
            super::catalogue::lookup(k, 1 << m).map(|e| design_of(e).word_length_pattern());
        let (_, w, hits) = search(m, k, None, 200, 17 * k as u64 + m as u64);
        println!(
            "{} runs, k={k}: found {:?} ({hits} of 200), published {:?}",
            1 << m,
            &w[..4],
            published.as_ref().map(|p| &p[..4])
        );
        assert_eq!(Some(w), published, "{} runs, k={k}", 1 << m);
    }
    let m = 7;
    let mut start = super::catalogue::lookup(16, 128).map(|e| columns(&design_of(e)));
    for k in 17..=20 {
        let (cols, w, hits) = search(m, k, start.as_deref(), 1500, 37 * k as u64);
        println!(
            "128 runs, k={k}: best {:?} ({hits} of 1501 starts)",
            &w[..8.min(w.len())]
        );
        println!("    e(7, {k}, 4, &{:?}),", to_generators(&cols, m));
        start = Some(cols);
    }
}
