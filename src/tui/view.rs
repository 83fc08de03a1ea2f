//! What each pane shows and where its cursor is: the focus, the selected
//! response, and one small state per pane (setup cell, configuration order
//! and cursor, effects, Pareto and help scroll, histogram pooling).
//!
//! Nothing here knows about runs or files; a pane's state changes only
//! through its own methods, given the data it needs (setup rows, values).
//! A new pane is a [`Pane`] variant, a state struct here and a field in
//! [`View`].

use std::cell::Cell;

use crate::mc::map::{self, MapSpec};
use crate::study::{CheckVerdict, Response};

use super::setup_fields::{Field, Row};

/// The panes, in Tab order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pane {
    Setup,
    Pareto,
    Effects,
    Histogram,
    Configs,
}

impl Pane {
    pub const ALL: [Pane; 5] = [
        Pane::Setup,
        Pane::Pareto,
        Pane::Effects,
        Pane::Histogram,
        Pane::Configs,
    ];

    /// The next pane in Tab order (`forward`) or the previous one.
    pub fn step(self, forward: bool) -> Pane {
        let i = Pane::ALL.iter().position(|p| *p == self).unwrap_or(0);
        let n = Pane::ALL.len();
        Pane::ALL[if forward {
            (i + 1) % n
        } else {
            (i + n - 1) % n
        }]
    }
}

/// The view state of all panes.
#[derive(Clone, Debug)]
pub struct View {
    pub focus: Pane,
    /// Which of Effects / Histogram shares the lower right at small sizes.
    pub lower_right: Pane,
    /// The response the Pareto, effects, histogram and configurations show.
    pub response: Response,
    pub setup: SetupView,
    pub configs: ConfigsView,
    pub effects: EffectsView,
    pub histogram: HistogramView,
    /// The Pareto pane's first bar shown.
    pub pareto: Scroll,
    /// What the Pareto pane's bars rank.
    pub pareto_rank: ParetoRank,
    /// The help overlay's first row shown.
    pub help: Scroll,
    /// The message log's scroll.
    pub log: Scroll,
    /// The checks, analysis or map view, when one is open over the panes.
    pub overlay: Option<Overlay>,
    pub checks: ChecksView,
    pub analysis: AnalysisView,
    pub map: MapView,
    pub allocation: AllocationView,
    /// The calibration view's scroll.
    pub calibration: Scroll,
    pub sobol: SobolView,
}

/// A view opened over the panes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overlay {
    Checks,
    Analysis,
    Map,
    /// The tolerance allocation (`O`).
    Allocation,
    /// A calibrated study's fit (`F`).
    Calibration,
    /// The Sobol indices of the selected configuration (`S`).
    Sobol,
}

/// The Sobol view: the groups folded (each one line) or unfolded (each
/// followed by its inputs), and the scroll of its lines.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SobolView {
    pub unfolded: bool,
    pub scroll: Scroll,
}

/// The checks view: the cell under the cursor (row = check, col = cell).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChecksView {
    pub row: usize,
    pub col: usize,
}

impl ChecksView {
    /// Moves within `n` checks of 3 cells each.
    pub fn move_by(&mut self, dx: isize, dy: isize, n: usize) {
        self.row = (self.row as isize + dy).clamp(0, n.saturating_sub(1) as isize) as usize;
        self.col = (self.col as isize + dx).clamp(0, 2) as usize;
    }
}

/// The allocation view: the check whose contributions are drawn as bars,
/// and the scroll of its lines.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AllocationView {
    pub check: usize,
    pub scroll: Scroll,
}

/// The analysis view: the setting under the cursor and the tables' scroll.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AnalysisView {
    pub setting: usize,
    pub scroll: Scroll,
}

/// The map view: the cell under the cursor, and whether the cursor
/// follows the worst cell (until it is moved).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapView {
    pub cursor: map::Cell,
    pub follow: bool,
    /// `d`: the map shows Δ per cell against the marked configuration
    /// (while one is marked).
    pub delta: bool,
}

impl Default for MapView {
    fn default() -> MapView {
        MapView {
            cursor: map::Cell::default(),
            follow: true,
            delta: false,
        }
    }
}

impl MapView {
    /// Moves on the top view's screen (`dx` right, `dy` up: the cell
    /// beside, [`MapSpec::beside`]) and `layers` up, within `spec`; the
    /// cursor stops following.
    pub fn move_by(&mut self, spec: MapSpec, dx: i8, dy: i8, layers: i64) {
        let c = &mut self.cursor;
        let last = |n: u32| n.max(1) - 1;
        c.ring = c.ring.min(last(spec.rings));
        c.sector = c.sector.min(last(spec.sectors));
        c.layer = (i64::from(c.layer) + layers).clamp(0, i64::from(last(spec.layers))) as u32;
        if (dx, dy) != (0, 0) {
            *c = spec.beside(*c, dx, dy);
        }
        self.follow = false;
    }
}

impl Default for View {
    fn default() -> View {
        View {
            focus: Pane::Setup,
            lower_right: Pane::Histogram,
            response: Response::Et,
            setup: SetupView { row: 1, col: 0 },
            configs: ConfigsView::default(),
            effects: EffectsView::default(),
            histogram: HistogramView::default(),
            pareto: Scroll::default(),
            pareto_rank: ParetoRank::default(),
            help: Scroll::default(),
            log: Scroll::default(),
            overlay: None,
            checks: ChecksView::default(),
            analysis: AnalysisView::default(),
            map: MapView::default(),
            allocation: AllocationView::default(),
            calibration: Scroll::default(),
            sobol: SobolView::default(),
        }
    }
}

impl View {
    /// Focuses `pane`; Effects and Histogram also take the shared slot.
    pub fn set_focus(&mut self, pane: Pane) {
        self.focus = pane;
        if matches!(pane, Pane::Effects | Pane::Histogram) {
            self.lower_right = pane;
        }
    }

    /// Shows interactions instead of main effects, or back.
    pub fn toggle_interactions(&mut self) {
        self.effects.interactions = !self.effects.interactions;
        self.effects.scroll = Scroll::default();
        if self.focus != Pane::Effects {
            self.lower_right = Pane::Effects;
        }
    }
}

/// The setup pane: the cell under the cursor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SetupView {
    /// Row of [`super::setup_fields::rows`] (never a section title).
    pub row: usize,
    /// Cell in the row (clamped to the row's cells when read).
    pub col: usize,
}

impl SetupView {
    /// The cell under the cursor.
    pub fn field(&self, rows: &[Row]) -> Option<Field> {
        rows.get(self.row)
            .and_then(|r| r.cells.get(self.col.min(r.cells.len().saturating_sub(1))))
            .copied()
    }

    /// Moves `dy` editable rows (section titles are skipped) and `dx` cells.
    pub fn move_by(&mut self, rows: &[Row], dx: isize, dy: isize) {
        if dy != 0 {
            let n = rows.len() as isize;
            let mut i = self.row as isize;
            let step = dy.signum();
            let mut left = dy.abs();
            while left > 0 {
                let mut j = i + step;
                while j >= 0 && j < n && rows[j as usize].section {
                    j += step;
                }
                if j < 0 || j >= n {
                    break;
                }
                i = j;
                left -= 1;
            }
            self.row = i as usize;
        }
        if dx != 0 {
            let n = rows.get(self.row).map_or(1, |r| r.cells.len().max(1));
            self.col = (self.col.min(n - 1) as isize + dx).clamp(0, n as isize - 1) as usize;
        }
    }

    /// Keeps the cursor on an editable row after the rows changed, looking
    /// `forward` (down) first or up.
    pub fn clamp(&mut self, rows: &[Row], forward: bool) {
        if rows.is_empty() {
            return;
        }
        self.row = self.row.min(rows.len() - 1);
        if rows[self.row].section {
            let found = if forward {
                (self.row..rows.len()).find(|i| !rows[*i].section)
            } else {
                (0..=self.row).rev().find(|i| !rows[*i].section)
            };
            if let Some(i) = found.or_else(|| (0..rows.len()).find(|i| !rows[*i].section)) {
                self.row = i;
            }
        }
    }
}

/// Sort order of the configurations pane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SortMode {
    /// Standard (Yates) order.
    Yates,
    Ascending,
    Descending,
    /// Failing configurations first, then by value.
    FailingFirst,
}

impl SortMode {
    pub fn name(self) -> &'static str {
        match self {
            SortMode::Yates => "yates",
            SortMode::Ascending => "value ↑",
            SortMode::Descending => "value ↓",
            SortMode::FailingFirst => "fail first",
        }
    }

    pub fn next(self) -> SortMode {
        match self {
            SortMode::Yates => SortMode::Ascending,
            SortMode::Ascending => SortMode::Descending,
            SortMode::Descending => SortMode::FailingFirst,
            SortMode::FailingFirst => SortMode::Yates,
        }
    }
}

/// The configurations pane: display order, cursor and the chosen one. The
/// histogram pane follows the same cursor.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigsView {
    pub sort: SortMode,
    /// Configuration indices in display order.
    pub order: Vec<usize>,
    /// Position of the cursor in `order`.
    pub cursor: usize,
    pub chosen: Option<usize>,
    /// The configuration the others are compared with (`m`): the pane
    /// shows each one's B − A ± u against it, the histogram overlays it.
    pub marked: Option<usize>,
    /// The filter (`/`) the pane lists the configurations through.
    pub filter: Option<super::filter::Filter>,
    /// Configurations of the results, listed or not.
    pub total: usize,
}

impl Default for ConfigsView {
    fn default() -> ConfigsView {
        ConfigsView {
            sort: SortMode::Yates,
            order: Vec::new(),
            cursor: 0,
            chosen: None,
            marked: None,
            filter: None,
            total: 0,
        }
    }
}

impl ConfigsView {
    /// The configuration under the cursor.
    pub fn selected(&self) -> Option<usize> {
        self.order.get(self.cursor).copied()
    }

    /// Forgets the cursor, the choice, the mark and the filter (the design changed).
    pub fn reset(&mut self) {
        self.chosen = None;
        self.marked = None;
        self.cursor = 0;
        self.filter = None;
    }

    pub fn move_by(&mut self, dy: isize) {
        let n = self.order.len();
        if n > 0 && dy != 0 {
            self.cursor = (self.cursor as isize + dy).clamp(0, n as isize - 1) as usize;
        }
    }

    /// Sorts the configurations by `value` (per configuration; NaN, nothing
    /// counted yet, last) and `pass`, keeping the cursor on the same one.
    /// Only the configurations `listed` are kept (the filter's).
    pub fn reorder(
        &mut self,
        value: &[f64],
        pass: &[Option<CheckVerdict>],
        listed: &dyn Fn(usize) -> bool,
    ) {
        let keep = self.selected();
        self.total = value.len();
        let mut order: Vec<usize> = (0..value.len()).filter(|c| listed(*c)).collect();
        let n = order.len();
        let ascending = |a: &usize, b: &usize| {
            let (x, y) = (value[*a], value[*b]);
            x.is_nan().cmp(&y.is_nan()).then(x.total_cmp(&y))
        };
        match self.sort {
            SortMode::Yates => {}
            SortMode::Ascending => order.sort_by(ascending),
            SortMode::Descending => order.sort_by(|a, b| {
                let (x, y) = (value[*a], value[*b]);
                x.is_nan().cmp(&y.is_nan()).then(y.total_cmp(&x))
            }),
            SortMode::FailingFirst => {
                let rank = |c: usize| match pass.get(c).copied().flatten() {
                    Some(v) if !v.passes() => 0,
                    None => 1,
                    Some(_) => 2,
                };
                order.sort_by(|a, b| rank(*a).cmp(&rank(*b)).then(ascending(b, a)));
            }
        }
        self.order = order;
        self.cursor = keep
            .and_then(|k| self.order.iter().position(|c| *c == k))
            .unwrap_or(0)
            .min(n.saturating_sub(1));
    }
}

/// The first line a scrolling list shows. The drawing records how long
/// the list was and how many lines fit, so scrolling stops where the last
/// line is in sight instead of scrolling on through lines already shown.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Scroll {
    offset: usize,
    len: Cell<usize>,
    page: Cell<usize>,
}

impl Scroll {
    /// Scrolls `dy` lines within the list as last drawn.
    pub fn by(&mut self, dy: isize) {
        let max = self.len.get().saturating_sub(self.page.get().max(1));
        self.offset = (self.offset.min(max) as isize + dy).clamp(0, max as isize) as usize;
    }

    /// The first of `len` lines to draw when `page` of them fit; remembers
    /// both for the next scroll.
    pub fn first(&self, len: usize, page: usize) -> usize {
        self.len.set(len);
        self.page.set(page);
        self.offset.min(len.saturating_sub(page))
    }

    pub fn reset(&mut self) {
        self.offset = 0;
    }

    /// Shows the last lines, however many there are at the next draw.
    pub fn scroll_to_end(&mut self) {
        self.offset = usize::MAX;
    }
}

/// The effects pane: main effects or interactions, and the first line shown.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EffectsView {
    pub interactions: bool,
    pub scroll: Scroll,
}

/// What the Pareto pane ranks: the analysis's own bars (|t| against t crit
/// where the design has pure error, |effect| against Lenth's ME where it
/// has none), |effect|, or the share of the total sum of squares.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ParetoRank {
    #[default]
    Analysis,
    Effect,
    Percent,
}

impl ParetoRank {
    /// The next ranking; where the analysis's bars are already |effect|
    /// (`standardized` false), `Effect` is skipped.
    pub fn next(self, standardized: bool) -> ParetoRank {
        match self {
            ParetoRank::Analysis if standardized => ParetoRank::Effect,
            ParetoRank::Analysis | ParetoRank::Effect => ParetoRank::Percent,
            ParetoRank::Percent => ParetoRank::Analysis,
        }
    }
}

/// The histogram pane: the selected configuration or all pooled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HistogramView {
    pub pooled: bool,
}
