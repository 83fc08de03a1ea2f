//! The explorer's Sobol view (`S`): opening it starts a Sobol job of the
//! configuration under the cursor on the runtime's engine, its rounds
//! arrive as snapshots, and the indices it shows are `deltatol sobol
//! PRESET --config LABEL`'s, bit for bit; closing it stops a running job;
//! `f` folds and unfolds the groups; without results it says why; drawn at
//! 80×24 in UTF-8 and in ASCII (insta snapshots).

use crate::support;

use std::process::Command as Process;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use crossterm::event::KeyCode;
use deltatol::mc::sobol::{SobolSnapshot, SobolSpec};
use deltatol::mc::{Engine, RunState};
use deltatol::study::{Response, Study};
use deltatol::tui::app::{App, Command, Overlay, Pane};
use deltatol::tui::event::Event;
use deltatol::tui::runtime::Runtime;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use support::tui::{app_with_snapshot, buffer_text, chars, key, snapshot, study};

fn sobol_study() -> Study {
    let mut s = study(6);
    s.monte_carlo.positions = 50;
    s.monte_carlo.samples = 20;
    s
}

/// Results on screen, the cursor on configuration `a` (design order 1),
/// the view's jobs of `samples` samples.
fn results_app(samples: u64) -> App {
    let s = sobol_study();
    let snap = snapshot(&s, 200, 4, 4);
    let mut app = app_with_snapshot(s, snap);
    app.sobol_samples = samples;
    app.view.focus = Pane::Configs;
    app.update(key(KeyCode::Down));
    assert_eq!(app.view.configs.selected(), Some(1));
    app
}

fn press(app: &mut App, events: Vec<Event>) -> Vec<Command> {
    events.into_iter().flat_map(|e| app.update(e)).collect()
}

/// The job a `StartSobol` among `commands` asks for.
fn started(commands: &[Command]) -> Option<(u64, Arc<Study>, SobolSpec)> {
    commands.iter().find_map(|c| match c {
        Command::StartSobol { job, study, spec } => {
            Some((*job, Arc::clone(study), (**spec).clone()))
        }
        _ => None,
    })
}

/// Channel events until `done`, at most 120 s.
fn until(rx: &Receiver<Event>, mut done: impl FnMut(Event) -> bool) {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let e = rx.recv_timeout(left).expect("an event before the deadline");
        if done(e) {
            return;
        }
    }
}

fn screen(app: &App) -> String {
    let mut t = Terminal::new(TestBackend::new(80, 24)).unwrap();
    t.draw(|f| deltatol::tui::draw(f, app)).unwrap();
    buffer_text(t.backend().buffer())
}

#[test]
fn the_view_estimates_the_configuration_under_the_cursor_as_deltatol_sobol_does() {
    let mut app = results_app(16384);
    let cmds = press(&mut app, chars("S"));
    assert_eq!(app.view.overlay, Some(Overlay::Sobol));
    let (job, study, spec) = started(&cmds).expect("a Sobol job");
    let results_study = Arc::clone(&app.session.results.as_ref().unwrap().snapshot.study);
    assert!(Arc::ptr_eq(&study, &results_study), "of the results' study");
    assert_eq!(spec.config, 1, "the configuration under the cursor");
    assert_eq!(spec.samples, 16384);
    assert!(!spec.responses.contains(&Response::Ed));

    // the real runtime: snapshots per round on the channel
    let (tx, rx) = mpsc::channel();
    let mut rt = Runtime::with_threads(tx, Some(2));
    for c in cmds {
        rt.execute(c);
    }
    let mut rounds = Vec::new();
    until(&rx, |e| {
        if let Event::Sobol { job: j, snapshot } = &e {
            assert_eq!(*j, job);
            rounds.push(snapshot.round);
        }
        if let Event::SobolFailed { message, .. } = &e {
            panic!("{message}");
        }
        for c in app.update(e) {
            rt.execute(c);
        }
        app.sobol.as_ref().unwrap().finished()
    });
    assert!(rounds.len() > 1, "a snapshot per round: {rounds:?}");
    assert!(rounds.windows(2).all(|w| w[0] < w[1]), "{rounds:?}");
    let shown = app.sobol.as_ref().unwrap().snapshot.clone().unwrap();
    assert_eq!(shown.state, RunState::Done);
    assert_eq!(shown.samples_done, 16384);

    // deltatol sobol of the same study, configuration and samples
    let dir = tempfile::tempdir().unwrap();
    let preset = dir.path().join("fixture.toml");
    std::fs::write(&preset, deltatol::preset::to_toml(&study, "# fixture\n")).unwrap();
    let json = dir.path().join("sobol.json");
    let out = Process::new(env!("CARGO_BIN_EXE_deltatol"))
        .args(["sobol", preset.to_str().unwrap(), "--config", "a"])
        .args(["--samples", "16384", "--threads", "1", "-q", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cli: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(cli["config"]["label"], "a");
    assert_eq!(cli["evaluations"], shown.evaluations);
    let responses = cli["responses"].as_object().unwrap();
    assert_eq!(responses.len(), shown.setup.responses.len());
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let same = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
    let mut compared = 0;
    for (r, ix) in shown.setup.responses.iter().zip(&shown.indices) {
        let c = &responses[r.name()];
        assert!(same(num(&c["variance"]), ix.variance), "{r} variance");
        assert!(same(num(&c["sum_first"]["value"]), ix.sum_first.value));
        assert!(same(num(&c["interaction"]["value"]), ix.interaction.value));
        let rows = c["indices"].as_array().unwrap();
        assert_eq!(rows.len(), ix.first.len());
        for (row, (s, st)) in rows.iter().zip(ix.first.iter().zip(&ix.total)) {
            assert!(same(num(&row["S"]), s.value), "{r} {} S", row["name"]);
            assert!(same(num(&row["S_u"]), s.u), "{r} {} S_u", row["name"]);
            assert!(same(num(&row["ST"]), st.value), "{r} {} ST", row["name"]);
            assert!(same(num(&row["ST_u"]), st.u), "{r} {} ST_u", row["name"]);
            compared += usize::from(s.value.is_finite());
        }
    }
    assert!(compared > 10, "finite indices compared: {compared}");
}

#[test]
fn closing_the_view_stops_the_job() {
    let mut app = results_app(1 << 24);
    let cmds = press(&mut app, chars("S"));
    let (job, _, _) = started(&cmds).expect("a Sobol job");
    let (tx, rx) = mpsc::channel();
    let mut rt = Runtime::with_threads(tx, Some(2));
    for c in cmds {
        rt.execute(c);
    }
    // the first round arrives
    until(&rx, |e| {
        let first = matches!(&e, Event::Sobol { .. });
        app.update(e);
        first
    });
    let running = app.sobol.as_ref().unwrap().snapshot.clone().unwrap();
    assert_eq!(running.state, RunState::Running);
    let screen_running = screen(&app);
    assert!(
        screen_running.contains("estimating, round 1 of"),
        "{screen_running}"
    );

    // Esc closes the view and stops the job
    let cmds = press(&mut app, vec![key(KeyCode::Esc)]);
    assert_eq!(app.view.overlay, None);
    assert!(
        cmds.iter().any(|c| matches!(c, Command::CancelSobol)),
        "{cmds:?}"
    );
    assert!(app.sobol.is_none());
    for c in cmds {
        rt.execute(c);
    }
    let mut last = None;
    until(&rx, |e| match e {
        Event::Sobol { job: j, snapshot } if j == job => {
            let end = snapshot.state != RunState::Running;
            last = Some(snapshot);
            end
        }
        _ => false,
    });
    let last = last.unwrap();
    assert_eq!(last.state, RunState::Cancelled);
    assert!(last.samples_done < last.samples_total, "stopped early");

    // S again: the same key opens it and starts anew; S closes and stops it
    let cmds = press(&mut app, chars("S"));
    assert!(started(&cmds).is_some(), "{cmds:?}");
    let cmds = press(&mut app, chars("S"));
    assert_eq!(app.view.overlay, None);
    assert!(cmds.iter().any(|c| matches!(c, Command::CancelSobol)));
}

/// The results app with the view open and a finished job's indices
/// arrived (the engine run here, its time fixed for the snapshots).
fn estimated_app() -> App {
    let mut app = results_app(4096);
    let cmds = press(&mut app, chars("S"));
    let (job, study, spec) = started(&cmds).unwrap();
    let mut events = Vec::new();
    Engine::new(Some(2))
        .unwrap()
        .sobol(&study, &spec, &AtomicBool::new(false), &mut |s| {
            let mut s: SobolSnapshot = s.clone();
            s.elapsed = Duration::from_millis(250);
            events.push(Event::Sobol {
                job,
                snapshot: Arc::new(s),
            });
        })
        .unwrap();
    press(&mut app, events);
    assert!(app.sobol.as_ref().unwrap().finished());
    app
}

#[test]
fn f_unfolds_the_groups_into_their_inputs() {
    let mut app = estimated_app();
    let folded = screen(&app);
    let setup = Arc::clone(&app.sobol.as_ref().unwrap().snapshot.as_ref().unwrap().setup);
    assert!(!setup.subjects.groups.is_empty(), "the fixture has groups");
    let chain = &setup.subjects.groups[0];
    let member = &setup.inputs[chain.members[0]].name;
    assert!(
        folded.contains(&format!("+ {} ({})", chain.name, chain.members.len())),
        "{folded}"
    );
    assert!(!folded.contains(&format!("  {member}")), "{folded}");
    assert!(folded.contains("f unfold groups"), "{folded}");
    assert!(folded.contains("interaction 1 − ΣS"), "{folded}");

    press(&mut app, chars("f"));
    assert!(app.view.sobol.unfolded);
    let unfolded = screen(&app);
    assert!(
        unfolded.contains(&format!("- {}", chain.name)),
        "{unfolded}"
    );
    assert!(unfolded.contains(&format!("  {member}")), "{unfolded}");
    assert!(unfolded.contains("f fold groups"), "{unfolded}");

    // more lines than fit: the arrows scroll them
    let before = screen(&app);
    press(&mut app, vec![key(KeyCode::PageDown)]);
    let after = screen(&app);
    assert_ne!(before, after, "PgDn scrolls the unfolded list");
    press(&mut app, chars("f"));
    assert!(!app.view.sobol.unfolded);
}

#[test]
fn the_view_in_utf8_and_ascii_80x24() {
    let mut app = estimated_app();
    app.ascii = false;
    let utf8 = screen(&app);
    app.ascii = true;
    let ascii = screen(&app);
    assert!(ascii.is_ascii(), "{ascii}");
    assert!(utf8.contains('█') || utf8.contains('░'), "{utf8}");
    assert!(ascii.contains("+/-"), "{ascii}");
    assert!(ascii.contains("interaction 1 - sum S"), "{ascii}");
    assert!(ascii.contains("um^2"), "{ascii}");
    insta::assert_snapshot!("sobol_utf8_80x24", utf8);
    insta::assert_snapshot!("sobol_ascii_80x24", ascii);
}

#[test]
fn without_results_the_view_says_why() {
    let mut app = App::new(sobol_study(), "fixture", true);
    let cmds = press(&mut app, chars("S"));
    assert_eq!(app.view.overlay, Some(Overlay::Sobol));
    assert!(started(&cmds).is_none(), "{cmds:?}");
    let message = app
        .message
        .as_ref()
        .map(|(_, m)| m.clone())
        .unwrap_or_default();
    assert!(message.contains("no results yet"), "{message}");
    let s = screen(&app);
    assert!(s.contains("no results yet"), "{s}");
    assert!(s.contains("r runs the study"), "{s}");
}

#[test]
fn ed_has_no_indices_and_the_view_says_why() {
    let mut app = estimated_app();
    app.view.response = Response::Ed;
    let s = screen(&app);
    assert!(s.contains("ed has no Sobol indices"), "{s}");
}
