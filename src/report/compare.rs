//! The report of `deltatol compare`: text, JSON (these types are the
//! documented schema, docs/compare.md) and CSV (one row per view and
//! difference).

use serde::Serialize;

use crate::compare::{Delta, Pairing, Unpaired};
use crate::report::number::{sig, sig_u};

/// One side of the comparison as reported.
#[derive(Clone, Debug, Serialize)]
pub struct SideReport {
    /// The preset's name and where it came from (name or path).
    pub preset: String,
    pub source: String,
    /// The configuration's label in its own design.
    pub config: String,
    /// The configuration's cost from the factors' cost models (absent
    /// without them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
    pub checks: Vec<SideCheck>,
    /// `done`, or `cancelled` when the run was stopped.
    pub state: &'static str,
    pub samples: u64,
    pub infeasible: u64,
}

/// A check of either preset, scored on one side.
#[derive(Clone, Debug, Serialize)]
pub struct SideCheck {
    pub response: &'static str,
    pub statistic: &'static str,
    pub unit: &'static str,
    pub limit: f64,
    /// The value on this side (null without data: the check fails).
    pub value: f64,
    pub u: f64,
    pub pass: bool,
}

/// One row of differences.
#[derive(Clone, Debug, Serialize)]
pub struct DeltaReport {
    pub response: &'static str,
    pub unit: &'static str,
    pub statistic: &'static str,
    pub a: f64,
    pub u_a: f64,
    pub b: f64,
    pub u_b: f64,
    /// B − A.
    pub delta: f64,
    /// Its uncertainty from the paired batches (the independent one when
    /// unpaired).
    pub u_delta: f64,
    pub delta_percent: f64,
    /// √(u_a² + u_b²): two independent runs.
    pub u_independent: f64,
    /// u_independent / u_delta (null when u_delta is 0).
    pub variance_reduction: f64,
    /// Correlation of the sides' batch influences (0 when unpaired).
    pub correlation: f64,
    /// |delta| > 2 u_delta.
    pub significant: bool,
}

impl From<&Delta> for DeltaReport {
    fn from(d: &Delta) -> Self {
        DeltaReport {
            response: d.response.name(),
            unit: d.response.unit(),
            statistic: d.statistic.name(),
            a: d.a.value,
            u_a: d.a.u,
            b: d.b.value,
            u_b: d.b.u,
            delta: d.delta.value,
            u_delta: d.delta.u,
            delta_percent: d.percent(),
            u_independent: d.u_independent,
            variance_reduction: d.variance_reduction(),
            correlation: d.correlation,
            significant: d.significant(),
        }
    }
}

/// The differences of one view of the robots.
#[derive(Clone, Debug, Serialize)]
pub struct ViewReport {
    /// `as built` (no calibration), `calibrated` or `uncalibrated` (the same
    /// robots before their calibration).
    pub robots: &'static str,
    pub deltas: Vec<DeltaReport>,
}

/// How the sides are paired.
#[derive(Clone, Debug, Serialize)]
pub struct PairingReport {
    pub paired: bool,
    /// Why not, when not (a setting that differs, or `--unpaired`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Parameters drawn on both sides (paired draws) or on one only.
    pub shared: Vec<String>,
    pub only_a: Vec<String>,
    pub only_b: Vec<String>,
    pub shared_fraction: f64,
}

impl PairingReport {
    pub fn new(pairing: &Pairing, unpaired: Option<&Unpaired>, forced: bool) -> Self {
        let names = |p: &[crate::study::Param]| p.iter().map(|p| p.to_string()).collect();
        let reason = match (unpaired, forced) {
            (Some(u), _) => Some(u.to_string()),
            (None, true) => Some("--unpaired".to_string()),
            (None, false) => None,
        };
        PairingReport {
            paired: reason.is_none(),
            reason,
            shared: names(&pairing.shared),
            only_a: names(&pairing.only_a),
            only_b: names(&pairing.only_b),
            shared_fraction: pairing.shared_fraction(),
        }
    }
}

/// The difference of one cell of the working volume.
#[derive(Clone, Debug, Serialize)]
pub struct CellDelta {
    pub ring: u32,
    pub sector: u32,
    pub layer: u32,
    /// Target positions (robots × targets in a calibrated study) in the
    /// cell, on side A (the same positions as on side B when paired).
    pub positions: u64,
    pub a: f64,
    pub u_a: f64,
    pub b: f64,
    pub u_b: f64,
    pub delta: f64,
    /// null when a side's trials are in fewer than 4 batches.
    pub u_delta: f64,
    pub significant: bool,
}

/// `--map`: B − A per cell.
#[derive(Clone, Debug, Serialize)]
pub struct MapDeltaReport {
    pub response: &'static str,
    pub unit: &'static str,
    pub statistic: &'static str,
    pub rings: u32,
    pub sectors: u32,
    pub layers: u32,
    /// Cells (in the map's ring, sector, layer order).
    pub cells: Vec<CellDelta>,
    /// Cells with |Δ| > 2u(Δ).
    pub beyond_2u: usize,
    /// Cells with no u(Δ) (too few positions).
    pub thin: usize,
    /// Where each side's statistics (`a`, `b`, `views`, their checks) come
    /// from with `--map`: [`MAP_STATISTICS`].
    pub statistics_from: &'static str,
}

/// `--map`'s [`MapDeltaReport::statistics_from`]: the map run is each
/// side's only run.
pub const MAP_STATISTICS: &str = "map cells pooled";

/// The report of `deltatol compare`.
#[derive(Clone, Debug, Serialize)]
pub struct CompareReport {
    pub a: SideReport,
    pub b: SideReport,
    pub seed: u64,
    pub positions: u32,
    pub samples: u32,
    pub pairing: PairingReport,
    pub views: Vec<ViewReport>,
    /// The differences beyond 2u, as `view response statistic` (empty: no
    /// difference beyond the Monte Carlo uncertainty).
    pub beyond_2u: Vec<String>,
    /// With `--map`: the difference per cell.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<MapDeltaReport>,
    pub seconds: f64,
    pub threads: usize,
}

impl CompareReport {
    /// Fills `beyond_2u` from the views.
    pub fn with_verdict(mut self) -> Self {
        let several = self.views.len() > 1;
        self.beyond_2u = self
            .views
            .iter()
            .flat_map(|v| {
                v.deltas.iter().filter(|d| d.significant).map(move |d| {
                    if several {
                        format!("{} {} {}", v.robots, d.response, d.statistic)
                    } else {
                        format!("{} {}", d.response, d.statistic)
                    }
                })
            })
            .collect();
        self
    }
}

/// A signed number with four significant digits.
fn signed(x: f64) -> String {
    let s = sig(x);
    if x > 0.0 { format!("+{s}") } else { s }
}

/// The text report.
pub fn text(r: &CompareReport) -> String {
    let mut out = String::new();
    let side = |name: &str, s: &SideReport| {
        format!(
            "  {name}: {} ({}), configuration {}{}\n",
            s.preset,
            s.source,
            s.config,
            s.cost
                .map_or(String::new(), |c| format!(", cost {}", sig(c)))
        )
    };
    out.push_str("deltatol compare: B − A\n");
    out.push_str(&side("A", &r.a));
    out.push_str(&side("B", &r.b));
    out.push_str(&format!(
        "  seed {}, {} positions × {} trials per side\n",
        r.seed, r.positions, r.samples
    ));
    let p = &r.pairing;
    match &p.reason {
        None => out.push_str(&format!(
            "Paired: the same targets and draws; {} of {} sources shared ({} only in A, {} only in B, drawn independently)\n",
            p.shared.len(),
            p.shared.len() + p.only_a.len() + p.only_b.len(),
            p.only_a.len(),
            p.only_b.len()
        )),
        Some(why) => out.push_str(&format!(
            "Not paired ({why}): u(Δ) is that of two independent runs\n"
        )),
    }
    for view in &r.views {
        out.push_str(&format!("\nRobots {}:\n", view.robots));
        out.push_str(&format!(
            "  {:<16} {:>20} {:>20} {:>22} {:>9} {:>7}\n",
            "response", "A", "B", "Δ = B − A", "Δ %", "u gain"
        ));
        for d in &view.deltas {
            let name = format!("{} {} {}", d.response, d.statistic, d.unit);
            let mark = if d.significant { " *" } else { "" };
            out.push_str(&format!(
                "  {:<16} {:>20} {:>20} {:>22} {:>9} {:>7}{mark}\n",
                name,
                sig_u(d.a, d.u_a),
                sig_u(d.b, d.u_b),
                signed_u(d.delta, d.u_delta),
                if d.delta_percent.is_finite() {
                    format!("{:+.1} %", d.delta_percent)
                } else {
                    "—".into()
                },
                if d.variance_reduction.is_finite() {
                    format!("{:.1}×", d.variance_reduction)
                } else {
                    "—".into()
                },
            ));
        }
    }
    out.push_str("  (* |Δ| > 2u(Δ); u gain: u of two independent runs over the paired u(Δ))\n");
    let checks = |s: &SideReport| -> String {
        s.checks
            .iter()
            .map(|c| {
                format!(
                    "{} {} ≤ {} {}: {} {}",
                    c.response,
                    c.statistic,
                    sig(c.limit),
                    c.unit,
                    sig_u(c.value, c.u),
                    if c.pass { "pass" } else { "FAIL" }
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    if !r.a.checks.is_empty() {
        out.push_str(&format!("\nChecks A: {}\n", checks(&r.a)));
        out.push_str(&format!("Checks B: {}\n", checks(&r.b)));
    }
    if let Some(m) = &r.map {
        out.push_str(&map_text(m));
    }
    out.push('\n');
    out.push_str(&verdict_line(r));
    out.push('\n');
    out
}

/// Δ ± u with a sign.
fn signed_u(x: f64, u: f64) -> String {
    let s = sig_u(x, u);
    if x > 0.0 { format!("+{s}") } else { s }
}

/// "Verdict: …" naming every difference beyond 2u, or saying there is none.
pub fn verdict_line(r: &CompareReport) -> String {
    if r.beyond_2u.is_empty() {
        "Verdict: no difference beyond the Monte Carlo uncertainty (|Δ| ≤ 2u(Δ) everywhere)".into()
    } else {
        let several = r.views.len() > 1;
        let named: Vec<String> = r
            .views
            .iter()
            .flat_map(|v| {
                v.deltas.iter().filter(|d| d.significant).map(move |d| {
                    let view = if several {
                        format!("{} ", v.robots)
                    } else {
                        String::new()
                    };
                    format!(
                        "{view}{} {} {} {}",
                        d.response,
                        d.statistic,
                        signed(d.delta),
                        d.unit
                    )
                })
            })
            .collect();
        format!(
            "Verdict: B differs from A beyond 2u in {}",
            named.join(", ")
        )
    }
}

/// The CSV: one row per view and difference; a non-finite value is empty.
pub fn csv(r: &CompareReport) -> String {
    let number = |v: f64| {
        if v.is_finite() {
            format!("{v:?}")
        } else {
            String::new()
        }
    };
    let mut out = String::from(
        "robots,response,unit,statistic,a,u_a,b,u_b,delta,u_delta,delta_percent,u_independent,variance_reduction,correlation,significant\n",
    );
    for v in &r.views {
        for d in &v.deltas {
            let cells = [
                v.robots.to_string(),
                d.response.to_string(),
                d.unit.to_string(),
                d.statistic.to_string(),
                number(d.a),
                number(d.u_a),
                number(d.b),
                number(d.u_b),
                number(d.delta),
                number(d.u_delta),
                number(d.delta_percent),
                number(d.u_independent),
                number(d.variance_reduction),
                number(d.correlation),
                d.significant.to_string(),
            ];
            out.push_str(&cells.join(","));
            out.push('\n');
        }
    }
    out
}

/// Cells named in the text of `--map`.
const CELLS_NAMED: usize = 5;

/// The text of `--map`: how many cells differ, and the largest.
fn map_text(m: &MapDeltaReport) -> String {
    let mut out = format!(
        "\nMap of {} {} ({} rings × {} sectors × {} layers): {} of {} cells differ beyond 2u",
        m.response,
        m.statistic,
        m.rings,
        m.sectors,
        m.layers,
        m.beyond_2u,
        m.cells.len(),
    );
    if m.thin > 0 {
        out.push_str(&format!(" ({} cells too thin for a u)", m.thin));
    }
    out.push_str(
        "\n(each side's statistics above are its map's cells pooled: the trials of its run, \
         the mean, std and rms equal to it up to rounding)\n",
    );
    let mut beyond: Vec<&CellDelta> = m.cells.iter().filter(|c| c.significant).collect();
    beyond.sort_by(|x, y| y.delta.abs().total_cmp(&x.delta.abs()));
    for c in beyond.iter().take(CELLS_NAMED) {
        out.push_str(&format!(
            "  ring {} sector {} layer {}: {} {} ({} positions)\n",
            c.ring,
            c.sector,
            c.layer,
            signed_u(c.delta, c.u_delta),
            m.unit,
            c.positions
        ));
    }
    if beyond.len() > CELLS_NAMED {
        out.push_str(&format!("  … {} more\n", beyond.len() - CELLS_NAMED));
    }
    out
}
