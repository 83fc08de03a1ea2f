//! Axes: ticks at round numbers (Heckbert's "nice numbers", Graphics Gems
//! 1990: steps of 1, 2 or 5 times a power of ten, the range widened to
//! whole steps), linear scales from data to pixels, and tick labels with
//! just the decimals the step needs.

use super::svg::{Anchor, Svg, text_width};

/// Ticks of an axis: its ends (whole steps) and the step.
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    pub lo: f64,
    pub hi: f64,
    pub step: f64,
    /// Decimals that show every tick exactly.
    pub decimals: usize,
}

/// The nice number near `x` > 0: 1, 2, 5 or 10 times a power of ten,
/// rounded (`round`) or the next one up.
fn nice(x: f64, round: bool) -> f64 {
    let exp = x.log10().floor();
    let f = x / 10f64.powf(exp);
    let n = if round {
        if f < 1.5 {
            1.0
        } else if f < 3.0 {
            2.0
        } else if f < 7.0 {
            5.0
        } else {
            10.0
        }
    } else if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    n * 10f64.powf(exp)
}

impl Ticks {
    /// About `count` ticks covering `lo..=hi` (a degenerate or non-finite
    /// range is widened around its value, or made 0..1).
    pub fn new(lo: f64, hi: f64, count: usize) -> Ticks {
        let (mut lo, mut hi) = if lo.is_finite() && hi.is_finite() {
            (lo.min(hi), lo.max(hi))
        } else {
            (0.0, 1.0)
        };
        if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
            let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
            lo -= pad;
            hi += pad;
        }
        let range = nice(hi - lo, false);
        let step = nice(range / (count.max(2) - 1) as f64, true);
        let first = (lo / step).floor() * step;
        let last = (hi / step).ceil() * step;
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        Ticks {
            lo: first,
            hi: last,
            step,
            decimals,
        }
    }

    /// The tick values, lo to hi.
    pub fn values(&self) -> Vec<f64> {
        let n = ((self.hi - self.lo) / self.step).round() as i64;
        (0..=n.max(0))
            .map(|i| {
                let v = self.lo + i as f64 * self.step;
                // clean the rounding of lo + i·step (0.30000000000000004)
                let p = 10f64.powi(self.decimals as i32);
                (v * p).round() / p
            })
            .collect()
    }

    /// A tick's label (`-0` as `0`).
    pub fn label(&self, v: f64) -> String {
        let s = format!("{v:.prec$}", prec = self.decimals);
        if s.trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            s.trim_start_matches('-').to_string()
        } else {
            s
        }
    }

    /// The widest label at `size` px.
    pub fn widest(&self, size: f64) -> f64 {
        self.values()
            .iter()
            .map(|v| text_width(&self.label(*v), size))
            .fold(0.0, f64::max)
    }
}

/// A linear map from data to pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    pub d0: f64,
    pub d1: f64,
    pub p0: f64,
    pub p1: f64,
}

impl Scale {
    pub fn new((d0, d1): (f64, f64), (p0, p1): (f64, f64)) -> Scale {
        Scale { d0, d1, p0, p1 }
    }

    pub fn at(&self, v: f64) -> f64 {
        if self.d1 == self.d0 {
            return (self.p0 + self.p1) / 2.0;
        }
        self.p0 + (v - self.d0) / (self.d1 - self.d0) * (self.p1 - self.p0)
    }

    /// Pixel at `v`, held within the scale's pixel range.
    pub fn clamped(&self, v: f64) -> f64 {
        let (a, b) = (self.p0.min(self.p1), self.p0.max(self.p1));
        self.at(v).clamp(a, b)
    }
}

/// Colours of axes and grid.
pub const AXIS: &str = "#333";
pub const GRID: &str = "#e3e3e3";
/// Tick labels' size, px.
pub const TICK_SIZE: f64 = 10.0;

/// A horizontal axis at pixel row `y` with the ticks of `ticks`, grid lines
/// up to `grid_top` (none when it equals `y`), and `label` centred below.
pub fn x_axis(svg: &mut Svg, scale: &Scale, ticks: &Ticks, y: f64, grid_top: f64, label: &str) {
    for v in ticks.values() {
        let x = scale.at(v);
        if grid_top < y {
            svg.line((x, grid_top), (x, y), GRID, 1.0);
        }
        svg.line((x, y), (x, y + 4.0), AXIS, 1.0);
        svg.text((x, y + 15.0), Anchor::Middle, TICK_SIZE, &ticks.label(v));
    }
    svg.line((scale.p0, y), (scale.p1, y), AXIS, 1.0);
    if !label.is_empty() {
        svg.text(
            ((scale.p0 + scale.p1) / 2.0, y + 30.0),
            Anchor::Middle,
            11.0,
            label,
        );
    }
}

/// A vertical axis at pixel column `x` (labels to its left), grid lines to
/// `grid_right`, and `label` turned along it at `label_x`.
pub fn y_axis(
    svg: &mut Svg,
    scale: &Scale,
    ticks: &Ticks,
    x: f64,
    grid_right: f64,
    label: (f64, &str),
) {
    for v in ticks.values() {
        let y = scale.at(v);
        if grid_right > x {
            svg.line((x, y), (grid_right, y), GRID, 1.0);
        }
        svg.line((x - 4.0, y), (x, y), AXIS, 1.0);
        svg.text((x - 6.0, y + 3.5), Anchor::End, TICK_SIZE, &ticks.label(v));
    }
    svg.line((x, scale.p0), (x, scale.p1), AXIS, 1.0);
    if !label.1.is_empty() {
        svg.vertical((label.0, (scale.p0 + scale.p1) / 2.0), label.1);
    }
}

/// How many ticks fit along `pixels` when each label is `label_px` wide
/// (with a gap of half a label), at least 2, at most `most`.
pub fn tick_count(pixels: f64, label_px: f64, most: usize) -> usize {
    let per = (label_px * 1.5).max(1.0);
    ((pixels / per).floor() as usize).clamp(2, most)
}

/// Ticks along `pixels` that do not overlap: fewer until the widest label
/// fits its share of the axis.
pub fn fitting_ticks(lo: f64, hi: f64, pixels: f64, size: f64) -> Ticks {
    let mut count = 8;
    loop {
        let t = Ticks::new(lo, hi, count);
        let n = t.values().len().max(1) as f64;
        if count <= 2 || t.widest(size) * 1.3 * n <= pixels {
            return t;
        }
        count -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let t = Ticks::new(0.0, 284.8, 6);
        assert_eq!(t.step, 100.0);
        assert_eq!((t.lo, t.hi), (0.0, 300.0));
        assert_eq!(t.values(), vec![0.0, 100.0, 200.0, 300.0]);
        let t = Ticks::new(0.0, 284.8, 10);
        assert_eq!(t.step, 50.0);
        let t = Ticks::new(0.013, 0.087, 5);
        assert_eq!(t.step, 0.02);
        assert_eq!(t.values(), vec![0.0, 0.02, 0.04, 0.06, 0.08, 0.1]);
        assert_eq!(t.label(0.06), "0.06");
        let t = Ticks::new(-3.2, 7.9, 5);
        assert!(t.lo <= -3.2 && t.hi >= 7.9);
        assert_eq!(t.label(0.0), "0");
        for v in t.values() {
            let k = v / t.step;
            assert!((k - k.round()).abs() < 1e-9, "{v} is not a whole step");
        }
    }

    #[test]
    fn degenerate_ranges_are_widened() {
        let t = Ticks::new(5.0, 5.0, 5);
        assert!(t.lo < 5.0 && t.hi > 5.0);
        let t = Ticks::new(0.0, 0.0, 5);
        assert!(t.lo < 0.0 || t.hi > 0.0);
        let t = Ticks::new(f64::NAN, 1.0, 5);
        assert_eq!((t.lo, t.hi), (0.0, 1.0));
    }

    #[test]
    fn fitted_ticks_leave_room_for_their_labels() {
        let t = fitting_ticks(0.0, 123456.0, 120.0, 10.0);
        let n = t.values().len() as f64;
        assert!(t.widest(10.0) * n <= 120.0, "{t:?}");
    }

    #[test]
    fn scales_map_ends_to_ends() {
        let s = Scale::new((0.0, 10.0), (100.0, 0.0));
        assert_eq!(s.at(0.0), 100.0);
        assert_eq!(s.at(10.0), 0.0);
        assert_eq!(s.at(5.0), 50.0);
        assert_eq!(s.clamped(20.0), 0.0);
    }
}
