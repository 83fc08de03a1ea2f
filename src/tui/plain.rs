//! Plain terminals: a locale without UTF-8 (`LANG=C`) or a terminal type
//! without Unicode and 256 colours (`vt100`, `linux`, `dumb`, …).
//!
//! There the explorer draws ASCII only ([`ascii`] maps every other symbol
//! of a finished frame, so no pane has to know) and writes colours as the
//! classic 8-colour SGR codes ([`Ansi8`]: `ESC[31m`, not the `ESC[38;5;1m`
//! crossterm writes, which such terminals read as "blink, bold").

use std::io::{self, Write};

use ratatui::buffer::{Buffer, Cell};

/// Terminal types that draw neither box characters nor 256 colours.
const PLAIN_TERMS: [&str; 9] = [
    "dumb", "vt52", "vt100", "vt102", "vt220", "linux", "ansi", "cons25", "sun",
];

/// Whether the terminal is plain, from the locale variables (`LC_ALL`,
/// `LC_CTYPE`, `LANG`: the first set one decides; none set is the C
/// locale) and `TERM`.
pub fn is_plain(
    lc_all: Option<&str>,
    lc_ctype: Option<&str>,
    lang: Option<&str>,
    term: Option<&str>,
) -> bool {
    let locale = [lc_all, lc_ctype, lang]
        .into_iter()
        .flatten()
        .find(|v| !v.is_empty())
        .unwrap_or("C")
        .to_ascii_lowercase();
    let utf8 = locale.contains("utf-8") || locale.contains("utf8");
    let term = term.unwrap_or("").to_ascii_lowercase();
    !utf8 || term.is_empty() || PLAIN_TERMS.contains(&term.as_str())
}

/// [`is_plain`] for this process's environment.
pub fn from_env() -> bool {
    let var = |k: &str| std::env::var(k).ok();
    is_plain(
        var("LC_ALL").as_deref(),
        var("LC_CTYPE").as_deref(),
        var("LANG").as_deref(),
        var("TERM").as_deref(),
    )
}

/// One symbol the explorer draws and its ASCII stand-in on a plain
/// terminal. A stand-in keeps the meaning (`±` is `+/-`, never `+`; `≥` is
/// `>=`; `·`, which separates items, is `;`, never `/`), so it may be wider
/// than the symbol: [`asciify`] makes room for it in the spaces of its line.
#[derive(Clone, Copy, Debug)]
pub struct Glyph {
    pub symbol: &'static str,
    pub ascii: &'static str,
    /// What the symbol means where the explorer draws it.
    pub meaning: &'static str,
}

const fn g(symbol: &'static str, ascii: &'static str, meaning: &'static str) -> Glyph {
    Glyph {
        symbol,
        ascii,
        meaning,
    }
}

/// Every non-ASCII symbol the explorer draws, with its ASCII stand-in.
pub const GLYPHS: &[Glyph] = &[
    g("±", "+/-", "plus or minus (a half-width, an uncertainty)"),
    g("≥", ">=", "at least"),
    g("≤", "<=", "at most"),
    g("→", "->", "gives, leads to; an arrow to the right"),
    g("←", "<-", "an arrow to the left"),
    g("↑", "^", "up; ascending"),
    g("↓", "v", "down; descending"),
    g("·", ";", "separates the items of a line"),
    g("—", "--", "no value"),
    g("–", "-", "a range (1–6 of 10)"),
    g("−", "-", "minus"),
    g("…", "..", "cut here; more follows"),
    g("×", "x", "times; the pair of an interaction"),
    g("✓", "*", "the chosen configuration"),
    g("✗", "x", "an error"),
    g("●", "!", "significant"),
    g("▏", "_", "the editor's cursor"),
    g("µ", "u", "micro"),
    g("α", "alpha", "the significance level"),
    g("θ", "theta", "the angle around the z axis"),
    g("°", " deg", "degrees"),
    g("σ", "sigma", "a standard deviation"),
    g("Σ", "sum ", "the sum of (ΣS: of the first-order indices)"),
    g("²", "^2", "squared (a variance's unit)"),
    g(
        "Δ",
        "delta",
        "a difference (against the marked configuration)",
    ),
    g("é", "e", "e acute"),
    g("─", "-", "a box's horizontal line"),
    g("━", "-", "a box's horizontal line"),
    g("│", "|", "a box's vertical line; the Pareto's reference"),
    g("┃", "|", "the Pareto's reference over a bar"),
    g("┌", "+", "a box's corner"),
    g("┐", "+", "a box's corner"),
    g("└", "+", "a box's corner"),
    g("┘", "+", "a box's corner"),
    g("├", "+", "a box's joint"),
    g("┤", "+", "a box's joint"),
    g("┬", "+", "a box's joint"),
    g("┴", "+", "a box's joint"),
    g("┼", "+", "a box's joint"),
    g("▁", ".", "a bar an eighth high"),
    g("▂", ".", "a bar two eighths high"),
    g("▃", ".", "a bar three eighths high"),
    g("▄", ":", "a bar half high"),
    g("▅", ":", "a bar five eighths high"),
    g("▆", ":", "a bar six eighths high"),
    g("▇", "#", "a bar seven eighths high"),
    g("█", "#", "a full bar"),
    g(
        "░",
        "=",
        "the light part of a bar (the Sobol view's ST beyond S)",
    ),
];

/// The ASCII stand-in of a symbol drawn on a plain terminal ([`GLYPHS`];
/// `?` for one it does not know); `None` for ASCII.
pub fn ascii(symbol: &str) -> Option<&'static str> {
    if symbol.is_ascii() {
        return None;
    }
    Some(
        GLYPHS
            .iter()
            .find(|g| g.symbol == symbol)
            .map_or("?", |g| g.ascii),
    )
}

/// `text` with every symbol replaced by its ASCII stand-in.
pub fn to_ascii(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut buf = [0u8; 4];
    for c in text.chars() {
        let s: &str = c.encode_utf8(&mut buf);
        out.push_str(ascii(s).unwrap_or(s));
    }
    out
}

/// Whether a symbol is a box's vertical line, corner or joint: the edges
/// between which [`asciify`] fits a line's stand-ins.
fn is_edge(symbol: &str) -> bool {
    matches!(
        symbol,
        "│" | "┃" | "┌" | "┐" | "└" | "┘" | "├" | "┤" | "┬" | "┴" | "┼"
    )
}

/// Replaces every symbol of a finished frame by its ASCII stand-in. A wider
/// stand-in takes its room from the blanks (spaces, a border's line) of the
/// same stretch of the line between two box edges, from the right; only a
/// stretch without blanks to give is cut at its edge.
pub fn asciify(buffer: &mut Buffer) {
    let width = usize::from(buffer.area.width);
    if width == 0 {
        return;
    }
    for row in buffer.content.chunks_mut(width) {
        let mut start = 0;
        for x in 0..=row.len() {
            if x == row.len() || is_edge(row[x].symbol()) {
                fit(&mut row[start..x]);
                if let Some(edge) = row.get_mut(x)
                    && let Some(a) = ascii(edge.symbol())
                {
                    edge.set_symbol(a);
                }
                start = x + 1;
            }
        }
    }
}

/// One stretch of a line: its stand-ins, fitted into its width.
fn fit(stretch: &mut [Cell]) {
    if stretch.iter().all(|c| c.symbol().is_ascii()) {
        return;
    }
    // each cell with whether it is a blank that can give its room
    let mut cells: Vec<(Cell, bool)> = Vec::with_capacity(stretch.len() + 8);
    for c in stretch.iter() {
        let blank = matches!(c.symbol(), " " | "─" | "━");
        match ascii(c.symbol()) {
            None => cells.push((c.clone(), blank)),
            Some(a) => {
                for ch in a.chars() {
                    let mut n = c.clone();
                    n.set_char(ch);
                    cells.push((n, blank));
                }
            }
        }
    }
    while cells.len() > stretch.len() {
        // the rightmost blank that is last or follows a blank like it:
        // runs of blanks shrink, a single space between words stays
        let give = (0..cells.len()).rev().find(|&i| {
            cells[i].1
                && (i + 1 == cells.len()
                    || (i > 0 && cells[i - 1].1 && cells[i - 1].0.symbol() == cells[i].0.symbol()))
        });
        match give {
            Some(i) => {
                cells.remove(i);
            }
            None => cells.truncate(stretch.len()),
        }
    }
    for (slot, (cell, _)) in stretch.iter_mut().zip(cells) {
        *slot = cell;
    }
}

/// A writer that turns crossterm's 256-colour codes for the 16 named
/// colours into the classic SGR codes when `plain` (30–37 / 40–47, and
/// 90–97 / 100–107 for the bright ones); everything else passes as is.
/// Escape sequences may arrive in pieces: one is held until it is whole.
pub struct Ansi8<W: Write> {
    inner: W,
    plain: bool,
    /// The escape sequence being assembled.
    pending: Vec<u8>,
}

impl<W: Write> Ansi8<W> {
    pub fn new(inner: W, plain: bool) -> Ansi8<W> {
        Ansi8 {
            inner,
            plain,
            pending: Vec::new(),
        }
    }

    /// A whole CSI sequence, rewritten when it is an SGR of named colours.
    fn rewrite(seq: &[u8]) -> Vec<u8> {
        let Some(body) = seq
            .strip_prefix(b"\x1b[")
            .and_then(|b| b.strip_suffix(b"m"))
            .and_then(|b| std::str::from_utf8(b).ok())
        else {
            return seq.to_vec();
        };
        let parts: Vec<&str> = body.split(';').collect();
        let mut out: Vec<String> = Vec::new();
        let mut i = 0;
        while i < parts.len() {
            match (parts[i], parts.get(i + 1), parts.get(i + 2)) {
                (p @ ("38" | "48"), Some(&"5"), Some(n)) => match n.parse::<u8>() {
                    Ok(n) if n < 16 => {
                        let base = match (p, n < 8) {
                            ("38", true) => 30,
                            ("48", true) => 40,
                            ("38", false) => 90,
                            _ => 100,
                        };
                        out.push((base + u32::from(n % 8)).to_string());
                        i += 3;
                    }
                    _ => {
                        out.extend(parts[i..i + 3].iter().map(|s| s.to_string()));
                        i += 3;
                    }
                },
                (p, _, _) => {
                    out.push(p.to_string());
                    i += 1;
                }
            }
        }
        format!("\x1b[{}m", out.join(";")).into_bytes()
    }
}

impl<W: Write> Write for Ansi8<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if !self.plain {
            return self.inner.write(buf);
        }
        let mut out = Vec::with_capacity(buf.len());
        for &b in buf {
            if self.pending.is_empty() {
                if b == 0x1b {
                    self.pending.push(b);
                } else {
                    out.push(b);
                }
                continue;
            }
            self.pending.push(b);
            let whole = match self.pending.as_slice() {
                [0x1b, b'['] => false,
                [0x1b, b'[', .., last] => (0x40..=0x7e).contains(last),
                // not a CSI: pass it on
                [0x1b, _] => true,
                _ => false,
            };
            if whole {
                out.extend(Self::rewrite(&self.pending));
                self.pending.clear();
            }
        }
        self.inner.write_all(&out)?;
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        if !self.pending.is_empty() {
            let pending = std::mem::take(&mut self.pending);
            self.inner.write_all(&pending)?;
        }
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_terminals_are_told_apart() {
        let utf8 = Some("en_US.UTF-8");
        assert!(!is_plain(None, None, utf8, Some("xterm-256color")));
        assert!(!is_plain(
            None,
            None,
            Some("de_DE.utf8"),
            Some("tmux-256color")
        ));
        assert!(is_plain(None, None, Some("C"), Some("xterm-256color")));
        assert!(
            is_plain(None, None, None, Some("xterm-256color")),
            "no locale is C"
        );
        assert!(
            is_plain(Some("C"), None, utf8, Some("xterm")),
            "LC_ALL first"
        );
        assert!(!is_plain(
            Some(""),
            Some("C.UTF-8"),
            Some("C"),
            Some("xterm")
        ));
        for term in ["vt100", "linux", "dumb", "VT220"] {
            assert!(is_plain(None, None, utf8, Some(term)), "{term}");
        }
        assert!(is_plain(None, None, utf8, None), "no TERM");
    }

    #[test]
    fn named_colours_become_classic_codes_even_in_pieces() {
        let mut w = Ansi8::new(Vec::new(), true);
        for piece in [
            &b"ab\x1b["[..],
            b"38;",
            b"5;1m",
            b"\x1b[48;5;12mx\x1b[1m\x1b[38;5;200m\x1b[2J\x1b[?1049l\x1b7",
            "é".as_bytes(),
        ] {
            w.write_all(piece).unwrap();
        }
        w.flush().unwrap();
        assert_eq!(
            String::from_utf8(w.inner).unwrap(),
            "ab\x1b[31m\x1b[104mx\x1b[1m\x1b[38;5;200m\x1b[2J\x1b[?1049l\x1b7é"
        );
        let mut w = Ansi8::new(Vec::new(), false);
        w.write_all(b"\x1b[38;5;1m").unwrap();
        assert_eq!(w.inner, b"\x1b[38;5;1m");
    }

    #[test]
    fn every_stand_in_is_ascii_and_keeps_the_meaning() {
        for g in GLYPHS {
            assert!(!g.symbol.is_ascii(), "{}", g.symbol);
            assert!(g.ascii.is_ascii() && !g.ascii.is_empty(), "{}", g.symbol);
        }
        let symbols: Vec<&str> = GLYPHS.iter().map(|g| g.symbol).collect();
        for (i, s) in symbols.iter().enumerate() {
            assert!(!symbols[..i].contains(s), "{s} twice");
        }
        for (s, a) in [
            ("±", "+/-"),
            ("≥", ">="),
            ("≤", "<="),
            ("→", "->"),
            ("·", ";"),
            ("—", "--"),
        ] {
            assert_eq!(ascii(s), Some(a), "{s}");
        }
        assert_eq!(ascii("漢"), Some("?"));
        assert_eq!(ascii("a"), None);
        assert_eq!(
            to_ascii("6.676 ± 0.062 · order ≥ 3"),
            "6.676 +/- 0.062 ; order >= 3"
        );
    }

    fn line(text: &str, width: u16) -> Buffer {
        let mut b = Buffer::empty(ratatui::layout::Rect::new(0, 0, width, 1));
        b.set_string(0, 0, text, ratatui::style::Style::default());
        b
    }

    fn row(b: &Buffer) -> String {
        b.content.iter().map(|c| c.symbol()).collect()
    }

    #[test]
    fn wider_stand_ins_take_their_room_from_blanks_between_edges() {
        // the trailing spaces of the pane give way; the edge stays put
        let mut b = line("│6.6 ± 0.1   │x ≥ 3  │", 22);
        asciify(&mut b);
        assert_eq!(row(&b), "|6.6 +/- 0.1 |x >= 3 |");
        // then the longest runs of blanks, from the right; single spaces stay
        let mut b = line("│a  b  ±│", 9);
        asciify(&mut b);
        assert_eq!(row(&b), "|a b +/-|");
        // a border's line gives its room to a title
        let mut b = line("┌ 1 → 2 ─────┐", 14);
        asciify(&mut b);
        assert_eq!(row(&b), "+ 1 -> 2 ----+");
        // no blank left: cut at the edge
        let mut b = line("│a±b│", 5);
        asciify(&mut b);
        assert_eq!(row(&b), "|a+/|");
    }
}
