//! The keymap's own tests, and the reference's key table they check.

use super::*;
use Context::{
    Allocation, Analysis, Anywhere, Calibration, Checks, Confirm, Help, Log, Map, Normal, Prompt,
    Sobol,
};
use Key::{Char, Code, Ctrl};

/// The reference's key table (Markdown): one line per [`Row`], single
/// characters and ranges such as `1-9` in backticks. Only the reference's test
/// needs it; its failure prints the table to paste.
pub fn markdown_table() -> String {
    let mut out = String::from("| key | action |\n|---|---|\n");
    for row in KEYMAP {
        let keys: Vec<String> = row
            .keys
            .split(' ')
            .map(|t| {
                if is_key_token(t) {
                    format!("`{t}`")
                } else {
                    t.to_string()
                }
            })
            .collect();
        out.push_str(&format!("| {} | {} |\n", keys.join(" "), row.what));
    }
    out
}

/// A single character other than the separator `/`, or a range `1-9`.
fn is_key_token(t: &str) -> bool {
    let chars: Vec<char> = t.chars().collect();
    matches!(chars.as_slice(), [c] if *c != '/') || matches!(chars.as_slice(), [_, '-', _])
}

fn all_contexts() -> Vec<Context> {
    let mut all = anywhere();
    all.extend([
        Prompt,
        Confirm,
        Help,
        Anywhere,
        Checks,
        Analysis,
        Map,
        Allocation,
        Calibration,
        Sobol,
        Log,
    ]);
    all
}

fn event(key: Key) -> KeyEvent {
    match key {
        Char(c) => KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE),
        Ctrl(c) => KeyEvent::new(KeyCode::Char(c), KeyModifiers::CONTROL),
        Code(code) => KeyEvent::new(code, KeyModifiers::NONE),
    }
}

#[test]
fn no_key_is_bound_twice_in_a_context() {
    let all: Vec<&Binding> = bindings().collect();
    for (i, a) in all.iter().enumerate() {
        for b in &all[i + 1..] {
            assert!(
                !(a.context == b.context && a.key.matches(&event(b.key))),
                "{a:?} and {b:?}"
            );
        }
    }
}

#[test]
fn every_binding_is_what_its_context_dispatches() {
    for b in bindings() {
        let contexts: Vec<Context> = match b.context {
            Context::Pane(p) => normal(p).to_vec(),
            c => vec![c],
        };
        assert_eq!(action(&contexts, &event(b.key)), Some(b.action), "{b:?}");
    }
    for c in all_contexts() {
        assert_eq!(action(&[c], &event(Char('Q'))), None);
    }
}

#[test]
fn the_keys_a_label_names_are_bound_in_its_row() {
    for row in KEYMAP {
        for t in row.keys.split(' ').filter(|t| is_key_token(t)) {
            let chars: Vec<char> = t.chars().collect();
            let wanted: Vec<char> = match chars.as_slice() {
                [c] => vec![*c],
                [a, '-', b] => (*a..=*b).collect(),
                _ => unreachable!("is_key_token"),
            };
            for c in wanted {
                assert!(
                    row.bindings.iter().any(|b| b.key == Char(c)),
                    "`{c}` of {:?} is not bound in its row",
                    row.keys
                );
            }
        }
    }
}

#[test]
fn modifiers_distinguish_keys() {
    let ctrl_q = KeyEvent::new(KeyCode::Char('q'), KeyModifiers::CONTROL);
    assert_eq!(action(&[Normal], &ctrl_q), None);
    let shift_g = KeyEvent::new(KeyCode::Char('G'), KeyModifiers::SHIFT);
    assert_eq!(action(&[Normal], &shift_g), Some(A::Last));
    let shift_tab = KeyEvent::new(KeyCode::BackTab, KeyModifiers::SHIFT);
    assert_eq!(action(&[Normal], &shift_tab), Some(A::PrevPane));
    // a pane's keys come first, and only in that pane
    let enter = event(Code(KeyCode::Enter));
    assert_eq!(action(&normal(Pane::Setup), &enter), Some(A::Edit));
    assert_eq!(action(&normal(Pane::Configs), &enter), Some(A::Choose));
    assert_eq!(action(&normal(Pane::Pareto), &enter), None);
    assert_eq!(action(&normal(Pane::Pareto), &event(Char('a'))), None);
}

#[test]
fn hints_name_the_bound_keys() {
    assert_eq!(
        hints(&anywhere(), NORMAL_HINTS),
        "? help · q quit · r run · x cancel · Tab pane · Enter edit · [ ] response · \
         s stat · c choose · e export · w write"
    );
    assert_eq!(
        hints(&[Prompt], EDIT_HINTS),
        "Enter confirm · Esc cancel · Ctrl-U clear"
    );
    assert_eq!(normal_key(A::Export), "e");
    assert_eq!(normal_key(A::AddFactor), "a");
}

/// `DELTATOL_BLESS=1 cargo test --lib the_reference_key_table` writes
/// the keymap's table into docs/REFERENCE.md (in place of the table
/// that starts with `| key | action |` and ends at the next blank line).
#[test]
fn the_reference_key_table_is_the_keymap() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/REFERENCE.md");
    let reference = std::fs::read_to_string(path).expect("docs/REFERENCE.md");
    let table = markdown_table();
    assert_eq!(
        reference.matches("| key | action |").count(),
        1,
        "one key table"
    );
    if std::env::var_os("DELTATOL_BLESS").is_some() {
        let begin = reference.find("| key | action |").expect("the table");
        let end = reference[begin..]
            .find("\n\n")
            .map_or(reference.len(), |e| begin + e + 1);
        let blessed = format!("{}{table}{}", &reference[..begin], &reference[end..]);
        std::fs::write(path, blessed).expect("docs/REFERENCE.md written");
        return;
    }
    assert!(
        reference.contains(&table),
        "docs/REFERENCE.md's key table is not the keymap's: run \
         `DELTATOL_BLESS=1 cargo test --lib the_reference_key_table`, or replace it with:\n\n{table}"
    );
}
