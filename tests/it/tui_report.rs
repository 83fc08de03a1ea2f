//! The explorer's `H`: the HTML design report of the results on screen,
//! written where the prompt says, with the results so far.

use crate::support;

use crate::support::tui::feed;
use crossterm::event::KeyCode;
use deltatol::tui::app::{App, Command, Mode};
use deltatol::tui::event::{Event, WriteKind};
use deltatol::tui::runtime::write_file;
use scraper::{Html, Selector};
use support::tui::{app_with_results, chars, ctrl, key, study};

/// Types `path` into the open prompt, presses Enter and writes what the
/// app asks for as the runtime does; the number of files written.
fn write_to(app: &mut App, path: &std::path::Path) -> usize {
    let mut ev = vec![ctrl('u')];
    ev.extend(chars(path.to_str().unwrap()));
    ev.push(key(KeyCode::Enter));
    let mut n = 0;
    for c in feed(app, ev) {
        if let Command::Write {
            kind,
            path,
            contents,
            overwrite,
        } = c
        {
            let outcome = write_file(&path, &contents, overwrite);
            n += 1;
            let _ = app.update(Event::Written {
                kind,
                path,
                outcome,
            });
        }
    }
    n
}

#[test]
fn h_writes_the_report_of_the_results_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let s = study(3);
    // round 2 of 4: the run is still going
    let mut app = app_with_results(s.clone(), 2, 4);
    feed(&mut app, chars("H"));
    match &app.mode {
        Mode::Prompt { kind, buffer } => {
            assert_eq!(*kind, WriteKind::Report);
            assert_eq!(buffer, "fixture-report.html");
        }
        m => panic!("path prompt expected, got {m:?}"),
    }
    let path = dir.path().join("review.html");
    assert_eq!(write_to(&mut app, &path), 1);
    let (_, message) = app.message.clone().unwrap();
    assert!(message.contains("wrote the HTML report to"), "{message}");
    assert!(message.contains("partial results"), "{message}");

    let page = std::fs::read_to_string(&path).expect("the report is written");
    let doc = Html::parse_document(&page);
    // one row per configuration, labelled as the study labels them
    let rows = Selector::parse("table.configs tbody tr").unwrap();
    let labels: Vec<String> = doc
        .select(&rows)
        .map(|r| {
            r.select(&Selector::parse("td").unwrap())
                .nth(1)
                .map(|c| c.text().collect::<String>())
                .unwrap_or_default()
        })
        .collect();
    let mut expected = s.labels();
    let mut got = labels.clone();
    expected.sort();
    got.sort();
    assert_eq!(got, expected, "{labels:?}");
    assert!(page.contains("<strong>in progress</strong>"), "manifest");
    assert!(
        page.contains("deltatol report fixture --html FILE"),
        "says how to get the map"
    );
    // every figure is an SVG that parses as XML
    let svg = Selector::parse("figure svg").unwrap();
    let figures: Vec<_> = doc.select(&svg).collect();
    assert!(!figures.is_empty());
    for f in figures {
        roxmltree::Document::parse(&f.html()).expect("the figure is XML");
    }
}

#[test]
fn h_before_a_run_says_to_run_first() {
    let mut app = App::new(study(2), "fixture", true);
    let cmds = feed(&mut app, chars("H"));
    assert!(cmds.is_empty());
    assert_eq!(app.mode, Mode::Normal);
    let (_, m) = app.message.clone().unwrap();
    assert!(m.contains("run first"), "{m}");
}
