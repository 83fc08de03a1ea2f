//! Plain terminals: a locale without UTF-8 (`LANG=C`) or a terminal type
//! without Unicode and 256 colours (`vt100`, `linux`, `dumb`, …).
//!
//! There the explorer draws ASCII only ([`ascii`] maps every other symbol
//! of a finished frame, so no pane has to know) and writes colours as the
//! classic 8-colour SGR codes ([`Ansi8`]: `ESC[31m`, not the `ESC[38;5;1m`
//! crossterm writes, which such terminals read as "blink, bold").

use std::io::{self, Write};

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

/// The ASCII stand-in of a symbol drawn on a plain terminal (one column,
/// as the symbol it replaces).
pub fn ascii(symbol: &str) -> Option<&'static str> {
    if symbol.is_ascii() {
        return None;
    }
    Some(match symbol {
        "─" | "━" | "—" | "–" => "-",
        "│" | "┃" => "|",
        "┌" | "┐" | "└" | "┘" | "├" | "┤" | "┬" | "┴" | "┼" => "+",
        "▁" | "▂" | "▃" => ".",
        "▄" | "▅" | "▆" => ":",
        "▇" | "█" => "#",
        "…" => "~",
        "✓" => ">",
        "✗" => "x",
        "●" => "!",
        "▏" => "_",
        "±" => "+",
        "→" => ">",
        "←" => "<",
        "↑" => "^",
        "↓" => "v",
        "≤" => "<",
        "≥" => ">",
        "×" => "x",
        "·" => "/",
        "µ" => "u",
        "α" => "a",
        _ => "?",
    })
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
    fn every_symbol_has_one_ascii_column() {
        for s in ["─", "█", "…", "●", "≤", "漢"] {
            let a = ascii(s).unwrap();
            assert!(a.is_ascii() && a.len() == 1, "{s} -> {a}");
        }
        assert_eq!(ascii("a"), None);
    }
}
