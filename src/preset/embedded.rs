//! The presets compiled into the binary (`presets/*.toml`), by name.

macro_rules! preset {
    ($name:literal) => {
        (
            $name,
            include_str!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/presets/",
                $name,
                ".toml"
            )),
        )
    };
}

/// Name and text of every embedded preset, in the order they are listed.
pub(crate) const PRESETS: &[(&str, &str)] = &[
    preset!("thesis"),
    preset!("encoders"),
    preset!("wrist"),
    preset!("full"),
    preset!("chains"),
    preset!("calibrated"),
    preset!("six_rod"),
];
