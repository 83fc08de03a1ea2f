//! Preset files: the TOML schema, parsing with line:column errors, the
//! embedded presets, and writing a study back to TOML.

use crate::error::Error;
use crate::study::Study;

/// Loads an embedded preset by name, or a preset file by path.
pub fn load(name_or_path: &str) -> Result<Study, Error> {
    let _ = name_or_path;
    Err(Error::internal("preset loading not implemented yet"))
}

/// Parses preset TOML; `origin` (file path or `<embedded name>`) prefixes errors.
pub fn parse(text: &str, origin: &str) -> Result<Study, Error> {
    let _ = (text, origin);
    Err(Error::internal("preset parsing not implemented yet"))
}

/// Names and TOML texts of the embedded presets.
pub fn embedded() -> &'static [(&'static str, &'static str)] {
    &[]
}

/// The study as preset TOML, preceded by `header` as `#` comment lines.
pub fn to_toml(study: &Study, header: &str) -> String {
    let _ = (study, header);
    String::new()
}
