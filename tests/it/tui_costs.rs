//! Costs and grades are editable (issue 26, item 5): the allocation's
//! settings of every factor (`cost` a, b, k; `grades`; `grade_costs`;
//! `min`, `max`) are rows of the setup pane, edited like every other cell,
//! refused with the key named, and undone bit for bit; an edited cost
//! changes what `O` allocates. Fixed tolerances of one parameter on the
//! three chains take one line.

use crate::support;

use std::sync::Arc;

use crate::support::tui::{feed, goto};
use crate::tui_allocation::{allocation_of, study};
use crossterm::event::KeyCode;
use deltatol::optimize::Allocation;
use deltatol::study::{FactorKey, GradeSystem, ReciprocalKey};
use deltatol::tui::app::{App, Command, Mode};
use deltatol::tui::event::Event;
use deltatol::tui::setup_fields::{self as fields, Field};
use support::tui::{chars, ctrl, key, pane_lines, screen};

/// Replaces the cell's text with `text` and presses Enter.
fn edit(app: &mut App, field: Field, text: &str) -> Vec<Command> {
    goto(app, field);
    let mut ev = vec![key(KeyCode::Enter), ctrl('u')];
    ev.extend(chars(text));
    ev.push(key(KeyCode::Enter));
    feed(app, ev)
}

fn message(app: &App) -> String {
    app.message.clone().map(|(_, m)| m).unwrap_or_default()
}

/// The allocation `O` asks for, worked out as the runtime would.
fn allocate_in(app: &mut App) -> Arc<Allocation> {
    let cmds = feed(app, chars("O"));
    let (job, asked) = match cmds.as_slice() {
        [Command::Optimize { job, study }] => (*job, (**study).clone()),
        other => panic!("{other:?}"),
    };
    assert_eq!(asked, app.session.study, "the edited study is allocated");
    let answer = allocation_of(&asked);
    app.update(Event::Allocation {
        job,
        result: Ok(Arc::clone(&answer)),
    });
    app.update(key(KeyCode::Esc));
    answer
}

const B: FactorKey = FactorKey::Cost(ReciprocalKey::B);

#[test]
fn the_setup_pane_shows_every_factors_costs() {
    let app = App::new(study(), "costed.toml", true);
    let rows = app.setup_rows();
    let title = rows
        .iter()
        .find(|r| r.section && r.label.starts_with("Costs"))
        .expect("a Costs section");
    assert!(title.label.contains("a + b/t^k"), "{}", title.label);
    let s = &app.session.study;
    for (field, text) in [
        (Field::FactorCost(0, FactorKey::Cost(ReciprocalKey::A)), "1"),
        (Field::FactorCost(0, B), "0.05"),
        (Field::FactorCost(0, FactorKey::Cost(ReciprocalKey::K)), "1"),
        (Field::FactorCost(0, FactorKey::Grades), ""),
        (Field::FactorCost(1, FactorKey::Grades), "iso286"),
        (
            Field::FactorCost(1, FactorKey::GradeCosts),
            "5 4 3 2.5 2 1.5 1.2 1",
        ),
        (Field::FactorCost(1, FactorKey::Min), ""),
        (Field::FactorCost(1, FactorKey::Max), ""),
    ] {
        assert_eq!(fields::text(s, field), text, "{field:?}");
    }
    // on screen, with their column titles, at 100 columns
    let mut app = app;
    goto(&mut app, Field::FactorCost(1, FactorKey::Max));
    let lines = pane_lines(&screen(&app, 100, 32), "Setup");
    let text = lines.join("\n");
    assert!(
        lines
            .iter()
            .any(|l| l.contains("a") && l.contains("grades") && l.contains("max")),
        "{text}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("l1") && l.contains("0.05")),
        "{text}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("Rp") && l.contains("iso286") && l.contains("5 4 3")),
        "{text}"
    );
}

#[test]
fn an_edited_cost_changes_the_allocation_and_undo_restores_it_bit_for_bit() {
    let s = study();
    let mut app = App::new(s.clone(), "costed.toml", true);
    let before = allocate_in(&mut app);

    // the rods become 100 times dearer to hold tight
    edit(&mut app, Field::FactorCost(0, B), "5");
    assert_eq!(app.session.study.factors[0].cost.clone().unwrap().b, 5.0);
    let m = message(&app);
    assert!(
        m.contains("factor l1 cost.b: 5") && m.contains("z undoes"),
        "{m}"
    );
    assert!(app.session.unsaved());
    let dearer = allocate_in(&mut app);
    assert_ne!(
        dearer.total_cost.to_bits(),
        before.total_cost.to_bits(),
        "the allocation prices the edited cost"
    );

    // z: the study before the edit, the same bits and the same TOML
    feed(&mut app, chars("z"));
    assert_eq!(app.session.study, s);
    assert_eq!(format!("{:?}", app.session.study), format!("{s:?}"));
    assert_eq!(
        deltatol::preset::to_toml(&app.session.study, ""),
        deltatol::preset::to_toml(&s, "")
    );
    let again = allocate_in(&mut app);
    assert_eq!(again.total_cost.to_bits(), before.total_cost.to_bits());
    assert_eq!(
        format!("{:?}", again.factors),
        format!("{:?}", before.factors)
    );
    // Z: the edit again
    feed(&mut app, chars("Z"));
    assert_eq!(app.session.study.factors[0].cost.clone().unwrap().b, 5.0);
}

#[test]
fn grades_min_max_and_the_cost_model_are_set_and_unset_in_cells() {
    let mut app = App::new(study(), "costed.toml", true);
    // min and max: typed, and unset by an empty text
    edit(&mut app, Field::FactorCost(0, FactorKey::Min), "0.02");
    edit(&mut app, Field::FactorCost(0, FactorKey::Max), "0.08");
    assert_eq!(app.session.study.factors[0].min, Some(0.02));
    assert_eq!(app.session.study.factors[0].max, Some(0.08));
    edit(&mut app, Field::FactorCost(0, FactorKey::Max), "");
    assert_eq!(app.session.study.factors[0].max, None);
    // grades: Enter cycles none → iso286 → none
    goto(&mut app, Field::FactorCost(0, FactorKey::Grades));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(
        app.session.study.factors[0].grades,
        Some(GradeSystem::Iso286)
    );
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(app.session.study.factors[0].grades, None);
    // grade costs, typed as a list
    edit(
        &mut app,
        Field::FactorCost(1, FactorKey::GradeCosts),
        "9, 8 7 6 5 4 3 2",
    );
    assert_eq!(
        app.session.study.factors[1].grade_costs.as_ref().unwrap().0,
        [9.0, 8.0, 7.0, 6.0, 5.0, 4.0, 3.0, 2.0]
    );
    // the cost model: unset by an empty a, b or k (not while a search
    // range needs it), set again by typing one
    edit(&mut app, Field::FactorCost(0, B), "");
    assert!(
        matches!(&app.mode, Mode::Edit { error: Some(e), .. }
            if e.contains("factor l1: `min`: a search range needs a cost")),
        "{:?}",
        app.mode
    );
    feed(&mut app, vec![key(KeyCode::Esc)]);
    edit(&mut app, Field::FactorCost(0, FactorKey::Min), "");
    edit(&mut app, Field::FactorCost(0, B), "");
    assert_eq!(app.session.study.factors[0].cost, None);
    edit(&mut app, Field::FactorCost(0, B), "0.5");
    let c = app.session.study.factors[0].cost.clone().unwrap();
    assert_eq!((c.a, c.b, c.k), (0.0, 0.5, 1.0));
}

#[test]
fn a_refused_cost_edit_names_the_key_and_keeps_the_old_value() {
    let s = study();
    let mut app = App::new(s.clone(), "costed.toml", true);
    for (field, text, wanted) in [
        (
            Field::FactorCost(0, FactorKey::Min),
            "0.5",
            "factor l1: `min`: the search range is empty",
        ),
        (
            Field::FactorCost(1, FactorKey::GradeCosts),
            "5 4 3",
            "factor Rp: `grade_costs`: needs 8 costs",
        ),
        (
            Field::FactorCost(1, FactorKey::GradeCosts),
            "1 2 3 4 5 6 7 8",
            "factor Rp: `grade_costs`: must not increase",
        ),
        (
            Field::FactorCost(0, FactorKey::Cost(ReciprocalKey::K)),
            "x",
            "factor l1: `cost.k`: `x` is not a number",
        ),
        (
            Field::FactorCost(0, FactorKey::Cost(ReciprocalKey::A)),
            "-1",
            "factor l1: `cost.a`: must be a finite number ≥ 0",
        ),
    ] {
        edit(&mut app, field, text);
        match &app.mode {
            Mode::Edit { error: Some(e), .. } => assert!(e.contains(wanted), "{text:?}: {e}"),
            m => panic!("{text:?}: refusal expected, got {m:?}"),
        }
        feed(&mut app, vec![key(KeyCode::Esc)]);
        assert_eq!(app.session.study, s, "{text:?}: the old value is kept");
    }
}

/// `wrist`'s fixed tolerances: the three rods, then three parameters.
fn tolerance_lines(w: u16, h: u16) -> Vec<String> {
    let mut app = App::new(deltatol::preset::load("wrist").unwrap(), "wrist", true);
    goto(&mut app, Field::ToleranceWidth(0));
    pane_lines(&screen(&app, w, h), "Setup")
}

#[test]
fn fixed_tolerances_of_the_three_chains_take_one_line_at_100_and_160_columns() {
    for (w, h) in [(100, 32), (160, 48)] {
        let lines = tolerance_lines(w, h);
        let text = lines.join("\n");
        assert!(!text.contains("link_length…"), "{w}:\n{text}");
        let section: Vec<&String> = lines
            .iter()
            .skip_while(|l| !l.starts_with("Fixed tolerances"))
            .take_while(|l| !l.starts_with("Monte Carlo"))
            .collect();
        assert_eq!(section.len(), 5, "{w}:\n{text}");
        let rods: Vec<&String> = section
            .iter()
            .copied()
            .filter(|l| l.contains("link_length"))
            .collect();
        assert_eq!(rods.len(), 1, "{w}:\n{text}");
        let words: Vec<&str> = rods[0].split_whitespace().collect();
        assert_eq!(
            &words[..7],
            ["link_length", "1", "2", "3", "0.01", "0.01", "0.01"],
            "{w}: {}",
            rods[0]
        );
        for p in ["platform_radius", "rail_radius", "wrist_offset"] {
            assert!(
                lines.iter().any(|l| l.starts_with(p)),
                "{w}: {p} whole:\n{text}"
            );
        }
        if w == 160 {
            assert!(rods[0].contains("uniform"), "{}", rods[0]);
        }
    }
    // each chain's cell is its own tolerance: an edit changes that one
    let mut app = App::new(deltatol::preset::load("wrist").unwrap(), "wrist", true);
    edit(&mut app, Field::ToleranceWidth(1), "0.03");
    let t = &app.session.study.tolerances;
    assert_eq!(
        [t[0].half_width, t[1].half_width, t[2].half_width],
        [0.01, 0.03, 0.01]
    );
    let m = message(&app);
    assert!(m.contains("link_length[2]"), "{m}");
}

/// The setup pane at 80×24 with the cursor on `field`, in UTF-8 and ASCII.
fn both_at_80x24(mut app: App, field: Field) -> (String, String) {
    goto(&mut app, field);
    app.ascii = false;
    let utf8 = screen(&app, 80, 24);
    app.ascii = true;
    let ascii = screen(&app, 80, 24);
    assert!(ascii.is_ascii(), "{ascii}");
    (utf8, ascii)
}

#[test]
fn the_costs_and_the_tolerance_rows_at_80x24_in_utf8_and_ascii() {
    let costed = deltatol::preset::load("examples/thesis-costs.toml").unwrap();
    let (utf8, ascii) = both_at_80x24(
        App::new(costed, "thesis-costs.toml", true),
        Field::FactorCost(3, FactorKey::GradeCosts),
    );
    // unset settings are a dash, `--` in ASCII, and the columns still align
    assert!(utf8.contains("iso286") && utf8.contains('—'), "{utf8}");
    assert!(ascii.contains("iso286") && ascii.contains("--"), "{ascii}");
    insta::assert_snapshot!("costs_utf8_80x24", utf8);
    insta::assert_snapshot!("costs_ascii_80x24", ascii);
    let wrist = deltatol::preset::load("wrist").unwrap();
    let (utf8, ascii) = both_at_80x24(App::new(wrist, "wrist", true), Field::ToleranceWidth(0));
    assert!(utf8.contains("link_length 1 2 3"), "{utf8}");
    insta::assert_snapshot!("tolerances_utf8_80x24", utf8);
    insta::assert_snapshot!("tolerances_ascii_80x24", ascii);
}
