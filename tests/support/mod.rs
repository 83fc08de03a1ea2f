//! Helpers shared by the integration tests (not a test target: Cargo
//! builds only the files directly in `tests/`).

pub mod map;
pub mod mutate;
pub mod tui;
