//! Colours: viridis for heat maps (its lightness rises steadily from dark
//! violet to yellow, so it reads in greyscale and for the common colour
//! vision deficiencies), and the Okabe–Ito palette for lines that must be
//! told apart (each line also gets its own dash pattern, so colour is never
//! the only cue).

/// matplotlib's viridis at 0, 0.1, …, 1.
const VIRIDIS: [[u8; 3]; 11] = [
    [0x44, 0x01, 0x54],
    [0x48, 0x24, 0x75],
    [0x41, 0x44, 0x87],
    [0x35, 0x5f, 0x8d],
    [0x2a, 0x78, 0x8e],
    [0x21, 0x91, 0x8c],
    [0x22, 0xa8, 0x84],
    [0x44, 0xbf, 0x70],
    [0x7a, 0xd1, 0x51],
    [0xbd, 0xdf, 0x26],
    [0xfd, 0xe7, 0x25],
];

/// Viridis at `t` in 0..=1 (clamped), as `#rrggbb`.
pub fn viridis(t: f64) -> String {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 10.0;
    let i = (x.floor() as usize).min(9);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |k: usize| (f64::from(a[k]) + (f64::from(b[k]) - f64::from(a[k])) * f).round() as u8;
    format!("#{:02x}{:02x}{:02x}", mix(0), mix(1), mix(2))
}

/// Relative luminance of `#rrggbb` (0 black … 1 white), to pick a text
/// colour that reads on it.
pub fn luminance(hex: &str) -> f64 {
    let c = |i: usize| {
        let v = hex
            .get(i..i + 2)
            .and_then(|s| u8::from_str_radix(s, 16).ok())
            .map_or(0.0, |v| f64::from(v) / 255.0);
        if v <= 0.03928 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * c(1) + 0.7152 * c(3) + 0.0722 * c(5)
}

/// A line style: colour and dash pattern (`""` solid).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Style {
    pub colour: &'static str,
    pub dash: &'static str,
}

/// Okabe–Ito colours with distinct dashes, in the order lines take them.
pub const LINES: [Style; 6] = [
    Style {
        colour: "#d55e00",
        dash: "",
    },
    Style {
        colour: "#0072b2",
        dash: "6 3",
    },
    Style {
        colour: "#009e73",
        dash: "2 2",
    },
    Style {
        colour: "#cc79a7",
        dash: "8 3 2 3",
    },
    Style {
        colour: "#e69f00",
        dash: "1 3",
    },
    Style {
        colour: "#56b4e9",
        dash: "10 4",
    },
];

/// Bars of a significant term, and of the others.
pub const SIGNIFICANT: &str = "#0072b2";
pub const NOT_SIGNIFICANT: &str = "#b7c9d6";
/// A reference line (limit, critical value).
pub const REFERENCE: &str = "#d55e00";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_rises_in_lightness() {
        assert_eq!(viridis(0.0), "#440154");
        assert_eq!(viridis(1.0), "#fde725");
        assert_eq!(viridis(2.0), "#fde725");
        let mut last = -1.0;
        for i in 0..=20 {
            let l = luminance(&viridis(f64::from(i) / 20.0));
            assert!(l > last, "lightness falls at {i}");
            last = l;
        }
    }
}
