//! CSV records (the `csv` crate) and the cells of a factorial experiment.

use crate::error::Error;

/// One CSV record and the (1-based) line it starts on.
pub(super) struct Record {
    pub line: usize,
    pub fields: Vec<String>,
}

/// Splits `text` into records with the `csv` crate (RFC 4180 quotes and
/// `""` escapes; records end at LF, CRLF or a lone CR, so files saved with
/// classic Mac line ends read too). Fields are trimmed; blank lines are
/// skipped. A quote that is never closed is refused: the reader would
/// otherwise take the rest of the file as one field.
pub(super) fn records(text: &str, origin: &str) -> Result<Vec<Record>, Error> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // a lone CR ends a line for the reader but not for line numbers
    let normalized;
    let text = if text.contains('\r') {
        normalized = text.replace("\r\n", "\n").replace('\r', "\n");
        normalized.as_str()
    } else {
        text
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut out = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        let start_line = reader.position().line() as usize;
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {
                let line = record.position().map_or(start_line, |p| p.line() as usize);
                if record.len() == 1 && record[0].is_empty() {
                    continue;
                }
                out.push(Record {
                    line,
                    fields: record.iter().map(str::to_owned).collect(),
                });
            }
            Err(e) => {
                let line = e.position().map_or(start_line, |p| p.line() as usize);
                return Err(Error::input(format!("{origin}:{line}: {e}")));
            }
        }
    }
    // balanced quotes come in pairs ("" escapes too): an odd count is an
    // unclosed quoted field, which starts at the last quote outside pairs
    if text.bytes().filter(|&b| b == b'"').count() % 2 == 1 {
        let line = out.last().map_or(1, |r| r.line);
        return Err(Error::input(format!(
            "{origin}:{line}: a quoted field is not closed"
        )));
    }
    Ok(out)
}

/// `Some(false)` for −1, `Some(true)` for +1 (written `-1`, `−1`, `1`, `+1`, `1.0`, ...).
pub(super) fn plus_minus(s: &str) -> Option<bool> {
    let v = number(s)?;
    if v == 1.0 {
        Some(true)
    } else if v == -1.0 {
        Some(false)
    } else {
        None
    }
}

/// `Some(false)` for low, `Some(true)` for high (any case).
pub(super) fn word(s: &str) -> Option<bool> {
    if s.eq_ignore_ascii_case("low") {
        Some(false)
    } else if s.eq_ignore_ascii_case("high") {
        Some(true)
    } else {
        None
    }
}

/// A number as written in a cell (also with a leading U+2212 minus).
pub(super) fn number(s: &str) -> Option<f64> {
    let s = s.trim();
    let v = match s.strip_prefix('−') {
        Some(rest) => -rest.parse::<f64>().ok()?,
        None => s.parse::<f64>().ok()?,
    };
    Some(v)
}
