//! What a report says about a design: the fraction, its generators,
//! defining relation, resolution and word-length pattern (JSON), and the
//! same as text with the alias table.

use serde::Serialize;

use super::fraction::FractionalDesign;

/// The `design` object of the JSON reports (only for fractions).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DesignSummary {
    /// `2^(7-4)`; a folded design is named by its runs (`2^(7-3)`).
    pub fraction: String,
    pub factors: usize,
    pub runs: usize,
    /// `E = A*B*C*D`, in factor names (before folding, for a folded design).
    pub generators: Vec<String>,
    /// The full foldover (mirror image) of the generated design was added.
    pub folded: bool,
    /// The words w of `I = w₁ = w₂ = …`, shortest first; `-A*B*C` for a
    /// word that is −1 in every run. At most [`super::LISTED_WORDS`]: the
    /// shortest, when there are more.
    pub defining_relation: Vec<String>,
    /// How many words the relation has, only when `defining_relation`
    /// lists fewer.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub defining_relation_words: Option<u64>,
    /// Length of the shortest word (`null` for a full design).
    pub resolution: Option<u32>,
    /// Number of words of length 3, 4, …, k.
    pub word_length_pattern: Vec<u64>,
}

/// `III`, `IV`, …; the number itself above 12.
pub fn roman(n: u32) -> String {
    const R: [&str; 13] = [
        "0", "I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX", "X", "XI", "XII",
    ];
    R.get(n as usize)
        .map_or_else(|| n.to_string(), |s| (*s).to_string())
}

impl FractionalDesign {
    pub fn summary(&self) -> DesignSummary {
        DesignSummary {
            fraction: self.fraction_name(),
            factors: self.k(),
            runs: self.runs(),
            generators: self
                .generators()
                .iter()
                .map(|g| g.text(self.factors()))
                .collect(),
            folded: self.folded(),
            defining_relation: self
                .defining_relation()
                .iter()
                .map(|w| w.name(self.factors()))
                .collect(),
            defining_relation_words: (self.defining_relation_words()
                > self.defining_relation().len() as u64)
                .then(|| self.defining_relation_words()),
            resolution: self.resolution(),
            word_length_pattern: self.word_length_pattern(),
        }
    }

    /// One line: `2^(4-1) fraction, resolution IV, 8 runs`.
    pub fn headline(&self) -> String {
        let kind = if self.is_full() {
            format!("{} full factorial", self.fraction_name())
        } else {
            format!(
                "{} fraction, resolution {}",
                self.fraction_name(),
                roman(self.resolution().unwrap_or(0))
            )
        };
        let fold = if self.folded() { ", folded over" } else { "" };
        format!("{kind}, {} runs{fold}", self.runs())
    }

    /// Generators, defining relation and the alias table (every estimate
    /// with aliases up to order 3), as indented text lines.
    pub fn describe(&self) -> String {
        let names = self.factors();
        let mut out = String::new();
        let gens: Vec<String> = self.generators().iter().map(|g| g.text(names)).collect();
        if !gens.is_empty() {
            out.push_str(&format!("  Generators: {}", gens.join(", ")));
            if self.folded() {
                out.push_str(", then the full foldover");
            }
            out.push('\n');
        }
        const SHOWN: usize = 15;
        let words = self.defining_relation();
        let mut relation = String::from("I");
        for w in words.iter().take(SHOWN) {
            relation.push_str(" = ");
            relation.push_str(&w.name(names));
        }
        let all = self.defining_relation_words();
        if all > SHOWN as u64 {
            relation.push_str(&format!(" = … ({all} words in all)"));
        }
        out.push_str(&format!("  Defining relation: {relation}\n"));
        let aliased: Vec<String> = self
            .estimable()
            .iter()
            .filter(|e| !e.aliases.is_empty())
            .map(|e| {
                let mut line = e.name.name(names);
                for a in &e.aliases {
                    line.push_str(if a.negative { " - " } else { " + " });
                    line.push_str(&a.term.name(names));
                }
                line
            })
            .collect();
        if !aliased.is_empty() {
            out.push_str("  Aliases (up to order 3; each estimate is the sum):\n");
            for line in aliased {
                out.push_str(&format!("    {line}\n"));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_and_text_of_a_half_fraction() {
        let names: Vec<String> = ["A", "B", "C", "D"].iter().map(|s| s.to_string()).collect();
        let d = match FractionalDesign::new(names, &["D = A*B*C"], false) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        let s = d.summary();
        assert_eq!(s.fraction, "2^(4-1)");
        assert_eq!(s.generators, ["D = A*B*C"]);
        assert_eq!(s.defining_relation, ["A*B*C*D"]);
        assert_eq!(s.resolution, Some(4));
        assert_eq!(s.word_length_pattern, [0, 1]);
        assert_eq!(d.headline(), "2^(4-1) fraction, resolution IV, 8 runs");
        let text = d.describe();
        assert!(
            text.contains("  Defining relation: I = A*B*C*D\n"),
            "{text}"
        );
        assert!(text.contains("    A*D + B*C\n"), "{text}");
        assert!(text.contains("    D + A*B*C\n"), "{text}");
        let json = serde_json::to_value(&s).unwrap_or_default();
        assert_eq!(json["resolution"], 4);
        // all words listed: no count
        assert!(json.get("defining_relation_words").is_none(), "{json}");
        assert_eq!(roman(3), "III");
        assert_eq!(roman(14), "14");
    }
}
