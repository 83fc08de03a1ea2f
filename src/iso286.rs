//! ISO 286-1 standard tolerance grades IT5 … IT12 for the size bands this
//! robot's dimensions fall in (18 mm to 250 mm).
//!
//! The table is the standard's (the full width of the tolerance zone, µm);
//! a symmetric tolerance ±t of grade ITn has t = ITn / 2. The values were
//! checked against two published copies of the standard's table and
//! against its formula (the tests below): i = 0.45·D^(1/3) + 0.001·D µm,
//! D the geometric mean of the band's limits in mm, times the grade
//! multipliers 7, 10, 16, 25, 40, 64, 100, 160, rounded as the standard
//! rounds (to 1 µm up to 100 µm, to 5 µm up to 200 µm, to 10 µm up to
//! 500 µm). Every tabulated value is within one rounding step of the
//! formula; 46 of the 48 are the formula rounded to the nearest step, and
//! IT11 of 30–50 mm (160, formula 156.1) and of 50–80 mm (190, formula
//! 185.6) are the standard's published values, one step above.

use std::fmt;

/// The grades of the table: IT5 … IT12.
pub const GRADES: [u8; 8] = [5, 6, 7, 8, 9, 10, 11, 12];

/// The grade multipliers of IT5 … IT12 (ISO 286-1 Table 1 note: ITn = k·i).
pub const MULTIPLIERS: [f64; 8] = [7.0, 10.0, 16.0, 25.0, 40.0, 64.0, 100.0, 160.0];

/// A nominal size band: over `over_mm` up to and including `to_mm`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    pub over_mm: f64,
    pub to_mm: f64,
    /// The zone widths of IT5 … IT12, µm.
    pub widths_um: [f64; 8],
}

/// The bands of the table, in order of size.
pub const BANDS: [Band; 6] = [
    Band {
        over_mm: 18.0,
        to_mm: 30.0,
        widths_um: [9.0, 13.0, 21.0, 33.0, 52.0, 84.0, 130.0, 210.0],
    },
    Band {
        over_mm: 30.0,
        to_mm: 50.0,
        widths_um: [11.0, 16.0, 25.0, 39.0, 62.0, 100.0, 160.0, 250.0],
    },
    Band {
        over_mm: 50.0,
        to_mm: 80.0,
        widths_um: [13.0, 19.0, 30.0, 46.0, 74.0, 120.0, 190.0, 300.0],
    },
    Band {
        over_mm: 80.0,
        to_mm: 120.0,
        widths_um: [15.0, 22.0, 35.0, 54.0, 87.0, 140.0, 220.0, 350.0],
    },
    Band {
        over_mm: 120.0,
        to_mm: 180.0,
        widths_um: [18.0, 25.0, 40.0, 63.0, 100.0, 160.0, 250.0, 400.0],
    },
    Band {
        over_mm: 180.0,
        to_mm: 250.0,
        widths_um: [20.0, 29.0, 46.0, 72.0, 115.0, 185.0, 290.0, 460.0],
    },
];

/// One grade of a size: its number and the half-width ±t it allows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grade {
    /// 5 for IT5, …
    pub it: u8,
    /// Index into [`GRADES`] (0 for IT5).
    pub index: usize,
    /// Half the zone width, mm.
    pub half_width_mm: f64,
}

impl fmt::Display for Grade {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "IT{}", self.it)
    }
}

/// The band a nominal size falls in (over its lower limit, up to and
/// including its upper one), or `None` outside the table.
pub fn band(size_mm: f64) -> Option<&'static Band> {
    BANDS
        .iter()
        .find(|b| size_mm > b.over_mm && size_mm <= b.to_mm)
}

/// The sizes the table covers, for messages: `over 18 up to 250 mm`.
pub fn coverage() -> String {
    format!(
        "over {} up to {} mm",
        BANDS[0].over_mm,
        BANDS[BANDS.len() - 1].to_mm
    )
}

/// The grades IT5 … IT12 of a nominal size, tightest first (`None`
/// outside the table).
pub fn grades(size_mm: f64) -> Option<[Grade; 8]> {
    let b = band(size_mm)?;
    Some(std::array::from_fn(|i| Grade {
        it: GRADES[i],
        index: i,
        half_width_mm: b.widths_um[i] / 2000.0,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The standard tolerance factor i (µm) of a band: D the geometric
    /// mean of its limits.
    fn factor_i(b: &Band) -> f64 {
        let d = (b.over_mm * b.to_mm).sqrt();
        0.45 * d.cbrt() + 0.001 * d
    }

    /// The standard's rounding step for a value (sizes up to 500 mm).
    fn step(value_um: f64) -> f64 {
        if value_um <= 100.0 {
            1.0
        } else if value_um <= 200.0 {
            5.0
        } else {
            10.0
        }
    }

    #[test]
    fn the_table_is_the_formula_within_the_standards_rounding() {
        let mut nearest = 0;
        for b in &BANDS {
            let i = factor_i(b);
            for (g, &k) in MULTIPLIERS.iter().enumerate() {
                let computed = k * i;
                let table = b.widths_um[g];
                let s = step(computed);
                assert_eq!(
                    table % s,
                    0.0,
                    "{b:?} IT{}: {table} not a multiple of {s}",
                    GRADES[g]
                );
                assert!(
                    (table - computed).abs() <= s,
                    "{b:?} IT{}: table {table} µm, formula {computed:.2} µm (step {s})",
                    GRADES[g]
                );
                if table == (computed / s).round() * s {
                    nearest += 1;
                }
            }
        }
        // the two exceptions are IT11 of 30–50 and 50–80 mm (see the module doc)
        assert_eq!(nearest, 46);
    }

    #[test]
    fn grades_grow_with_grade_and_size() {
        for b in &BANDS {
            assert!(b.widths_um.windows(2).all(|w| w[0] < w[1]), "{b:?}");
        }
        for g in 0..GRADES.len() {
            assert!(
                BANDS
                    .windows(2)
                    .all(|w| w[0].widths_um[g] < w[1].widths_um[g])
            );
        }
        assert!(BANDS.windows(2).all(|w| w[0].to_mm == w[1].over_mm));
    }

    #[test]
    fn the_robots_dimensions_find_their_bands() {
        // link 215 mm, rail radius 125.5, platform radius 19.9, wrist offset 50
        assert_eq!(band(215.0).map(|b| b.over_mm), Some(180.0));
        assert_eq!(band(125.5).map(|b| b.over_mm), Some(120.0));
        assert_eq!(band(19.9).map(|b| b.over_mm), Some(18.0));
        assert_eq!(
            band(50.0).map(|b| b.over_mm),
            Some(30.0),
            "50 is in over 30 to 50"
        );
        assert_eq!(band(18.0), None);
        assert_eq!(band(250.1), None);
        let g = grades(215.0).unwrap();
        assert_eq!(g[0].half_width_mm, 0.01);
        assert_eq!(g[7].to_string(), "IT12");
        assert_eq!(g[2].half_width_mm, 0.023);
    }
}
