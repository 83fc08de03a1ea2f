//! Helpers shared by the integration tests' modules.

pub mod compare;
pub mod map;
pub mod mutate;
pub mod reference;
pub mod report;
pub mod tui;
