//! The integration tests, one binary: each module was a test target of its
//! own, and 44 binaries, each linked against every dependency, took longer to
//! link than their tests took to run. Shared helpers are in `support`.
//!
//! Run one module with `cargo test --test it MODULE::`, for example
//! `cargo test --test it presets::`.

mod support;

mod analysis_textbook;
mod architecture;
mod calibration;
mod checks;
mod cli;
mod compare;
mod compare_page;
mod engine;
mod fractional;
mod fractional_study;
mod fuzz;
mod fuzz_cli;
mod hardening;
mod hardening_inputs;
mod hardening_io;
mod map;
mod map_calibrated;
mod map_until;
mod optimize;
mod optimize_fallback;
mod preset_errors;
mod presets;
mod recipes;
mod report;
mod report_sections;
mod shard;
mod six_rod;
mod six_rod_everywhere;
mod sobol;
mod tui_aliases;
mod tui_allocation;
mod tui_app;
mod tui_app_views;
mod tui_calibrated;
mod tui_compare;
mod tui_costs;
mod tui_engine;
mod tui_export;
mod tui_filter;
mod tui_glyphs;
mod tui_history;
mod tui_map;
mod tui_map_compare;
mod tui_pty;
mod tui_reanalysis;
mod tui_render;
mod tui_report;
mod tui_small;
mod tui_sobol;
mod tui_theme;
mod uncertainty;
