//! Positions in a preset text: byte offsets to 1-based line:column, the key
//! path at an offset (for toml errors), the span of a typed [`KeyPath`] (for
//! [`crate::study::InvalidStudy`]), and the formatting of a located error.

use std::borrow::Cow;
use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::study::{Factor, FactorKey, KeyPath, Param, Segment, Study, StudyKey};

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

/// `<origin>:<line>:<col>: <key>: <message>` plus one line of source
/// context and a caret; without a span, `<origin>: <key>: <message>`.
pub(crate) fn format_error(
    origin: &str,
    text: &str,
    span: Option<Range<usize>>,
    key: Option<&KeyPath>,
    message: &str,
) -> String {
    let key = match key {
        Some(k) if !k.is_root() => format!("{}: ", k.quoted()),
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

/// The top-level key of `[tolerances]` (its children are parameters).
fn tolerances_key() -> Cow<'static, str> {
    key_of(StudyKey::Tolerances)
}

fn key_of(key: StudyKey) -> Cow<'static, str> {
    match KeyPath::of::<Study>(key).segments().first() {
        Some(Segment::Key(k)) => k.clone(),
        _ => Cow::Borrowed(""),
    }
}

/// `path` followed by the document key `key`: a parameter under
/// `[tolerances]`, else a plain key.
fn child(path: &KeyPath, key: &str) -> KeyPath {
    let in_tolerances = matches!(path.segments(), [Segment::Key(k)] if *k == tolerances_key());
    match Param::parse(key) {
        Ok(p) if in_tolerances => path.param(p),
        _ => path.key(key.to_owned()),
    }
}

/// An array element's label in messages: a table's `name` (a factor's),
/// as `Factor::label` gives it.
fn label(element: &Spanned<DeValue<'_>>) -> Option<String> {
    let DeValue::Table(t) = element.get_ref() else {
        return None;
    };
    let name_key = KeyPath::of::<Factor>(FactorKey::Name);
    let [Segment::Key(name_key)] = name_key.segments() else {
        return None;
    };
    t.iter()
        .find(|(k, _)| k.get_ref() == name_key)
        .and_then(|(_, v)| match v.get_ref() {
            DeValue::String(s) if !s.trim().is_empty() => Some(s.to_string()),
            _ => None,
        })
}

/// The key path of the innermost key or value whose span contains `offset`.
pub(crate) fn path_at(root: &DeTable<'_>, offset: usize) -> Option<KeyPath> {
    fn in_value(path: &KeyPath, value: &Spanned<DeValue<'_>>, offset: usize) -> Option<KeyPath> {
        match value.get_ref() {
            DeValue::Table(t) => in_table(path, t, offset),
            DeValue::Array(a) => a.iter().enumerate().find_map(|(i, e)| {
                let element = path.element(i, label(e).as_deref());
                in_value(&element, e, offset)
                    .or_else(|| contains(&e.span(), offset).then_some(element))
            }),
            _ => None,
        }
    }
    fn in_table(path: &KeyPath, table: &DeTable<'_>, offset: usize) -> Option<KeyPath> {
        // Children first: the innermost match wins.
        for (k, v) in table.iter() {
            if let Some(p) = in_value(&child(path, k.get_ref()), v, offset) {
                return Some(p);
            }
        }
        table
            .iter()
            .find(|(k, v)| contains(&k.span(), offset) || contains(&v.span(), offset))
            .map(|(k, _)| child(path, k.get_ref()))
    }
    in_table(&KeyPath::root(), root, offset)
}

/// For a syntax error at `offset`: the path of the last key that starts
/// before it on the same line (`samples = = 1` names `monte_carlo.samples`).
pub(crate) fn key_on_line(root: &DeTable<'_>, text: &str, offset: usize) -> Option<KeyPath> {
    fn walk(path: &KeyPath, table: &DeTable<'_>, out: &mut Vec<(KeyPath, usize)>) {
        for (k, v) in table.iter() {
            let p = child(path, k.get_ref());
            out.push((p.clone(), k.span().start));
            match v.get_ref() {
                DeValue::Table(t) => walk(&p, t, out),
                DeValue::Array(a) => {
                    for (i, e) in a.iter().enumerate() {
                        if let DeValue::Table(t) = e.get_ref() {
                            walk(&p.element(i, label(e).as_deref()), t, out);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let mut keys = Vec::new();
    walk(&KeyPath::root(), root, &mut keys);
    let line_start = text
        .get(..offset)
        .and_then(|t| t.rfind('\n'))
        .map_or(0, |i| i + 1);
    keys.into_iter()
        .filter(|(_, start)| (line_start..=offset).contains(start))
        .max_by_key(|(_, start)| *start)
        .map(|(path, _)| path)
}

/// The entry of `table` that a key segment names. Inside `[tolerances]`
/// parameter names are compared as parameters, so `" link_length[1]"` is
/// found as `link_length[1]`.
fn entry<'t, 'i>(
    table: &'t DeTable<'i>,
    segment: &Segment,
) -> Option<(&'t Spanned<Cow<'i, str>>, &'t Spanned<DeValue<'i>>)> {
    table.iter().find(|(k, _)| match segment {
        Segment::Key(key) => k.get_ref() == key,
        Segment::Param(p) => Param::parse(k.get_ref()).is_ok_and(|q| q == *p),
        Segment::Element { .. } => false,
    })
}

/// Span of the key `path` names: the key itself, or the array element for
/// an element segment when the value is an array (a per-chain number
/// written once points at its key). A key that is not in the document (it
/// took its default) is located at its nearest ancestor that is, e.g. its
/// table's header; `None` when not even the first segment is there.
pub(crate) fn locate(root: &DeTable<'_>, path: &KeyPath) -> Option<Range<usize>> {
    let segments = path.segments();
    let mut value: Option<&Spanned<DeValue<'_>>> = None;
    let mut found = None;
    for (n, segment) in segments.iter().enumerate() {
        let last = n + 1 == segments.len();
        match segment {
            Segment::Element { index, .. } => {
                let Some(DeValue::Array(a)) = value.map(Spanned::get_ref) else {
                    // A per-chain number written once: its key.
                    return found;
                };
                let Some(element) = a.get(*index) else {
                    return found;
                };
                if last || !matches!(element.get_ref(), DeValue::Table(_)) {
                    found = Some(element.span());
                }
                value = Some(element);
            }
            _ => {
                let table = match value.map(Spanned::get_ref) {
                    None => root,
                    Some(DeValue::Table(t)) => t,
                    Some(_) => return None,
                };
                let Some((key, v)) = entry(table, segment) else {
                    return found;
                };
                found = Some(key.span());
                value = Some(v);
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{GeometryKey, Study};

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
        let text = "name = 1\n[geometry]\nlink_length = [1, 2, 3]\n\
                    [tolerances]\n\"link_length[1]\" = 0.1\n\
                    [[factor]]\nname = \"a\"\n[[factor]]\nname = \"b\"\nlow = 2\n";
        let root = DeTable::parse(text).unwrap();
        let root = root.get_ref();
        let at = |path: &KeyPath| {
            let span = locate(root, path).unwrap_or_else(|| panic!("{path}"));
            line_col(text, span.start)
        };
        let link = KeyPath::of::<Study>(StudyKey::Geometry(GeometryKey::LinkLength));
        let factor = |i: usize, label: &str, key| {
            KeyPath::of::<Study>(StudyKey::Factors)
                .element(i, Some(label))
                .then::<Factor>(key)
        };
        let tolerance =
            KeyPath::of::<Study>(StudyKey::Tolerances).param(Param::LinkLength(Some(0)));
        assert_eq!(at(&KeyPath::of::<Study>(StudyKey::Name)).0, 1);
        assert_eq!(
            at(&link.element(1, None)),
            (3, 19, "link_length = [1, 2, 3]")
        );
        assert_eq!(at(&link).1, 1);
        assert_eq!(at(&tolerance).0, 5);
        assert_eq!(at(&factor(1, "b", FactorKey::Low)).0, 10);
        assert_eq!(at(&factor(1, "b", FactorKey::Name)).0, 9);
        assert_eq!(at(&factor(0, "a", FactorKey::Name)).0, 7);
        // a key that took its default: its table
        let angle = KeyPath::of::<Study>(StudyKey::Geometry(GeometryKey::RailAngle));
        assert_eq!(at(&angle).0, 2);
        assert_eq!(at(&factor(0, "a", FactorKey::Low)).0, 6);
        assert!(locate(root, &KeyPath::of::<Study>(StudyKey::Description)).is_none());

        let low = locate(root, &factor(1, "b", FactorKey::Low)).unwrap().start;
        assert_eq!(path_at(root, low), Some(factor(1, "b", FactorKey::Low)));
        assert_eq!(path_at(root, low).unwrap().quoted(), "factor b: `low`");
        let el = locate(root, &link.element(1, None)).unwrap().start;
        assert_eq!(path_at(root, el), Some(link.element(1, None)));
        let t = locate(root, &tolerance).unwrap().start;
        assert_eq!(path_at(root, t), Some(tolerance.clone()));
        assert_eq!(tolerance.quoted(), "`tolerances.\"link_length[1]\"`");
    }
}
