//! The mechanism on the shapes the next settings need: an optional inline
//! table nested in a section, optional values without a default, and a
//! list of labelled tables.

use super::{Def, Fill, KeyPath, Rule, Table, Value, key_table, settings_table};
use crate::study::Response;

settings_table! {
    /// `until = { … }`: stop when the statistic is known well enough.
    pub struct Until / UntilKey {
        /// The response watched.
        Response => response: Response = Response::Et, Def::required("response");
        /// Half-width of its confidence interval.
        ToleranceUm => tolerance_um: f64 = 1.0,
            Def::optional("tolerance_um").rule(Rule::POSITIVE).tui("until ± µm");
    }
}

settings_table! {
    /// A section with a nested optional table.
    pub struct Section / SectionKey {
        /// Trials.
        Samples => samples: u32 = 10, Def::required("samples").rule(Rule::at_least(1.0)).tui("samples");
        /// An optional limit without a default.
        MaxSamples => max_samples: Option<u64> = None, Def::optional("max_samples").tui("max");
        /// Stop early.
        Until(UntilKey) => until: Option<Until> = None, Def::optional("until").inline();
    }
}

fn read(text: &str) -> Result<Section, String> {
    toml::from_str::<Section>(text).map_err(|e| e.to_string())
}

fn write(s: &Section) -> String {
    let mut doc = toml_edit::DocumentMut::new();
    s.write_fields(
        doc.as_table_mut(),
        Fill {
            inline: false,
            fresh: true,
        },
    );
    doc.to_string()
}

#[test]
fn nested_optional_tables_read_default_and_refuse() {
    let s = read("samples = 3").unwrap();
    assert_eq!((s.samples, s.max_samples, &s.until), (3, None, &None));
    let s = read("samples = 3\nmax_samples = 9\nuntil = { response = \"ex\" }").unwrap();
    assert_eq!(s.max_samples, Some(9));
    let until = s.until.as_ref().unwrap();
    assert_eq!((until.response, until.tolerance_um), (Response::Ex, 1.0));
    assert!(
        read("until = { response = \"ex\" }")
            .unwrap_err()
            .contains("missing field `samples`")
    );
    assert!(
        read("samples = 1\nuntil = {}")
            .unwrap_err()
            .contains("missing field `response`")
    );
    assert!(
        read("samples = 1\nuntil = { response = \"ex\", tol = 1 }")
            .unwrap_err()
            .contains("unknown field `tol`")
    );
}

#[test]
fn nested_optional_tables_write_inline_and_read_back() {
    let mut s = read("samples = 3").unwrap();
    assert_eq!(write(&s), "samples = 3\n");
    s.until = Some(Until {
        response: Response::Roll,
        tolerance_um: 0.5,
    });
    s.max_samples = Some(100);
    let text = write(&s);
    assert_eq!(
        text,
        "samples = 3\nmax_samples = 100\nuntil = { response = \"roll\", tolerance_um = 0.5 }\n"
    );
    assert_eq!(read(&text).unwrap(), s);
}

#[test]
fn nested_rules_name_the_nested_key() {
    let s = Section {
        until: Some(Until {
            response: Response::Ex,
            tolerance_um: 0.0,
        }),
        ..Section::default()
    };
    let e = s
        .check(&Def::required(""), &KeyPath::root().key("monte_carlo"))
        .unwrap_err();
    assert_eq!(e.key.to_string(), "monte_carlo.until.tolerance_um");
    assert!(e.message.contains("> 0"), "{e}");
}

#[test]
fn nested_settings_are_explorer_cells() {
    let leaves = Section::leaves();
    assert_eq!(
        leaves,
        [
            SectionKey::Samples,
            SectionKey::MaxSamples,
            SectionKey::Until(UntilKey::Response),
            SectionKey::Until(UntilKey::ToleranceUm),
        ]
    );
    let mut s = Section::default();
    let tol = SectionKey::Until(UntilKey::ToleranceUm);
    assert!(s.cell(tol).is_none(), "no table yet");
    // Editing a setting of an absent optional table creates it.
    s.cell_mut(tol).unwrap().set_text(0, "2.5").unwrap();
    assert_eq!(s.until.as_ref().map(|u| u.tolerance_um), Some(2.5));
    let mut defs = Vec::new();
    Section::defs_to(tol, &mut defs);
    assert_eq!(
        defs.iter().map(|d| d.key).collect::<Vec<_>>(),
        ["until", "tolerance_um"]
    );
    assert_eq!(defs[1].tui, Some("until ± µm"));
    assert_eq!(
        KeyPath::of::<Section>(tol).to_string(),
        "until.tolerance_um"
    );
}

#[test]
fn nested_settings_are_in_the_key_table() {
    let table = key_table::<Section>();
    assert!(table.contains("| `until.tolerance_um` | number | `1.0` | > 0 | Half-width of its confidence interval. |"), "{table}");
    assert!(
        table.contains("| `max_samples` | integer | none |"),
        "{table}"
    );
}
