//! Reports of a finished (or cancelled) run: the plain-text report, JSON,
//! the per-configuration CSV and the HTML design report, with the study's
//! checks as [`crate::checks`] evaluates them. Everything here reads a
//! [`crate::mc::Snapshot`]; nothing is computed twice.

pub mod allocation;
pub mod calibration;
pub mod compare;
pub mod csv;
pub mod fields;
pub mod html;
pub mod infeasible;
pub mod json;
pub mod map;
pub mod number;
pub mod text;
