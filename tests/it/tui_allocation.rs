//! The tolerance allocation in the explorer: `O` asks the runtime for it,
//! its answer (a real allocation of a small study) is shown in the
//! allocation view, Enter applies it as the edited study; stale answers,
//! older jobs and refusals; a render of the view; the runtime's job.

use crate::support;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Duration;

use crossterm::event::KeyCode;
use deltatol::mc::Engine;
use deltatol::optimize::{Allocation, Verdict, allocate};
use deltatol::study::Study;
use deltatol::tui::app::{AllocationStatus, App, Command, Overlay};
use deltatol::tui::event::Event;
use deltatol::tui::runtime::Runtime;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use support::tui::{buffer_text, chars, key};

/// A study with a cost model on l1 and ISO 286 grades on Rp (also the
/// explorer cost tests').
pub(crate) const STUDY: &str = r#"name = "costed"
[geometry]
link_length = 215.0
rail_radius = 125.5
platform_radius = 19.9
wrist_offset = 50.0
[workspace]
radius = 80.0
z_min = 200.0
z_max = 400.0
wrist_tilt = 30.0
[monte_carlo]
positions = 8
samples = 64
seed = 3

[[factor]]
name = "l1"
parameter = "link_length[1]"
low = 0.01
high = 0.1
cost = { a = 1.0, b = 0.05, k = 1.0 }

[[factor]]
name = "Rp"
parameter = "platform_radius"
low = 0.015
high = 0.15
grades = "iso286"
grade_costs = [5.0, 4.0, 3.0, 2.5, 2.0, 1.5, 1.2, 1.0]

[[check]]
response = "et"
statistic = "p95"
max_um = 60.0
"#;

pub(crate) fn study() -> Study {
    deltatol::preset::parse(STUDY, "<test>").unwrap()
}

pub(crate) fn allocation_of(study: &Study) -> Arc<Allocation> {
    let engine = Engine::new(Some(1)).unwrap();
    Arc::new(allocate(study, &engine, &AtomicBool::new(false), &mut |_| {}).unwrap())
}

fn screen(app: &App, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| deltatol::tui::draw(f, app)).unwrap();
    buffer_text(t.backend().buffer())
}

fn press(app: &mut App, text: &str) -> Vec<Command> {
    chars(text)
        .into_iter()
        .flat_map(|e| app.update(e))
        .collect()
}

#[test]
fn o_requests_the_allocation_and_the_view_shows_the_answer_and_enter_applies_it() {
    let s = study();
    let mut app = App::new(s.clone(), "costed.toml", true);
    let cmds = press(&mut app, "O");
    let job = match cmds.as_slice() {
        [Command::Optimize { job, study }] => {
            assert_eq!(**study, s, "the edited study is allocated");
            *job
        }
        other => panic!("{other:?}"),
    };
    assert_eq!(app.view.overlay, Some(Overlay::Allocation));
    assert!(screen(&app, 100, 32).contains("running"));
    // `O` in the view closes it; again, it reopens and starts nothing more
    assert!(press(&mut app, "O").is_empty());
    assert_eq!(app.view.overlay, None);
    assert!(press(&mut app, "O").is_empty());
    assert_eq!(app.view.overlay, Some(Overlay::Allocation));

    let answer = allocation_of(&s);
    assert_eq!(answer.verdict, Verdict::Found);
    // an older job's answer is ignored
    app.update(Event::Allocation {
        job: job + 7,
        result: Err("old".into()),
    });
    assert!(app.allocation.running());
    app.update(Event::Allocation {
        job,
        result: Ok(Arc::clone(&answer)),
    });
    assert!(matches!(app.allocation.status, AllocationStatus::Done(_)));
    let text = screen(&app, 100, 32);
    for wanted in [
        "found: total cost",
        "l1",
        "link_length[1]",
        "IT",
        "% of c1 et p95",
        "binding",
        "█",
    ] {
        assert!(text.contains(wanted), "{wanted:?} not in\n{text}");
    }
    // Esc closes, `O` reopens without a new job
    app.update(key(KeyCode::Esc));
    assert_eq!(app.view.overlay, None);
    assert!(press(&mut app, "O").is_empty());
    assert_eq!(app.view.overlay, Some(Overlay::Allocation));

    // Enter asks first: n keeps every factor
    assert!(app.update(key(KeyCode::Enter)).is_empty());
    let q = app.question().unwrap_or_default();
    assert!(
        q.contains("replace the 2 factor(s)") && q.contains("z undoes"),
        "{q}"
    );
    assert!(press(&mut app, "n").is_empty());
    assert_eq!(app.session.study, s, "nothing applied");
    // Enter, y: the edited study becomes the allocation and runs
    app.update(key(KeyCode::Enter));
    let cmds = app.update(key(KeyCode::Char('y')));
    assert!(
        cmds.iter().any(|c| matches!(c, Command::StartRun { .. })),
        "{cmds:?}"
    );
    let edited = &app.session.study;
    assert!(edited.factors.is_empty());
    assert_eq!(*edited, answer.allocated);
    assert_eq!(edited.tolerances.len(), 2);
    assert_eq!(
        edited.tolerances[0].half_width,
        answer.factors[0].half_width
    );
    assert_eq!(app.view.overlay, None);
    assert!(app.session.unsaved());
    // z: the study before, bit for bit; Z: the allocation again
    let applied = app.session.study.clone();
    press(&mut app, "z");
    assert_eq!(app.session.study, s);
    assert_eq!(format!("{:?}", app.session.study), format!("{s:?}"));
    press(&mut app, "Z");
    assert_eq!(app.session.study, applied);
}

#[test]
fn a_stale_or_missing_answer_is_not_applied_and_refusals_are_said() {
    let s = study();
    let mut app = App::new(s.clone(), "costed.toml", true);
    // nothing to apply yet
    app.view.overlay = Some(Overlay::Allocation);
    assert!(app.update(key(KeyCode::Enter)).is_empty());
    assert!(
        app.message
            .as_ref()
            .unwrap()
            .1
            .contains("no allocation to apply")
    );
    app.view.overlay = None;
    let cmds = press(&mut app, "O");
    assert_eq!(cmds.len(), 1);
    app.update(Event::Allocation {
        job: app.allocation.job,
        result: Ok(allocation_of(&s)),
    });
    // an edit after the allocation: Enter refuses, `O` allocates again
    let mut edited = s.clone();
    edited.checks[0].limit = 70.0;
    app.session.study = edited;
    app.view.overlay = Some(Overlay::Allocation);
    assert!(screen(&app, 100, 32).contains("earlier version"));
    assert!(app.update(key(KeyCode::Enter)).is_empty());
    assert!(app.message.as_ref().unwrap().1.contains("edited after"));
    app.update(key(KeyCode::Esc));
    assert!(matches!(
        press(&mut app, "O").as_slice(),
        [Command::Optimize { .. }]
    ));
    // `x` stops it
    let cmds = press(&mut app, "x");
    assert!(matches!(cmds.as_slice(), [Command::CancelOptimize]));
    assert!(matches!(app.allocation.status, AllocationStatus::Cancelled));

    // a factor without a cost: refused before anything runs
    let mut no_cost = s.clone();
    no_cost.factors[0].cost = None;
    let mut app = App::new(no_cost, "x.toml", true);
    assert!(press(&mut app, "O").is_empty());
    let text = screen(&app, 100, 32);
    assert!(text.contains("no cost on factor l1"), "{text}");
}

#[test]
fn the_view_renders_an_infeasible_answer_in_ascii_too() {
    let mut s = study();
    s.checks[0].limit = 5.0;
    let answer = allocation_of(&s);
    assert_eq!(answer.verdict, Verdict::Infeasible);
    let mut app = App::new(s, "costed.toml", true);
    app.ascii = true;
    press(&mut app, "O");
    app.update(Event::Allocation {
        job: app.allocation.job,
        result: Ok(answer),
    });
    let text = screen(&app, 80, 24);
    assert!(text.contains("NO ALLOCATION"), "{text}");
    assert!(text.contains("FAIL"), "{text}");
    assert!(text.is_ascii(), "{text}");
    insta::assert_snapshot!("allocation_infeasible_ascii_80x24", text);
    app.ascii = false;
    insta::assert_snapshot!("allocation_infeasible_utf8_80x24", screen(&app, 80, 24));
    // nothing to apply
    assert!(app.update(key(KeyCode::Enter)).is_empty());
}

#[test]
fn the_runtime_runs_the_allocation_in_the_background() {
    let (tx, rx) = mpsc::channel();
    let mut rt = Runtime::with_threads(tx, Some(1));
    rt.execute(Command::Optimize {
        job: 4,
        study: Box::new(study()),
    });
    let mut progressed = false;
    loop {
        match rx
            .recv_timeout(Duration::from_secs(120))
            .expect("an answer")
        {
            Event::AllocationProgress { job, .. } => {
                assert_eq!(job, 4);
                progressed = true;
            }
            Event::Allocation { job, result } => {
                assert_eq!(job, 4);
                let a = result.unwrap();
                assert_eq!(a.verdict, Verdict::Found);
                break;
            }
            other => panic!("{other:?}"),
        }
    }
    assert!(progressed);
}
