//! Re-analysis without a rerun. The `[analysis]` settings (alpha,
//! pool_order, the statistic) and the checks only read a run's results:
//! the Monte Carlo does not use them. An edit of them is applied to the
//! results in memory at once — the analysis of the same table again, the
//! checks' verdicts from the same statistics — so every pane shows the
//! edited limit and alpha together, never an old verdict beside a new one,
//! and a run going on is not restarted.

use std::sync::Arc;

use crate::mc::Snapshot;
use crate::mc::analyze::{TableAnalysisError, analyze_table};
use crate::study::Study;

use super::digest::{Alternate, Digest};

/// `run` with the analysis settings and the checks of `edited`: what a run
/// of `run` reads as when analysed under the edited settings.
pub fn with_analysis_of(run: &Study, edited: &Study) -> Study {
    Study {
        analysis: edited.analysis.clone(),
        checks: edited.checks.clone(),
        ..run.clone()
    }
}

/// Whether a run of `a` is a run of `b`: they differ at most in what only
/// reads the results (analysis settings and checks).
pub fn same_run(a: &Study, b: &Study) -> bool {
    with_analysis_of(a, b) == *b
}

/// Whether the results of a run of `run` need re-analysing to show the
/// settings of `edited`.
pub fn differs(run: &Study, edited: &Study) -> bool {
    run.analysis != edited.analysis || run.checks != edited.checks
}

/// A run's snapshot and digest analysed under the analysis settings and checks of `edited`:
/// the analysis again (only when an analysis setting changed) and the
/// checks' verdicts, of both views of a calibrated run. The statistics,
/// histograms and the rest of the digest are kept.
pub fn reanalysed(
    snapshot: &Snapshot,
    digest: &Digest,
    edited: &Study,
) -> Result<(Arc<Snapshot>, Arc<Digest>), TableAnalysisError> {
    let run = &snapshot.study;
    let study = Arc::new(with_analysis_of(run, edited));
    let again = run.analysis != study.analysis;
    let new_snapshot = under(snapshot, &study, again)?;
    let mut new_digest = digest.with_checks_of(&new_snapshot);
    if let Some(alt) = &digest.uncalibrated {
        let s = under(&alt.snapshot, &study, again)?;
        new_digest.uncalibrated = Some(Alternate {
            digest: Arc::new(alt.digest.with_checks_of(&s)),
            snapshot: Arc::new(s),
        });
    }
    Ok((Arc::new(new_snapshot), Arc::new(new_digest)))
}

/// `snapshot` of `study` (the same table); its analysis made again when
/// `again`.
fn under(
    snapshot: &Snapshot,
    study: &Arc<Study>,
    again: bool,
) -> Result<Snapshot, TableAnalysisError> {
    let analysis = if again {
        analyze_table(study, &snapshot.table, study.analysis.statistic)?
    } else {
        snapshot.analysis.clone()
    };
    Ok(Snapshot {
        study: Arc::clone(study),
        analysis,
        ..snapshot.clone()
    })
}
