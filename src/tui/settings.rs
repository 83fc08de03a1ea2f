//! The settings edited outside the setup pane: the study's checks (in the
//! checks view) and the analysis settings alpha and pool_order (in the
//! analysis view). Like `setup_fields`, this only reads cells as text and
//! parses an edit into the study; every rule is `Study::validate`'s.
//!
//! These belong with the setup fields in the study schema's one list of
//! settings once it has one; until then they live here so the setup
//! fields' module keeps its public API.

use crate::study::{Check, Response, Statistic, Study};

/// One editable cell of the checks or analysis view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setting {
    CheckResponse(usize),
    CheckStatistic(usize),
    CheckLimit(usize),
    Alpha,
    PoolOrder,
}

/// The cells of check `i`, left to right.
pub fn check_cells(i: usize) -> [Setting; 3] {
    [
        Setting::CheckResponse(i),
        Setting::CheckStatistic(i),
        Setting::CheckLimit(i),
    ]
}

/// The analysis view's settings, top to bottom.
pub const ANALYSIS: [Setting; 2] = [Setting::Alpha, Setting::PoolOrder];

/// Whether Enter cycles the value instead of opening a text editor.
pub fn is_choice(setting: Setting) -> bool {
    matches!(
        setting,
        Setting::CheckResponse(_) | Setting::CheckStatistic(_)
    )
}

/// The preset key of a setting, as `Study::validate` names it.
pub fn key(setting: Setting) -> String {
    match setting {
        Setting::CheckResponse(i) => format!("check[{}].response", i + 1),
        Setting::CheckStatistic(i) => format!("check[{}].statistic", i + 1),
        Setting::CheckLimit(i) => format!("check[{}] limit", i + 1),
        Setting::Alpha => "analysis.alpha".into(),
        Setting::PoolOrder => "analysis.pool_order".into(),
    }
}

/// The text of a cell.
pub fn text(study: &Study, setting: Setting) -> String {
    let check = |i: usize| study.checks.get(i);
    match setting {
        Setting::CheckResponse(i) => check(i).map(|c| c.response.to_string()),
        Setting::CheckStatistic(i) => check(i).map(|c| c.statistic.to_string()),
        Setting::CheckLimit(i) => check(i).map(|c| format!("{}", c.limit)),
        Setting::Alpha => Some(format!("{}", study.analysis.alpha)),
        Setting::PoolOrder => Some(study.analysis.pool_order.to_string()),
    }
    .unwrap_or_default()
}

/// The next of `all` after `x` (the first when `x` is not in it).
fn next<T: Copy + PartialEq>(all: &[T], x: T) -> T {
    match all.iter().position(|y| *y == x) {
        Some(i) => all[(i + 1) % all.len()],
        None => all[0],
    }
}

const STATISTICS: [Statistic; 4] = [
    Statistic::Std,
    Statistic::Mean,
    Statistic::Rms,
    Statistic::P95,
];

/// Writes `text` into `setting` of `study` (a choice steps to the next
/// value: responses the study simulates, then the statistics). Only
/// parsing errors come back here; the caller validates the whole study.
pub fn apply(study: &mut Study, setting: Setting, text: &str) -> Result<(), String> {
    let missing = || "that check no longer exists".to_string();
    let t = text.trim();
    match setting {
        Setting::CheckResponse(i) => {
            let responses = study.responses();
            let c = study.checks.get_mut(i).ok_or_else(missing)?;
            c.response = next(&responses, c.response);
        }
        Setting::CheckStatistic(i) => {
            let c = study.checks.get_mut(i).ok_or_else(missing)?;
            c.statistic = next(&STATISTICS, c.statistic);
        }
        Setting::CheckLimit(i) => {
            let x: f64 = t.parse().map_err(|_| format!("`{t}` is not a number"))?;
            study.checks.get_mut(i).ok_or_else(missing)?.limit = x;
        }
        Setting::Alpha => {
            study.analysis.alpha = t.parse().map_err(|_| format!("`{t}` is not a number"))?;
        }
        Setting::PoolOrder => {
            study.analysis.pool_order = t
                .parse()
                .map_err(|_| format!("`{t}` is not a whole number in 0..={}", u32::MAX))?;
        }
    }
    Ok(())
}

/// The check `a` adds: the first response the study simulates that no
/// check covers yet (else `et`), on p95, limited to `limit` (the caller
/// passes the worst value on screen, or 100 µm / arcsec).
pub fn new_check(study: &Study, limit: Option<f64>) -> Check {
    let responses = study.responses();
    let response = responses
        .iter()
        .copied()
        .find(|r| !study.checks.iter().any(|c| c.response == *r) && *r == Response::Et)
        .or_else(|| {
            responses
                .iter()
                .copied()
                .find(|r| !study.checks.iter().any(|c| c.response == *r))
        })
        .unwrap_or(Response::Et);
    Check {
        response,
        statistic: Statistic::P95,
        limit: limit.filter(|l| l.is_finite() && *l > 0.0).unwrap_or(100.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choices_cycle_and_text_parses() {
        let mut s = Study::default();
        s.checks.push(new_check(&s, None));
        assert_eq!(s.checks[0].response, Response::Et);
        assert_eq!(s.checks[0].limit, 100.0);
        apply(&mut s, Setting::CheckStatistic(0), "").unwrap();
        assert_eq!(s.checks[0].statistic, Statistic::Std);
        apply(&mut s, Setting::CheckResponse(0), "").unwrap();
        assert_ne!(s.checks[0].response, Response::Et);
        assert!(s.responses().contains(&s.checks[0].response));
        apply(&mut s, Setting::CheckLimit(0), " 12.5 ").unwrap();
        assert_eq!(text(&s, Setting::CheckLimit(0)), "12.5");
        assert!(
            apply(&mut s, Setting::Alpha, "x")
                .unwrap_err()
                .contains("not a number")
        );
        apply(&mut s, Setting::PoolOrder, "4").unwrap();
        assert_eq!(s.analysis.pool_order, 4);
        assert!(apply(&mut s, Setting::CheckLimit(3), "1").is_err());
    }
}
