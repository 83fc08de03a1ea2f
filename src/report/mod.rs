//! Reports of a finished (or cancelled) run: the plain-text report, JSON
//! and the per-configuration CSV, with the study's checks as
//! [`crate::checks`] evaluates them. Everything here reads a
//! [`crate::mc::Snapshot`]; nothing is computed twice.

pub mod allocation;
pub mod calibration;
pub mod compare;
pub mod csv;
pub mod fields;
pub mod infeasible;
pub mod json;
pub mod map;
pub mod number;
pub mod text;
