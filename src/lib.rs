//! `deltatol`: tolerance analysis of a linear delta robot carrying an
//! agile-eye spherical wrist, by a 2^k factorial design over tolerance
//! levels, a Monte Carlo simulation of the positioning error per
//! configuration, and factorial effects and ANOVA on the results.
//!
//! Data flows one way: preset TOML → [`study::Study`] → [`mc::plan`] →
//! [`mc::engine`] rounds → [`mc::Snapshot`] → [`analysis`] → [`report`] or
//! the [`tui`]. The headless `run` and the TUI call the same functions.

pub mod analysis;
pub mod bench;
pub mod calibration;
pub mod cli;
pub mod design;
pub mod error;
pub mod fsutil;
pub mod kinematics;
pub mod mc;
pub mod preset;
pub mod report;
pub mod signals;
pub mod study;
pub mod tui;
