//! Positions in a preset text: byte offsets to 1-based line:column, the
//! dotted key path at an offset (for toml errors), the span of a dotted key
//! path (for [`crate::study::InvalidStudy`] keys), and the formatting of a
//! located error message.

use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::study::Param;

/// 1-based line and column (in characters) of byte `offset` in `text`, and
/// the text of that line.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize, &str) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = text[..line_start].matches('\n').count() + 1;
    let column = text[line_start..offset].chars().count() + 1;
    let content = text[line_start..line_end].trim_end_matches('\r');
    (line, column, content)
}

/// `<origin>:<line>:<col>: `<key>`: <message>` plus one line of source
/// context and a caret; without a span, `<origin>: `<key>`: <message>`.
pub(crate) fn format_error(
    origin: &str,
    text: &str,
    span: Option<Range<usize>>,
    key: Option<&str>,
    message: &str,
) -> String {
    let key = match key {
        Some(k) if !k.is_empty() => format!("`{k}`: "),
        _ => String::new(),
    };
    match span {
        Some(span) => {
            let (line, column, content) = line_col(text, span.start);
            let gutter = " ".repeat(line.to_string().len());
            let content: String = content
                .chars()
                .map(|c| if c.is_control() { ' ' } else { c })
                .collect();
            let width = text
                .get(span.clone())
                .map_or(1, |s| s.lines().next().map_or(1, |l| l.chars().count()))
                .clamp(1, content.chars().count().saturating_sub(column - 1).max(1));
            format!(
                "{origin}:{line}:{column}: {key}{message}\n {line} | {content}\n {gutter} | {}{}",
                " ".repeat(column - 1),
                "^".repeat(width)
            )
        }
        None => format!("{origin}: {key}{message}"),
    }
}

fn contains(span: &Range<usize>, offset: usize) -> bool {
    span.start <= offset && offset < span.end.max(span.start + 1)
}

/// A key as it is written in a dotted path: bare if possible, else quoted;
/// parameter names (children of `tolerances`) are always quoted, as
/// [`crate::study::Study::validate`] writes them.
fn path_key(parent: Option<&str>, key: &str) -> String {
    if parent != Some("tolerances")
        && !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        key.to_owned()
    } else {
        format!("\"{}\"", key.replace('\\', "\\\\").replace('"', "\\\""))
    }
}

/// The dotted key path (`factor[2].low`, `tolerances."link_length[1]"`) of
/// the innermost key or value whose span contains `offset`.
pub(crate) fn path_at(root: &DeTable<'_>, offset: usize) -> Option<String> {
    fn in_value(key: &str, value: &Spanned<DeValue<'_>>, offset: usize) -> Option<String> {
        match value.get_ref() {
            DeValue::Table(t) => in_table(Some(key), t, offset).map(|p| format!(".{p}")),
            DeValue::Array(a) => a.iter().enumerate().find_map(|(i, e)| {
                let inner = in_value(key, e, offset);
                if inner.is_some() || contains(&e.span(), offset) {
                    Some(format!("[{}]{}", i + 1, inner.unwrap_or_default()))
                } else {
                    None
                }
            }),
            _ => None,
        }
    }
    fn in_table(parent: Option<&str>, table: &DeTable<'_>, offset: usize) -> Option<String> {
        // Children first: the innermost match wins.
        for (k, v) in table.iter() {
            if let Some(rest) = in_value(k.get_ref(), v, offset) {
                return Some(format!("{}{rest}", path_key(parent, k.get_ref())));
            }
        }
        table
            .iter()
            .find(|(k, v)| contains(&k.span(), offset) || contains(&v.span(), offset))
            .map(|(k, _)| path_key(parent, k.get_ref()))
    }
    in_table(None, root, offset)
}

/// For a syntax error at `offset`: the path of the last key that starts
/// before it on the same line (`samples = = 1` names `monte_carlo.samples`).
pub(crate) fn key_on_line(root: &DeTable<'_>, text: &str, offset: usize) -> Option<String> {
    fn walk(
        parent: Option<&str>,
        prefix: &str,
        table: &DeTable<'_>,
        out: &mut Vec<(String, usize)>,
    ) {
        for (k, v) in table.iter() {
            let path = format!("{prefix}{}", path_key(parent, k.get_ref()));
            out.push((path.clone(), k.span().start));
            match v.get_ref() {
                DeValue::Table(t) => walk(Some(k.get_ref()), &format!("{path}."), t, out),
                DeValue::Array(a) => {
                    for (i, e) in a.iter().enumerate() {
                        if let DeValue::Table(t) = e.get_ref() {
                            let element = format!("{path}[{}].", i + 1);
                            walk(Some(k.get_ref()), &element, t, out);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let mut keys = Vec::new();
    walk(None, "", root, &mut keys);
    let line_start = text
        .get(..offset)
        .and_then(|t| t.rfind('\n'))
        .map_or(0, |i| i + 1);
    keys.into_iter()
        .filter(|(_, start)| (line_start..=offset).contains(start))
        .max_by_key(|(_, start)| *start)
        .map(|(path, _)| path)
}

/// One segment of a dotted key path: a key and an optional 1-based index.
struct Segment {
    name: String,
    index: Option<usize>,
}

fn segments(path: &str) -> Option<Vec<Segment>> {
    let mut raw = Vec::new();
    let mut current = String::new();
    let mut quoted = false;
    for c in path.chars() {
        match c {
            '"' => {
                quoted = !quoted;
                current.push(c);
            }
            '.' if !quoted => raw.push(std::mem::take(&mut current)),
            _ => current.push(c),
        }
    }
    raw.push(current);
    raw.into_iter()
        .map(|s| {
            if let Some(rest) = s.strip_prefix('"') {
                let close = rest.rfind('"')?;
                let name = rest[..close].replace("\\\"", "\"").replace("\\\\", "\\");
                let index = parse_index(&rest[close + 1..])?;
                Some(Segment { name, index })
            } else {
                match s.find('[') {
                    Some(open) => Some(Segment {
                        name: s[..open].to_owned(),
                        index: parse_index(&s[open..])?,
                    }),
                    None => Some(Segment {
                        name: s,
                        index: None,
                    }),
                }
            }
        })
        .collect()
}

/// `""` → no index, `"[3]"` → 3; anything else is not a path we know.
fn parse_index(text: &str) -> Option<Option<usize>> {
    if text.is_empty() {
        return Some(None);
    }
    let digits = text.strip_prefix('[')?.strip_suffix(']')?;
    digits.parse().ok().filter(|i| *i >= 1).map(Some)
}

/// Whether the document key `written` is the path key `wanted`. Inside
/// `[tolerances]` parameter names are compared as parameters, so
/// `" link_length[1]"` is found as `link_length[1]`.
fn same_key(parent: Option<&str>, written: &str, wanted: &str) -> bool {
    if written == wanted {
        return true;
    }
    parent == Some("tolerances")
        && matches!((Param::parse(written), Param::parse(wanted)), (Ok(a), Ok(b)) if a == b)
}

/// Span of the key named by a dotted path such as `monte_carlo.positions`,
/// `factor[2].low`, `geometry.link_length[2]` or `tolerances."link_length[1]"`:
/// the key itself, or the array element for an indexed key when the value is
/// an array (a per-chain number written once points at its key). `None` when
/// the key is not in the document (it took its default).
pub(crate) fn locate(root: &DeTable<'_>, path: &str) -> Option<Range<usize>> {
    let segments = segments(path)?;
    let mut table = root;
    let mut parent: Option<&str> = None;
    let mut found = None;
    for (n, seg) in segments.iter().enumerate() {
        let last = n + 1 == segments.len();
        let (key, value) = table
            .iter()
            .find(|(k, _)| same_key(parent, k.get_ref(), &seg.name))?;
        let mut span = key.span();
        let mut value = value;
        if let Some(i) = seg.index
            && let DeValue::Array(a) = value.get_ref()
        {
            let Some(element) = a.get(i - 1) else {
                return Some(span);
            };
            value = element;
            if last || !matches!(element.get_ref(), DeValue::Table(_)) {
                span = element.span();
            }
        }
        found = Some(span);
        if last {
            break;
        }
        match value.get_ref() {
            DeValue::Table(t) => {
                table = t;
                parent = Some(&seg.name);
            }
            _ => return None,
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_is_one_based_in_characters() {
        let text = "a = 1\nµ = \"x\"\n";
        assert_eq!(line_col(text, 0), (1, 1, "a = 1"));
        let at = text.find('=').unwrap();
        assert_eq!(line_col(text, at).0, 1);
        let at = text.rfind('=').unwrap();
        assert_eq!(line_col(text, at), (2, 3, "µ = \"x\""));
        assert_eq!(line_col(text, text.len()).0, 3);
    }

    #[test]
    fn paths_locate_keys_and_back() {
        let text = "x = 1\n[geometry]\nlink_length = [1, 2, 3]\n\
                    [tolerances]\n\"link_length[1]\" = 0.1\n\
                    [[factor]]\nname = \"a\"\n[[factor]]\nname = \"b\"\nlow = 2\n";
        let root = DeTable::parse(text).unwrap();
        let root = root.get_ref();
        let at = |path: &str| {
            let span = locate(root, path).unwrap_or_else(|| panic!("{path}"));
            line_col(text, span.start)
        };
        assert_eq!(at("x").0, 1);
        assert_eq!(
            at("geometry.link_length[2]"),
            (3, 19, "link_length = [1, 2, 3]")
        );
        assert_eq!(at("geometry.link_length").1, 1);
        assert_eq!(at("tolerances.\"link_length[1]\"").0, 5);
        assert_eq!(at("factor[2].low").0, 10);
        assert_eq!(at("factor[2].name").0, 9);
        assert_eq!(at("factor[1].name").0, 7);
        assert!(locate(root, "geometry.rail_angle").is_none());
        assert!(locate(root, "factor[1].low").is_none());

        let low = locate(root, "factor[2].low").unwrap().start;
        assert_eq!(path_at(root, low).as_deref(), Some("factor[2].low"));
        let el = locate(root, "geometry.link_length[2]").unwrap().start;
        assert_eq!(
            path_at(root, el).as_deref(),
            Some("geometry.link_length[2]")
        );
        let t = locate(root, "tolerances.\"link_length[1]\"").unwrap().start;
        assert_eq!(
            path_at(root, t).as_deref(),
            Some("tolerances.\"link_length[1]\"")
        );
    }
}
