//! Errors a user can cause, and how they map to exit codes.

use std::fmt;

/// Process exit codes of the `deltatol` binary.
pub mod exit {
    pub const OK: u8 = 0;
    /// A `[[check]]` failed.
    pub const CHECK_FAILED: u8 = 1;
    /// Invalid input or usage.
    pub const INVALID_INPUT: u8 = 2;
    /// A bug or an I/O failure that is not the input's fault.
    pub const INTERNAL: u8 = 3;
}

/// An error with a complete, user-facing message (it already names the file,
/// line:column and key where that applies).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Error {
    /// Exit code 2: the input (preset, CSV, flags) is wrong.
    Input(String),
    /// Exit code 3: something failed that is not the input's fault.
    Internal(String),
}

impl Error {
    pub fn input(message: impl Into<String>) -> Self {
        Error::Input(message.into())
    }
    pub fn internal(message: impl Into<String>) -> Self {
        Error::Internal(message.into())
    }
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) => exit::INVALID_INPUT,
            Error::Internal(_) => exit::INTERNAL,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(m) | Error::Internal(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T, E = Error> = std::result::Result<T, E>;
