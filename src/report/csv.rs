//! Per-configuration statistics as CSV: one row per configuration, the
//! coded levels, then mean, std, rms, p95, min, max and n of every response
//! (µm or arcsec, as the column names say).

use std::fmt::Write;

use crate::design::{level, treatment_label};
use crate::mc::Snapshot;

pub fn configs_csv(snapshot: &Snapshot) -> String {
    let study = &snapshot.study;
    let table = &snapshot.table;
    let k = study.factors.len();
    let mut out = String::from("label");
    for f in &study.factors {
        let _ = write!(out, ",{}", f.name);
    }
    for r in &table.responses {
        for stat in ["mean", "std", "rms", "p95", "min", "max"] {
            let _ = write!(out, ",{}_{}_{}", r.name(), stat, r.unit());
        }
        let _ = write!(out, ",{}_n", r.name());
    }
    out.push_str(",infeasible\n");
    for c in 0..table.configs {
        out.push_str(&treatment_label(c, k));
        for j in 0..k {
            let _ = write!(out, ",{}", level(c, j));
        }
        for ri in 0..table.responses.len() {
            let s = table.summary(c, ri);
            for v in [s.mean, s.std, s.rms, s.p95, s.min, s.max] {
                if v.is_finite() {
                    let _ = write!(out, ",{v:?}");
                } else {
                    out.push(',');
                }
            }
            let _ = write!(out, ",{}", s.n);
        }
        let _ = writeln!(out, ",{}", table.infeasible_config(c));
    }
    out
}
