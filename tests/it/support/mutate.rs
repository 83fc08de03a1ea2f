//! Mutations of input text that have broken parsers before (issue 16), and
//! a small seeded generator for the command-line fuzzing (issue 27).
//!
//! Included by `tests/it/fuzz.rs` (proptest draws the mutations) and
//! `tests/it/fuzz_cli.rs` (the seeded [`Rng`] does) with `mod support;`.

#![allow(dead_code)]

/// Values that have broken parsers and validators before.
pub const NASTY: &[&str] = &[
    "-1",
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-300",
    "5e-324",
    "1e20",
    "1e17",
    "nan",
    "inf",
    "-inf",
    "18446744073709551615",
    "9223372036854775808",
    "-9223372036854775809",
    "\"\"",
    "\"x\"",
    "[]",
    "[1, 2]",
    "[1, 2, 3, 4]",
    "{}",
    "true",
    "0.5",
    "10.75",
    "20",
    "65535",
    "4294967295",
    "\"Error\"",
    "\"a*b\"",
    "\"l\\t1\"",
];

/// A mutation of a preset's text.
#[derive(Clone, Debug)]
pub enum Mutation {
    /// The n-th number of the text becomes a nasty value.
    Number(usize, usize),
    /// Line n is removed.
    DeleteLine(usize),
    /// Line n is written twice.
    DuplicateLine(usize),
    /// The text is cut at byte n (on a character boundary at or before it).
    Truncate(usize),
    /// Bytes are inserted at n.
    Insert(usize, String),
}

pub fn apply(text: &str, m: &Mutation) -> String {
    let boundary = |n: usize| {
        let mut n = n % (text.len() + 1);
        while !text.is_char_boundary(n) {
            n -= 1;
        }
        n
    };
    match m {
        Mutation::Number(n, v) => {
            let spans: Vec<(usize, usize)> = number_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[n % spans.len()];
            format!("{}{}{}", &text[..a], NASTY[*v], &text[b..])
        }
        Mutation::DeleteLine(n) | Mutation::DuplicateLine(n) => {
            let lines: Vec<&str> = text.lines().collect();
            let i = n % lines.len().max(1);
            let mut out = Vec::new();
            for (j, l) in lines.iter().enumerate() {
                if j != i || matches!(m, Mutation::DuplicateLine(_)) {
                    out.push(*l);
                }
                if j == i && matches!(m, Mutation::DuplicateLine(_)) {
                    out.push(*l);
                }
            }
            out.join("\n")
        }
        Mutation::Truncate(n) => text[..boundary(*n)].to_string(),
        Mutation::Insert(n, s) => {
            let at = boundary(*n);
            format!("{}{s}{}", &text[..at], &text[at..])
        }
    }
}

/// Byte spans of the numbers written in `text` (outside comments).
pub fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    let mut in_comment = false;
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'#' {
            in_comment = true;
        } else if c == b'\n' {
            in_comment = false;
        }
        let starts = !in_comment
            && (c.is_ascii_digit() || c == b'-')
            && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric() && bytes[i - 1] != b'_');
        if starts {
            let start = i;
            while i < bytes.len()
                && (bytes[i].is_ascii_digit() || matches!(bytes[i], b'.' | b'-' | b'e' | b'+'))
            {
                i += 1;
            }
            if i > start + usize::from(c == b'-') {
                spans.push((start, i));
            }
            continue;
        }
        i += 1;
    }
    spans
}

/// SplitMix64: a seeded, portable stream of numbers, so every run of the
/// fuzzing sees the same cases.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    /// One of `items`.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }

    /// A mutation, with the weights of `tests/it/fuzz.rs`' strategy.
    pub fn mutation(&mut self) -> Mutation {
        let n = self.next() as usize;
        match self.below(8) {
            0..=3 => Mutation::Number(n, self.below(NASTY.len())),
            4 => Mutation::DeleteLine(n),
            5 => Mutation::DuplicateLine(n),
            6 => Mutation::Truncate(n),
            _ => {
                const BYTES: &[u8] = b"[]{}=\",.#\n aekxyz0123456789\\";
                let len = 1 + self.below(6);
                let s = (0..len).map(|_| char::from(*self.pick(BYTES))).collect();
                Mutation::Insert(n, s)
            }
        }
    }
}
