//! A small SVG writer: elements with attributes written in a fixed order,
//! coordinates rounded to 0.01 px, text escaped, and a conservative
//! estimate of how wide a label is, so nothing depends on the machine's
//! fonts.
//!
//! Why not `plotters`: its SVG backend measures text through its font
//! machinery (font-kit, or a fallback that guesses), and lays out ticks and
//! labels its own way; a report has to be the same bytes on every machine
//! and place labels where they do not overlap. A writer of a few hundred
//! lines that owns every coordinate does both, and needs no dependency.

use std::fmt::Write;

/// The font every figure asks for: DejaVu Sans is what Debian's Chromium
/// falls back to, and the widths below are its (rounded up), which also
/// bound Verdana, Arial, Helvetica and Liberation Sans.
pub const FONT: &str = "DejaVu Sans, Verdana, Arial, Helvetica, sans-serif";

/// Advance widths of DejaVu Sans (em), printable ASCII from ' ' (0x20),
/// rounded up to the next 0.01.
const WIDTHS: [f64; 95] = [
    0.32, 0.40, 0.46, 0.84, 0.64, 0.95, 0.78, 0.28, 0.40, 0.40, 0.50, 0.84, 0.32, 0.37, 0.32, 0.34,
    0.64, 0.64, 0.64, 0.64, 0.64, 0.64, 0.64, 0.64, 0.64, 0.64, 0.34, 0.34, 0.84, 0.84, 0.84, 0.54,
    1.00, 0.69, 0.69, 0.70, 0.78, 0.64, 0.58, 0.78, 0.76, 0.30, 0.30, 0.66, 0.56, 0.87, 0.75, 0.79,
    0.61, 0.79, 0.70, 0.64, 0.62, 0.74, 0.69, 0.99, 0.69, 0.62, 0.69, 0.40, 0.34, 0.40, 0.84, 0.50,
    0.50, 0.62, 0.64, 0.56, 0.64, 0.62, 0.36, 0.64, 0.64, 0.28, 0.28, 0.58, 0.28, 0.98, 0.64, 0.62,
    0.64, 0.64, 0.42, 0.53, 0.40, 0.64, 0.60, 0.82, 0.60, 0.60, 0.53, 0.64, 0.34, 0.64, 0.84,
];

/// Width of any other character (µ, ±, −, …, CJK would be 1.0).
const OTHER_WIDTH: f64 = 1.0;

/// The estimated width of `text` at `size` px: at least what DejaVu Sans
/// draws, so a label fitted by this estimate fits in any common sans font.
pub fn text_width(text: &str, size: f64) -> f64 {
    let em: f64 = text
        .chars()
        .map(|c| match c as u32 {
            0x20..=0x7e => WIDTHS[c as usize - 0x20],
            _ => OTHER_WIDTH,
        })
        .sum();
    em * size
}

/// `text` cut with `…` to at most `width` px at `size` (whole when it fits).
pub fn fit(text: &str, size: f64, width: f64) -> String {
    if text_width(text, size) <= width {
        return text.to_string();
    }
    let budget = width - text_width("…", size);
    let mut out = String::new();
    let mut used = 0.0;
    for c in text.chars() {
        let w = text_width(c.encode_utf8(&mut [0; 4]), size);
        if used + w > budget {
            break;
        }
        used += w;
        out.push(c);
    }
    out.push('…');
    out
}

/// Escapes text and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A coordinate: rounded to 0.01, without trailing zeros (`-0` as `0`).
pub fn coord(x: f64) -> String {
    if !x.is_finite() {
        return "0".into();
    }
    let r = (x * 100.0).round() / 100.0;
    let mut s = format!("{r:.2}");
    while s.ends_with('0') {
        s.pop();
    }
    if s.ends_with('.') {
        s.pop();
    }
    if s == "-0" { "0".into() } else { s }
}

/// A data value as the JSON holds it: the shortest text that reads back
/// to the same `f64`, `null` when not finite.
pub fn data(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

/// How text is anchored at its point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

impl Anchor {
    fn name(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

/// One SVG document being written.
pub struct Svg {
    out: String,
    pub width: f64,
    pub height: f64,
}

/// An element being written: attributes, then `close` (empty element),
/// `title` (with a tooltip) or `open` (children follow; `Svg::end`).
pub struct Tag<'a> {
    out: &'a mut String,
}

impl Tag<'_> {
    /// A numeric attribute (a coordinate: rounded to 0.01).
    pub fn num(self, name: &str, value: f64) -> Self {
        let _ = write!(self.out, " {name}=\"{}\"", coord(value));
        self
    }

    /// A text attribute (escaped).
    pub fn attr(self, name: &str, value: &str) -> Self {
        let _ = write!(self.out, " {name}=\"{}\"", escape(value));
        self
    }

    /// A `data-NAME` attribute holding a number at full precision.
    pub fn data(self, name: &str, value: f64) -> Self {
        let _ = write!(self.out, " data-{name}=\"{}\"", data(value));
        self
    }

    /// A `data-NAME` attribute holding text.
    pub fn data_str(self, name: &str, value: &str) -> Self {
        let _ = write!(self.out, " data-{name}=\"{}\"", escape(value));
        self
    }

    /// Ends the element without children.
    pub fn close(self) {
        self.out.push_str("/>");
    }

    /// Ends the element with a `<title>` child (the browser's tooltip).
    pub fn title(self, name: &str, title: &str) {
        let _ = write!(self.out, "><title>{}</title></{name}>", escape(title));
    }

    /// Leaves the element open for children.
    pub fn open(self) {
        self.out.push('>');
    }
}

impl Svg {
    /// A document of `width` × `height` px whose accessible name is `title`.
    pub fn new(width: f64, height: f64, title: &str) -> Svg {
        let mut out = String::with_capacity(4096);
        let _ = write!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" \
             height=\"{h}\" role=\"img\" font-family=\"{FONT}\" font-size=\"11\"><title>{t}</title>",
            w = coord(width),
            h = coord(height),
            t = escape(title)
        );
        Svg { out, width, height }
    }

    /// Starts element `name`.
    pub fn tag(&mut self, name: &str) -> Tag<'_> {
        let _ = write!(self.out, "<{name}");
        Tag { out: &mut self.out }
    }

    /// Closes element `name` opened by [`Tag::open`].
    pub fn end(&mut self, name: &str) {
        let _ = write!(self.out, "</{name}>");
    }

    /// A line.
    pub fn line(&mut self, (x1, y1): (f64, f64), (x2, y2): (f64, f64), stroke: &str, width: f64) {
        self.tag("line")
            .num("x1", x1)
            .num("y1", y1)
            .num("x2", x2)
            .num("y2", y2)
            .attr("stroke", stroke)
            .num("stroke-width", width)
            .close();
    }

    /// A dashed line.
    pub fn dashed(&mut self, a: (f64, f64), b: (f64, f64), stroke: &str, dash: &str) {
        self.tag("line")
            .num("x1", a.0)
            .num("y1", a.1)
            .num("x2", b.0)
            .num("y2", b.1)
            .attr("stroke", stroke)
            .num("stroke-width", 1.2)
            .attr("stroke-dasharray", dash)
            .close();
    }

    /// Text at (x, y) (its baseline), `size` px.
    pub fn text(&mut self, (x, y): (f64, f64), anchor: Anchor, size: f64, text: &str) {
        let tag = self.tag("text").num("x", x).num("y", y);
        let tag = if anchor == Anchor::Start {
            tag
        } else {
            tag.attr("text-anchor", anchor.name())
        };
        let tag = if size == 11.0 {
            tag
        } else {
            tag.num("font-size", size)
        };
        tag.open();
        self.out.push_str(&escape(text));
        self.end("text");
    }

    /// Bold text.
    pub fn bold(&mut self, (x, y): (f64, f64), anchor: Anchor, size: f64, text: &str) {
        self.tag("text")
            .num("x", x)
            .num("y", y)
            .attr("text-anchor", anchor.name())
            .num("font-size", size)
            .attr("font-weight", "bold")
            .open();
        self.out.push_str(&escape(text));
        self.end("text");
    }

    /// Text turned 90° counter-clockwise about its point (a y-axis label).
    pub fn vertical(&mut self, (x, y): (f64, f64), text: &str) {
        self.tag("text")
            .num("x", x)
            .num("y", y)
            .attr("text-anchor", "middle")
            .attr(
                "transform",
                &format!("rotate(-90 {} {})", coord(x), coord(y)),
            )
            .open();
        self.out.push_str(&escape(text));
        self.end("text");
    }

    /// Raw markup (already escaped).
    pub fn raw(&mut self, markup: &str) {
        self.out.push_str(markup);
    }

    /// The finished document.
    pub fn finish(mut self) -> String {
        self.out.push_str("</svg>");
        self.out
    }
}

/// A path's `d` of points joined by straight lines.
pub fn polyline(points: &[(f64, f64)]) -> String {
    let mut d = String::with_capacity(points.len() * 12);
    for (i, (x, y)) in points.iter().enumerate() {
        let _ = write!(
            d,
            "{}{} {}",
            if i == 0 { "M" } else { "L" },
            coord(*x),
            coord(*y)
        );
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinates_are_rounded_without_trailing_zeros() {
        assert_eq!(coord(1.0), "1");
        assert_eq!(coord(1.234), "1.23");
        assert_eq!(coord(1.5), "1.5");
        assert_eq!(coord(-0.001), "0");
        assert_eq!(coord(f64::NAN), "0");
        assert_eq!(coord(-12.345), "-12.35");
    }

    #[test]
    fn data_values_read_back_exactly() {
        for x in [0.1, 1.0 / 3.0, 284.80087947781567, -1e-300, 6.02e23] {
            assert_eq!(data(x).parse::<f64>().unwrap(), x);
        }
        assert_eq!(data(f64::NAN), "null");
    }

    #[test]
    fn text_is_escaped_and_widths_are_conservative() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        // DejaVu Sans: "l1*l2" is 0.28+0.64+0.50+0.28+0.64 em
        assert!((text_width("l1*l2", 10.0) - 23.4).abs() < 1e-9);
        assert!(text_width("µm", 10.0) >= text_width("um", 10.0));
        let cut = fit("a_very_long_factor_name", 11.0, 60.0);
        assert!(
            cut.ends_with('…') && text_width(&cut, 11.0) <= 60.0,
            "{cut}"
        );
        assert_eq!(fit("short", 11.0, 60.0), "short");
    }

    #[test]
    fn a_document_is_well_formed() {
        let mut s = Svg::new(100.0, 50.0, "a <test>");
        s.line((0.0, 0.0), (10.0, 10.0), "#000", 1.0);
        s.tag("rect")
            .num("x", 1.0)
            .num("y", 2.0)
            .data("value", 0.5)
            .title("rect", "half");
        s.text((5.0, 5.0), Anchor::Middle, 11.0, "x & y");
        let doc = s.finish();
        assert!(doc.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert!(doc.contains("<title>a &lt;test&gt;</title>"));
        assert!(doc.contains("data-value=\"0.5\"><title>half</title></rect>"));
        assert!(doc.ends_with("</svg>"));
    }
}
