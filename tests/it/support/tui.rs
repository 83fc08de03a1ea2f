//! Fixed data for the explorer's tests: a study with `k` factors, a
//! snapshot built by hand (deterministic samples pushed into a
//! `StatsTable`) with a hand-made analysis, key events, and the buffer as
//! text.
//!
//! Included by `tests/tui_*.rs` with `mod support;`; each uses part of it.

#![allow(dead_code)]

use std::sync::Arc;
use std::time::Duration;

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::buffer::Buffer;

use deltatol::analysis::{
    Analysis, Effect, Interaction, MainEffect, Pareto, ParetoBar, ParetoKind, ReducedModel,
};
use deltatol::mc::stats::{BINS, slot};
use deltatol::mc::{RunState, Snapshot, StatsTable};
use deltatol::study::{Check, Distribution, Factor, Param, Response, Statistic, Study};

use deltatol::tui::app::{App, Command, Pane, RunStatus};
use deltatol::tui::digest::Digest;
use deltatol::tui::event::Event;
use deltatol::tui::runtime::Runtime;
use deltatol::tui::setup_fields::Field;

/// A valid study with `k` ≤ 10 factors on link lengths, rail radii,
/// platform radii and the wrist offset, and one check on et std.
pub fn study(k: usize) -> Study {
    let params = [
        ("l1", Param::LinkLength(Some(0))),
        ("l2", Param::LinkLength(Some(1))),
        ("l3", Param::LinkLength(Some(2))),
        ("r1", Param::RailRadius(Some(0))),
        ("r2", Param::RailRadius(Some(1))),
        ("r3", Param::RailRadius(Some(2))),
        ("p1", Param::PlatformRadius(Some(0))),
        ("p2", Param::PlatformRadius(Some(1))),
        ("p3", Param::PlatformRadius(Some(2))),
        ("wo", Param::WristOffset),
    ];
    let mut s = Study {
        name: "fixture".into(),
        description: "test fixture".into(),
        ..Study::default()
    };
    s.encoders.slider_mm = 0.01;
    s.monte_carlo.positions = 10;
    s.monte_carlo.samples = 20;
    s.factors = params
        .iter()
        .take(k)
        .map(|(name, param)| Factor {
            name: (*name).into(),
            param: *param,
            low: 0.01,
            high: 0.05,
            distribution: Distribution::Uniform,
            ..Default::default()
        })
        .collect();
    s.checks = vec![Check {
        response: Response::Et,
        statistic: Statistic::Std,
        limit: 7.0,
    }];
    s
}

/// Standard deviation of response `r` in configuration `c`: grows with
/// each factor at its high level, most with the first.
fn spread(c: usize, r: usize, k: usize) -> f64 {
    let mut s = 5.0 + r as f64 * 0.5;
    for j in 0..k {
        if c >> j & 1 == 1 {
            s += 3.0 / (j + 1) as f64;
        }
    }
    s
}

/// A snapshot of `study` with `n` deterministic samples per configuration
/// and response, at `round` of `rounds`.
pub fn snapshot(study: &Study, n: usize, round: usize, rounds: usize) -> Snapshot {
    let k = study.factors.len();
    let configs = study.configurations();
    let responses = study.responses();
    let nr = responses.len();
    let centre = |c: usize, r: usize| {
        let s = spread(c, r, k);
        if responses[r] == Response::Et || responses[r] == Response::Shift {
            3.0 * s
        } else {
            0.1 * s
        }
    };
    let ranges: Vec<(f64, f64)> = (0..configs)
        .flat_map(|c| (0..nr).map(move |r| (c, r)).collect::<Vec<_>>())
        .map(|(c, r)| {
            let s = spread(c, r, k);
            (centre(c, r) - 2.0 * s, centre(c, r) + 2.0 * s)
        })
        .collect();
    let mut table = StatsTable::new(configs, 1, responses.clone(), ranges);
    for c in 0..configs {
        for r in 0..nr {
            let s = spread(c, r, k);
            let m = centre(c, r);
            let (lo, hi) = table.ranges[c * nr + r];
            let inv = BINS as f64 / (hi - lo);
            let idx = table.slot(0, c, r);
            for i in 0..n {
                // A triangular shape from two stratified uniforms.
                let u = (i as f64 + 0.5) / n as f64;
                let v = ((i * 7919) % n) as f64 / n as f64;
                let x = m + s * 3f64.sqrt() * (u + v - 1.0);
                table.moments[idx].push(x);
                table.counts[idx * (BINS + 2) + slot(x, lo, inv)] += 1;
            }
        }
    }
    let study = Arc::new(study.clone());
    let analysis = analysis_of(&study, &table, study.analysis.statistic);
    let per_round = (configs * n) as u64;
    Snapshot {
        study,
        state: if round >= rounds {
            RunState::Done
        } else {
            RunState::Running
        },
        round,
        rounds,
        clusters_done: round as u32,
        trials_done: per_round * round as u64,
        trials_total: per_round * rounds as u64,
        elapsed: Duration::from_millis(500 * round as u64),
        threads: 2,
        table: Arc::new(table),
        analysis,
        until: None,
    }
}

/// A hand-made analysis per response: main effects and two-way interaction
/// means from the configuration values of `statistic`, |effect| Pareto bars
/// against a fixed reference (half the largest effect).
pub fn analysis_of(study: &Study, table: &StatsTable, statistic: Statistic) -> Vec<Analysis> {
    let k = study.factors.len();
    if k == 0 {
        return Vec::new();
    }
    let configs = table.configs;
    let names: Vec<String> = study.factors.iter().map(|f| f.name.clone()).collect();
    (0..table.responses.len())
        .map(|r| {
            let y: Vec<f64> = (0..configs)
                .map(|c| table.summary(c, r).get(statistic))
                .collect();
            let mean_where = |pred: &dyn Fn(usize) -> bool| {
                let v: Vec<f64> = (0..configs).filter(|c| pred(*c)).map(|c| y[c]).collect();
                v.iter().sum::<f64>() / v.len().max(1) as f64
            };
            let main_effects: Vec<MainEffect> = (0..k)
                .map(|j| {
                    let low = mean_where(&|c| c >> j & 1 == 0);
                    let high = mean_where(&|c| c >> j & 1 == 1);
                    MainEffect {
                        factor: names[j].clone(),
                        low_mean: low,
                        high_mean: high,
                        effect: high - low,
                        p: Some(0.5 / (j + 1) as f64 / (j + 1) as f64),
                    }
                })
                .collect();
            let mut interactions = Vec::new();
            let mut effects = Vec::new();
            for (j, m) in main_effects.iter().enumerate() {
                effects.push((m.factor.clone(), 1, m.effect));
                for i in 0..j {
                    let mut means = [[0.0; 2]; 2];
                    for (li, row) in means.iter_mut().enumerate() {
                        for (lj, cell) in row.iter_mut().enumerate() {
                            *cell = mean_where(&|c| c >> i & 1 == li && c >> j & 1 == lj);
                        }
                    }
                    let e = (means[1][1] - means[1][0] - means[0][1] + means[0][0]) / 2.0
                        + 0.01 * (i + j) as f64;
                    interactions.push(Interaction {
                        a: names[i].clone(),
                        b: names[j].clone(),
                        means,
                    });
                    effects.push((format!("{}*{}", names[i], names[j]), 2, e));
                }
            }
            let max = effects.iter().map(|e| e.2.abs()).fold(0.0, f64::max);
            let me = 0.5 * max;
            let mut bars: Vec<ParetoBar> = effects
                .iter()
                .map(|(t, _, e)| ParetoBar {
                    term: t.clone(),
                    value: e.abs(),
                    significant: e.abs() > me,
                })
                .collect();
            bars.sort_by(|a, b| b.value.total_cmp(&a.value));
            Analysis {
                statistic: statistic.name().into(),
                alpha: study.analysis.alpha,
                error_term: "pooled interactions of order ≥ 3".into(),
                error_df: 1,
                lenth_pse: Some(me / 2.57),
                lenth_me: Some(me),
                grand_mean: y.iter().sum::<f64>() / configs as f64,
                effects: effects
                    .iter()
                    .map(|(t, o, e)| Effect {
                        term: t.clone(),
                        order: *o,
                        effect: *e,
                        coef: e / 2.0,
                        se: None,
                        t: None,
                        p: None,
                        ss: e * e,
                        percent: 0.0,
                        pooled: false,
                        aliases: Vec::new(),
                        u: None,
                    })
                    .collect(),
                main_effects,
                interactions,
                anova: Vec::new(),
                pareto: Pareto {
                    kind: ParetoKind::Effect,
                    reference: Some(me),
                    bars,
                },
                model: ReducedModel {
                    terms: Vec::new(),
                    fitted: Vec::new(),
                    residuals: Vec::new(),
                },
            }
        })
        .collect()
}

/// The snapshot event of run `generation`, digested as the runtime would.
pub fn snapshot_event(generation: u64, snapshot: Snapshot) -> Event {
    let digest = Arc::new(Digest::of(&snapshot));
    Event::Snapshot {
        generation,
        snapshot: Arc::new(snapshot),
        digest,
    }
}

pub fn key(code: KeyCode) -> Event {
    Event::Key(KeyEvent::new(code, KeyModifiers::NONE))
}

pub fn ctrl(c: char) -> Event {
    Event::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::CONTROL))
}

/// Key events for every character of `text`.
pub fn chars(text: &str) -> Vec<Event> {
    text.chars().map(|c| key(KeyCode::Char(c))).collect()
}

/// An app on `study` with results of run 1 already on screen.
pub fn app_with_results(study: Study, round: usize, rounds: usize) -> App {
    let mut app = App::new(study.clone(), "fixture", true);
    let _ = app.update(key(KeyCode::Char('r')));
    let snap = snapshot(&study, 200, round, rounds);
    let _ = app.update(snapshot_event(app.session.generation, snap));
    app
}

/// The buffer as lines of text (symbols only), one `\n` after each row.
pub fn buffer_text(buffer: &Buffer) -> String {
    let area = buffer.area;
    let mut out = String::with_capacity((area.width as usize + 1) * area.height as usize);
    for y in area.y..area.y + area.height {
        let mut line = String::new();
        for x in area.x..area.x + area.width {
            line.push_str(buffer[(x, y)].symbol());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// `snapshot` with `count` infeasible trials added to configuration
/// `config` (replicate 0), for each pair.
pub fn with_infeasible(mut snapshot: Snapshot, counts: &[(usize, u64)]) -> Snapshot {
    let mut table = (*snapshot.table).clone();
    for &(config, count) in counts {
        table.infeasible[config] += count;
    }
    snapshot.table = Arc::new(table);
    snapshot
}

/// An app on `study` with results of run 1 on screen, built from `snap`.
pub fn app_with_snapshot(study: Study, snap: Snapshot) -> App {
    let mut app = App::new(study, "fixture", true);
    let _ = app.update(key(KeyCode::Char('r')));
    let _ = app.update(snapshot_event(app.session.generation, snap));
    app
}

/// The screen of `app` drawn at `w`×`h`, as text.
pub fn screen(app: &App, w: u16, h: u16) -> String {
    let mut t = ratatui::Terminal::new(ratatui::backend::TestBackend::new(w, h)).unwrap();
    t.draw(|f| deltatol::tui::draw(f, app)).unwrap();
    buffer_text(t.backend().buffer())
}

/// The words of the pane whose top border holds `title`.
pub fn pane_words(s: &str, title: &str) -> Vec<String> {
    pane_lines(s, title)
        .iter()
        .flat_map(|l| l.split_whitespace().map(str::to_string).collect::<Vec<_>>())
        .collect()
}

/// The lines inside the pane whose top border holds `title`, without its
/// borders.
pub fn pane_lines(s: &str, title: &str) -> Vec<String> {
    let lines: Vec<Vec<char>> = s.lines().map(|l| l.chars().collect()).collect();
    let text: Vec<String> = s.lines().map(str::to_string).collect();
    let Some((top, line)) = text.iter().enumerate().find(|(_, l)| l.contains(title)) else {
        return Vec::new();
    };
    let byte = line.find(title).unwrap();
    let col = line[..byte].chars().count();
    let left = lines[top][..col].iter().rposition(|c| *c == '┌').unwrap();
    let right = left + lines[top][left..].iter().position(|c| *c == '┐').unwrap();
    let mut out = Vec::new();
    for l in &lines[top + 1..] {
        if l.get(left) == Some(&'└') {
            break;
        }
        out.push(l[left + 1..right.min(l.len())].iter().collect());
    }
    out
}

/// Feeds `events` to the app's update function, returning its commands
/// (not carried out).
pub fn feed(app: &mut App, events: Vec<Event>) -> Vec<Command> {
    events.into_iter().flat_map(|e| app.update(e)).collect()
}

/// Puts the setup pane's cursor on `field`, which must be on screen.
pub fn goto(app: &mut App, field: Field) {
    let rows = app.setup_rows();
    let (row, col) = rows
        .iter()
        .enumerate()
        .find_map(|(i, r)| r.cells.iter().position(|c| *c == field).map(|j| (i, j)))
        .unwrap_or_else(|| panic!("{field:?} is not a setup cell"));
    app.view.focus = Pane::Setup;
    app.view.setup.row = row;
    app.view.setup.col = col;
    assert_eq!(app.setup_field(), Some(field));
}

/// Feeds `events`, carrying out the commands.
pub fn press(app: &mut App, rt: &mut Runtime, events: Vec<Event>) {
    for e in events {
        for c in app.update(e) {
            rt.execute(c);
        }
    }
}

/// Applies channel events until `done(app)`, at most `within`.
pub fn until(
    app: &mut App,
    rt: &mut Runtime,
    rx: &std::sync::mpsc::Receiver<Event>,
    within: Duration,
    done: impl Fn(&App) -> bool,
) {
    let deadline = std::time::Instant::now() + within;
    while !done(app) {
        assert!(
            app.session.run != RunStatus::Failed,
            "run failed: {:?}",
            app.session.run_error
        );
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        let e = rx
            .recv_timeout(left)
            .unwrap_or_else(|_| panic!("timed out; message {:?}", app.message));
        press(app, rt, vec![e]);
    }
}
