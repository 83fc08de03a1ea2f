//! `deltatol`: tolerance analysis of a linear delta robot carrying an
//! agile-eye spherical wrist, by a factorial design over tolerance levels
//! (the full 2^k or a regular fraction), a Monte Carlo simulation of the
//! positioning error per configuration, and factorial effects and ANOVA on
//! the results.
//!
//! Data flows one way. [`preset`] reads TOML into a [`study::Study`], whose
//! settings are each defined once ([`study::schema`]) and checked by the
//! same rules for a file and for an edit in the explorer. The study's
//! [`design`] gives the configurations; [`mc::plan`] compiles the study into
//! random sources and per-configuration scales. An [`mc::Engine`] runs the
//! pilot that fixes the histogram ranges, then rounds of blocks on its
//! rayon pool, folds them in block order (so the bits do not depend on the
//! thread count) and publishes an [`mc::Snapshot`] after each round, with
//! the factorial [`analysis`] of the chosen statistic attached. [`report`]
//! turns a snapshot into text, JSON and CSV; the [`tui`] draws the same
//! snapshots live. `deltatol run` and the explorer call the same functions.
//!
//! [`calibration`] holds the firmware's delta calibration (probing, the
//! least-squares fit, the rigid-motion removal), tested on its own; a
//! study with `[calibration]` runs robot-major ([`mc::calibrated`]): every
//! robot probed and fitted, then its targets commanded with the fitted and
//! with the nominal geometry.

pub mod analysis;
pub mod bench;
pub mod calibration;
pub mod checks;
pub mod cli;
pub mod commands;
pub mod compare;
pub mod design;
pub mod error;
pub mod fsutil;
pub mod iso286;
pub mod kinematics;
pub mod mc;
pub mod optimize;
pub mod preset;
pub mod report;
pub mod signals;
pub mod state;
pub mod study;
pub mod tui;
