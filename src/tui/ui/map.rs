//! The map view (`M`), drawn over the panes: where in the working volume
//! the error is, for the configuration under the cursor of the
//! configurations pane and the response and statistic shown. The top view
//! (x, y: each ring and sector over every height, the towers around it)
//! and the side view (r, z: each ring and layer over every angle) are
//! shaded on a five-step ramp, coloured in colour mode and drawn in
//! characters in every mode (ASCII on a plain terminal); a legend in µm or
//! arcsec under them, then the cell under the cursor and the worst cell.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::checks::view_frame;
use super::{Theme, cut};
use crate::mc::RunState;
use crate::mc::map::{Cell, Grid, MapSummaries, WorkspaceMap};
use crate::report::map::{RAMP, RAMP_ASCII, Scale, TopMark, shaded, short, side_view, top_view};
use crate::report::number::{sig, sig_u};
use crate::study::Statistic;
use crate::tui::app::App;
use crate::tui::keymap::{Action, Context, key_name, normal_key};

/// The views' least rows before the optional lines are shown.
const MIN_ROWS: usize = 8;

/// A cell's bounds, short: `r 40–56.57 mm, θ 270–300°, z 300–350 mm`.
fn bounds(grid: &Grid, cell: Cell) -> String {
    let (r0, r1) = grid.ring_mm(cell.ring);
    let (t0, t1) = grid.sector_deg(cell.sector);
    let (z0, z1) = grid.layer_mm(cell.layer);
    format!(
        "r {}–{} mm, θ {}–{}°, z {}–{} mm",
        short(r0),
        short(r1),
        short(t0),
        short(t1),
        short(z0),
        short(z1)
    )
}

/// Text for the screen ([`super::screen_text`]).
fn text(app: &App, s: &str) -> String {
    super::screen_text(app.ascii, s)
}

pub fn render(frame: &mut Frame, panes: Rect, app: &App, theme: &Theme) {
    let response = app.view.response;
    let statistic = app.session.statistic;
    let label = app
        .session
        .results
        .as_ref()
        .zip(app.map.as_ref())
        .map(|(res, j)| res.digest.label(j.config).to_string());
    let uncalibrated = app.session.uncalibrated;
    // a calibrated study: the robots as the panes show them
    let robots = app
        .map
        .as_ref()
        .and_then(|j| j.map.as_ref())
        .and_then(|(m, _)| m.shown(uncalibrated).robots)
        .map_or(String::new(), |r| format!(", {}", r.name()));
    // `d`: Δ per cell against the marked configuration
    let against = app.map_delta_against().and_then(|m| {
        let r = app.session.results.as_ref()?;
        Some(r.digest.label(m).to_string())
    });
    let title = match (&label, &against) {
        (Some(l), Some(m)) => format!(
            " Map: Δ vs {m}: {response} {statistic} of {l} − {m}, {}{robots} ",
            response.unit()
        ),
        (Some(l), None) => format!(
            " Map: {response} {statistic}, {}, configuration {l}{robots} ",
            response.unit()
        ),
        (None, _) => format!(" Map: {response} {statistic}{robots} "),
    };
    let close = key_name(&[Context::Map], Action::CloseView);
    let delta_key = key_name(&[Context::Map], Action::MapDelta);
    // `d` while a configuration is marked (without one it only says so)
    let marked = app.view.configs.marked.and_then(|m| {
        let r = app.session.results.as_ref()?;
        Some(r.digest.label(m).to_string())
    });
    let bottom = match (&marked, app.view.map.delta) {
        (None, _) => {
            format!(" ←↑↓→ move · PgUp PgDn layer · [ ] response · {close} close ")
        }
        (Some(_), true) => {
            format!(" ←↑↓→ move · PgUp PgDn layer · [ ] resp · {delta_key} map · {close} close ")
        }
        (Some(m), false) => format!(
            " ←↑↓→ move · PgUp PgDn layer · [ ] resp · {delta_key} Δ vs {m} · {close} close "
        ),
    };
    let Some(inner) = view_frame(frame, panes, theme, &title, &bottom) else {
        return;
    };
    let w = usize::from(inner.width);
    let lines_of = |s: &str, style: Style| super::screen_lines(app.ascii, s, w, style);
    let job = app.map.as_ref();
    let (map, sums) = match job.and_then(|j| j.map.as_ref()) {
        Some((m, s)) => (m.shown(uncalibrated), s.shown(uncalibrated)),
        None => {
            let what = match (&app.session.results, job) {
                (None, _) => format!(
                    "no results yet: {} runs the study, then the map shows the configuration under the cursor",
                    normal_key(Action::Run)
                ),
                (Some(_), Some(j)) if j.error.is_some() => {
                    format!("the map failed: {}", j.error.as_deref().unwrap_or(""))
                }
                (Some(_), None) if app.map_waits_for_the_run() => {
                    "waiting for the run: `until` decides where it stops, and the map \
                     follows the same stop"
                        .to_string()
                }
                (Some(_), _) => "mapping the configuration…".to_string(),
            };
            frame.render_widget(Paragraph::new(lines_of(&what, theme.dim())), inner);
            return;
        }
    };
    let Some(ri) = map.response_index(response) else {
        let what = format!("{response} is not simulated by this study");
        frame.render_widget(Paragraph::new(lines_of(&what, theme.dim())), inner);
        return;
    };
    if let Some(m) = &against {
        let marked = app.marked_map.as_ref();
        let what = match marked.and_then(|j| j.error.as_deref()) {
            Some(e) => Some(format!(
                "the map of the marked configuration {m} failed: {e}"
            )),
            None if marked.and_then(|j| j.map.as_ref()).is_none() => {
                Some(format!("mapping the marked configuration {m}…"))
            }
            None => None,
        };
        if let Some(what) = what {
            frame.render_widget(Paragraph::new(lines_of(&what, theme.dim())), inner);
            return;
        }
    }
    let unit = response.unit();
    let ramp = if app.ascii { &RAMP_ASCII } else { &RAMP };
    let grid = &map.grid;
    let spec = grid.spec;

    // the lines above and below the views
    let coverage = sums.coverage(ri);
    let state = match map.state {
        RunState::Running => format!("mapping, round {} of {}", map.round, map.rounds),
        RunState::Done => "done".to_string(),
        RunState::Cancelled => "stopped".to_string(),
    };
    let stale = if app.session.stale() {
        " · of the results on screen (stale)"
    } else {
        ""
    };
    let marked_here = app.view.map.delta
        && app.view.configs.marked.is_some()
        && app.view.configs.marked == app.view.configs.selected();
    let note = if marked_here {
        " · this is the marked configuration: its Δ is 0; the Δ shows on another one"
    } else {
        ""
    };
    let head = lines_of(
        &format!(
            "{state} · towers 1 2 3 · {} cells: {} blank (no position), {} thin (no u){stale}{note}",
            coverage.cells, coverage.empty, coverage.thin
        ),
        theme.dim(),
    );
    // what each column of the top view and each (ring, layer) of the side
    // view shows: |statistic|, or |Δ| with a sign beyond 2u
    let shades = Shades::of(app, map, sums, ri, against.is_some());
    let top_scale = Scale::of(shades.top.iter().filter_map(|s| s.map(|s| s.0)));
    let side_scale = Scale::of(shades.side.iter().filter_map(|s| s.map(|s| s.0)));
    let shown = if against.is_some() {
        format!("Δ {statistic}")
    } else {
        statistic.to_string()
    };
    let legend = |what: &str, scale: Option<Scale>, rest: &str| match scale {
        Some(s) => {
            let steps: Vec<String> = (0..5)
                .map(|l| format!("{} {}", ramp[l], sig(s.bounds(l).0)))
                .collect();
            format!(
                "{what} |{shown}|: {}–{} {unit}{rest}",
                steps.join(" "),
                sig(s.hi)
            )
        }
        None => format!("{what}: no data yet"),
    };
    let mut tail = lines_of(&legend("top", top_scale, ""), Style::default());
    let side_rest = if against.is_some() {
        "; =: within 2u; shaded: beyond, reversed if lower"
    } else {
        ""
    };
    tail.extend(lines_of(
        &legend("side", side_scale, side_rest),
        Style::default(),
    ));
    let cursor = app.view.map.cursor;
    let cursor = Cell {
        ring: cursor.ring.min(spec.rings - 1),
        sector: cursor.sector.min(spec.sectors - 1),
        layer: cursor.layer.min(spec.layers - 1),
    };
    let c = grid.index(cursor);
    tail.extend(lines_of(
        &format!("cursor {}", bounds(grid, cursor)),
        theme.title(),
    ));
    let s = sums.cell(c, ri);
    // the statistic shown with its Monte Carlo uncertainty, if it fits
    let stats_line = |with_u: bool| {
        let stat = |st: Statistic| {
            if with_u && st == statistic {
                sig_u(s.get(st), s.u_of(st))
            } else {
                sig(s.get(st))
            }
        };
        // a thin cell's numbers are a position or two: said first
        let thin = if s.n > 0 && !sums.has_u(c, ri) {
            "thin (no u): "
        } else {
            ""
        };
        format!(
            "{thin}n {} ({} pos.), mean {}, std {}, rms {}, p95 {}, max {} {unit}",
            s.n,
            sums.positions[c],
            stat(Statistic::Mean),
            stat(Statistic::Std),
            stat(Statistic::Rms),
            stat(Statistic::P95),
            sig(s.max)
        )
    };
    let line = stats_line(true);
    let line = if line.chars().count() <= w {
        line
    } else {
        stats_line(false)
    };
    tail.extend(lines_of(&line, Style::default()));
    if let (Some(m), Some(l)) = (&against, &label) {
        tail.extend(
            delta_lines(app, map, c, (l, m), w)
                .into_iter()
                .flat_map(|(line, style)| {
                    lines_of(&line, if style { theme.title() } else { theme.dim() })
                }),
        );
    }
    let mut optional = lines_of(
        &format!(
            "its column (all z) {statistic} {}, its ring and layer (all θ) {}",
            sig(sums.column(cursor.ring, cursor.sector, ri).get(statistic)),
            sig(sums.side(cursor.ring, cursor.layer, ri).get(statistic)),
        ),
        theme.dim(),
    );
    if let Some((worst, v)) = sums.worst(ri, statistic) {
        optional.extend(lines_of(
            &format!(
                "worst cell {}: {statistic} {} {unit}",
                bounds(grid, grid.cell(worst)),
                sig_u(v, sums.cell(worst, ri).u_of(statistic))
            ),
            theme.error(),
        ));
    } else if sums.overall[ri].n > 0 {
        optional.extend(lines_of(
            &format!(
                "worst cell: none has a u ({} positions over {} cells: every cell with data \
                 is thin); more positions or a coarser cut",
                sums.positions.iter().sum::<u64>(),
                grid.cells()
            ),
            theme.dim(),
        ));
    }

    // the views take what is left, at least 5 rows: the optional lines go first
    let h = usize::from(inner.height);
    let fixed = head.len() + tail.len() + 1;
    let room = h.saturating_sub(fixed);
    let optional_shown = optional.len().min(room.saturating_sub(MIN_ROWS));
    optional.truncate(optional_shown);
    let rows = h.saturating_sub(fixed + optional.len());
    let mut y = inner.y;
    let put = |frame: &mut Frame, y: &mut u16, lines: Vec<Line<'static>>| {
        let n = lines.len() as u16;
        let area = Rect {
            x: inner.x,
            y: *y,
            width: inner.width,
            height: n.min((inner.y + inner.height).saturating_sub(*y)),
        };
        frame.render_widget(Paragraph::new(lines), area);
        *y += area.height;
    };
    put(frame, &mut y, head);
    if rows >= 3 {
        draw_views(
            frame,
            app,
            theme,
            map,
            &shades,
            (top_scale, side_scale),
            Rect {
                x: inner.x,
                y,
                width: inner.width,
                height: rows as u16 + 1,
            },
        );
        y += rows as u16 + 1;
    }
    put(frame, &mut y, tail);
    put(frame, &mut y, optional);
}

/// The two views side by side in `area` (its first line their titles).
#[allow(clippy::too_many_arguments)] // the view's pieces, all needed
fn draw_views(
    frame: &mut Frame,
    app: &App,
    theme: &Theme,
    map: &WorkspaceMap,
    shades: &Shades,
    (top_scale, side_scale): (Option<Scale>, Option<Scale>),
    area: Rect,
) {
    let grid = &map.grid;
    let spec = grid.spec;
    let ramp = if app.ascii { &RAMP_ASCII } else { &RAMP };
    let cursor = app.view.map.cursor;
    let w = usize::from(area.width);
    let rows = usize::from(area.height.saturating_sub(1));
    // a character is about twice as high as wide
    let mut top_cols = 2 * rows + 1;
    let mut top_rows = rows;
    if top_cols > w / 2 {
        top_cols = w / 2;
        top_rows = (top_cols / 2).max(1);
    }
    let gap = 3;
    let side_cols = w.saturating_sub(top_cols + gap);
    let shade = |v: Shade, scale: Option<Scale>, selected: bool| {
        let (symbol, mut style) = match (v, scale) {
            (Some((_, Some(Beyond::Within))), Some(_)) => (WITHIN, theme.dim()),
            (Some((v, beyond)), Some(s)) => {
                let l = s.level(v);
                let style = theme.level(l);
                let lower = beyond == Some(Beyond::Lower);
                (
                    ramp[l],
                    if lower {
                        style.add_modifier(Modifier::REVERSED)
                    } else {
                        style
                    },
                )
            }
            _ => (" ", Style::default()),
        };
        if selected {
            style = style.patch(theme.selected());
        }
        Span::styled(symbol, style)
    };
    // top view
    let angles = app
        .map
        .as_ref()
        .map_or([0.0, 120.0, 240.0], |j| j.study.geometry.rail_angle_deg);
    let marks = top_view(grid, angles, top_cols, top_rows);
    let mut lines = vec![Line::styled(
        cut(&text(app, "top: x→ y↑, all z"), top_cols.max(1)),
        theme.header(),
    )];
    for row in 0..top_rows {
        let spans: Vec<Span> = marks[row * top_cols..(row + 1) * top_cols]
            .iter()
            .map(|m| match *m {
                TopMark::Outside => Span::raw(" "),
                TopMark::Tower(i) => Span::styled(
                    (i + 1).to_string(),
                    theme.fg(Color::Magenta).add_modifier(Modifier::BOLD),
                ),
                TopMark::Column { ring, sector } => shade(
                    shades.top[(ring * spec.sectors + sector) as usize],
                    top_scale,
                    ring == cursor.ring && sector == cursor.sector,
                ),
            })
            .collect();
        lines.push(Line::from(spans));
    }
    frame.render_widget(
        Paragraph::new(lines),
        Rect {
            width: top_cols as u16,
            ..area
        },
    );
    if side_cols < 4 {
        return;
    }
    // side view
    let cells = side_view(grid, side_cols, rows);
    let title = format!(
        "side: r 0–{} mm →, z {}–{} mm ↑, all θ",
        short(grid.radius_mm),
        short(grid.z_min_mm),
        short(grid.z_max_mm)
    );
    let mut lines = vec![Line::styled(
        cut(&text(app, &title), side_cols),
        theme.header(),
    )];
    for row in 0..rows {
        let spans: Vec<Span> = cells[row * side_cols..(row + 1) * side_cols]
            .iter()
            .map(|&(ring, layer)| {
                shade(
                    shades.side[(ring * spec.layers + layer) as usize],
                    side_scale,
                    ring == cursor.ring && layer == cursor.layer,
                )
            })
            .collect();
        lines.push(Line::from(spans));
    }
    frame.render_widget(
        Paragraph::new(lines),
        Rect {
            x: area.x + (top_cols + gap) as u16,
            width: side_cols as u16,
            ..area
        },
    );
}

/// A shade of the views: the magnitude that picks its ramp level, and for
/// a Δ whether it is beyond 2u and which way.
type Shade = Option<(f64, Option<Beyond>)>;

/// A Δ against the marked configuration: within 2u (drawn [`WITHIN`]), or
/// beyond it, higher (shaded) or lower (shaded in reverse video).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Beyond {
    Within,
    Higher,
    Lower,
}

/// The symbol of a Δ within 2u: no difference beyond the noise.
const WITHIN: &str = "=";

/// What the views shade: `[ring][sector]` of the top view, `[ring][layer]`
/// of the side view.
struct Shades {
    top: Vec<Shade>,
    side: Vec<Shade>,
}

impl Shades {
    /// |statistic| of the map, or with `delta` |Δ| against the marked
    /// configuration's map (the cells of each pooled, as `compare` pools
    /// them), `+` or `−` beyond 2u.
    fn of(app: &App, map: &WorkspaceMap, sums: &MapSummaries, ri: usize, delta: bool) -> Shades {
        let statistic = app.session.statistic;
        let spec = map.grid.spec;
        let of = |cells: &mut dyn Iterator<Item = usize>, summary: &crate::mc::Summary| -> Shade {
            if !delta {
                return shaded(summary, statistic).map(|v| (v, None));
            }
            let cells: Vec<usize> = cells.collect();
            let d = app.map_cells_delta(cells)?;
            let v = d.delta.value;
            let beyond = match (d.significant(), v > 0.0) {
                (false, _) => Beyond::Within,
                (true, true) => Beyond::Higher,
                (true, false) => Beyond::Lower,
            };
            v.is_finite().then_some((v.abs(), Some(beyond)))
        };
        let mut top = Vec::with_capacity((spec.rings * spec.sectors) as usize);
        let mut side = Vec::with_capacity((spec.rings * spec.layers) as usize);
        for ring in 0..spec.rings {
            for sector in 0..spec.sectors {
                top.push(of(
                    &mut map.column(ring, sector),
                    sums.column(ring, sector, ri),
                ));
            }
            for layer in 0..spec.layers {
                side.push(of(
                    &mut map.ring_layer(ring, layer),
                    sums.side(ring, layer, ri),
                ));
            }
        }
        Shades { top, side }
    }
}

/// The Δ of the cell under the cursor (`c`) against the marked
/// configuration, with both sides, and how many cells differ beyond 2u;
/// `true`: the line is the cursor's.
fn delta_lines(
    app: &App,
    map: &WorkspaceMap,
    c: usize,
    (label, marked): (&str, &str),
    w: usize,
) -> Vec<(String, bool)> {
    let statistic = app.session.statistic;
    let unit = app.view.response.unit();
    let mut out = Vec::new();
    if let Some(d) = app.map_cell_delta(c) {
        let verdict = if d.significant() {
            "beyond 2u"
        } else {
            "within 2u"
        };
        let full = format!(
            "Δ {statistic} {} {unit} ({label} {} − {marked} {}), {verdict}",
            sig_u(d.delta.value, d.delta.u),
            sig_u(d.b.value, d.b.u),
            sig_u(d.a.value, d.a.u),
        );
        let line = if full.chars().count() <= w {
            full
        } else {
            format!(
                "Δ {statistic} {} {unit}, {verdict}",
                sig_u(d.delta.value, d.delta.u)
            )
        };
        out.push((line, true));
    }
    let deltas: Vec<_> = (0..map.grid.cells())
        .filter_map(|cell| app.map_cell_delta(cell))
        .collect();
    let beyond = deltas.iter().filter(|d| d.significant()).count();
    let lower = deltas
        .iter()
        .filter(|d| d.significant() && d.delta.value < 0.0)
        .count();
    out.push((
        format!(
            "{beyond} of {} cells with |Δ| > 2u(Δ) ({} higher, {lower} lower), as compare --map",
            deltas.len(),
            beyond - lower
        ),
        false,
    ));
    out
}
