//! Errors a user can cause, and how they map to exit codes.

use std::fmt;

/// Process exit codes of the `deltatol` binary.
pub mod exit {
    pub const OK: u8 = 0;
    /// A `[[check]]` failed.
    pub const CHECK_FAILED: u8 = 1;
    /// Invalid input or usage.
    pub const INVALID_INPUT: u8 = 2;
    /// A bug or an I/O failure that is not the input's fault.
    pub const INTERNAL: u8 = 3;
}

/// An error with a complete, user-facing message (it already names the file,
/// line:column and key where that applies).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Error {
    /// Exit code 2: the input (preset, CSV, flags) is wrong.
    Input(String),
    /// Exit code 3: something failed that is not the input's fault.
    Internal(String),
    /// Exit code 128 + n: signal n stopped the command (the code).
    Stopped(u8),
}

impl Error {
    pub fn input(message: impl Into<String>) -> Self {
        Error::Input(message.into())
    }
    pub fn internal(message: impl Into<String>) -> Self {
        Error::Internal(message.into())
    }
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) => exit::INVALID_INPUT,
            Error::Internal(_) => exit::INTERNAL,
            Error::Stopped(code) => *code,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(m) | Error::Internal(m) => f.write_str(m),
            Error::Stopped(code) => write!(
                f,
                "stopped by signal {} as the outputs were written: they are all in place, or none is",
                code.saturating_sub(128)
            ),
        }
    }
}

impl std::error::Error for Error {}

/// Longest line of an error message, in characters: input echoed in a
/// message (a 100 MB one-line preset, a huge CSV cell) is cut to this.
pub const MESSAGE_LINE_CHARS: usize = 400;

/// `message` with every line cut to [`MESSAGE_LINE_CHARS`] characters and
/// an ellipsis.
pub fn clip_lines(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(8 * MESSAGE_LINE_CHARS));
    for (i, line) in message.lines().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        match line.char_indices().nth(MESSAGE_LINE_CHARS) {
            Some((cut, _)) => {
                out.push_str(&line[..cut]);
                out.push('…');
            }
            None => out.push_str(line),
        }
    }
    out
}

/// Most digits a number in a message is shown with: a longer one (serde
/// and Rust print a float such as 1e308 with all its 309 digits) is
/// written short.
const NUMBER_DIGITS: usize = 20;

/// `message` with every number of more than [`NUMBER_DIGITS`] digits
/// written short (`1e308`), so that the reason after it is not cut.
pub fn short_numbers(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        let (before, from) = rest.split_at(start);
        out.push_str(before);
        let len = from
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(from.len());
        let (number, after) = from.split_at(len);
        let digits = number.chars().filter(char::is_ascii_digit).count();
        match number.trim_end_matches('.').parse::<f64>() {
            Ok(x) if digits > NUMBER_DIGITS && x.is_finite() => {
                out.push_str(&format!("{x:e}"));
                out.push_str(&number[number.trim_end_matches('.').len()..]);
            }
            _ => out.push_str(number),
        }
        rest = after;
    }
    out.push_str(rest);
    out
}

/// Longest input a message quotes whole, in characters.
pub const QUOTED_CHARS: usize = 64;

/// `text` as a message quotes it: whole up to [`QUOTED_CHARS`], else its
/// ends and its length, so what the message says after it is not cut.
pub fn shorten(text: &str) -> String {
    let n = text.chars().count();
    if n <= QUOTED_CHARS {
        return text.to_string();
    }
    let head: String = text.chars().take(40).collect();
    let tail: String = text.chars().skip(n - 12).collect();
    format!("{head}…{tail} ({n} characters)")
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_are_cut_with_an_ellipsis() {
        let long = format!(
            "a.toml:1:5: unknown key `{}`\nnext line",
            "x".repeat(10_000)
        );
        let clipped = clip_lines(&long);
        let first = clipped.lines().next().unwrap();
        assert_eq!(first.chars().count(), MESSAGE_LINE_CHARS + 1);
        assert!(first.ends_with('…') && first.starts_with("a.toml:1:5: unknown key"));
        assert_eq!(clipped.lines().nth(1), Some("next line"));
        assert_eq!(clip_lines("short"), "short");
    }

    #[test]
    fn numbers_printed_in_full_are_written_short() {
        let full = format!(
            "invalid type: floating point `1{}`, expected u32",
            "0".repeat(308)
        );
        assert_eq!(
            short_numbers(&full),
            "invalid type: floating point `1e308`, expected u32"
        );
        let keep = "a.toml:12:5: seed 18446744073709551615, 0.30000000000000004 and 1.5.";
        assert_eq!(short_numbers(keep), keep);
        let many = format!("{}.5 and -{}", "9".repeat(30), "1".repeat(25));
        assert_eq!(short_numbers(&many), "1e30 and -1.1111111111111111e24");
    }

    #[test]
    fn long_quotes_keep_their_ends_and_length() {
        assert_eq!(shorten("0/4"), "0/4");
        let long = format!("{}/3", "7".repeat(5000));
        let short = shorten(&long);
        assert!(short.starts_with(&"7".repeat(40)), "{short}");
        assert!(
            short.ends_with("…7777777777/3 (5002 characters)"),
            "{short}"
        );
        assert!(short.chars().count() < 100);
    }
}
