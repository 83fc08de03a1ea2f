//! The configurations pane's filter (`/`): which configurations it lists.
//!
//! A filter is words separated by spaces, all of which a configuration
//! must meet: `pass` or `fail` (its checks' verdict), `NAME+` or `NAME-`
//! (factor NAME at its high or low level, `l1+`), or a label (`abc`,
//! `(1)`: that configuration). Empty: every configuration.

use super::digest::Digest;

/// One word of a filter.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Term {
    Pass,
    Fail,
    Level { factor: usize, high: bool },
    Label(String),
}

/// A parsed filter and the text it was typed as.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Filter {
    pub text: String,
    terms: Vec<Term>,
}

impl Filter {
    /// Reads `text` against the factors `names`; `None` for an empty
    /// filter, the reason when a word names no factor.
    pub fn parse(text: &str, names: &[String]) -> Result<Option<Filter>, String> {
        let mut terms = Vec::new();
        for word in text.split_whitespace() {
            let term = match word {
                "pass" => Term::Pass,
                "fail" => Term::Fail,
                _ => match word
                    .strip_suffix('+')
                    .map(|n| (n, true))
                    .or_else(|| word.strip_suffix('-').map(|n| (n, false)))
                {
                    Some((name, high)) => match names.iter().position(|n| n == name) {
                        Some(factor) => Term::Level { factor, high },
                        None => {
                            return Err(format!(
                                "`{word}`: no factor `{name}` (the factors: {})",
                                names.join(" ")
                            ));
                        }
                    },
                    None => Term::Label(word.to_string()),
                },
            };
            terms.push(term);
        }
        Ok((!terms.is_empty()).then(|| Filter {
            text: terms_text(text),
            terms,
        }))
    }

    /// Whether configuration `c` of `digest` meets every word.
    pub fn keeps(&self, digest: &Digest, c: usize) -> bool {
        self.terms.iter().all(|t| match t {
            Term::Pass => digest
                .pass
                .get(c)
                .copied()
                .flatten()
                .is_some_and(|v| v.passes()),
            Term::Fail => digest
                .pass
                .get(c)
                .copied()
                .flatten()
                .is_some_and(|v| !v.passes()),
            Term::Level { factor, high } => digest.high(c, *factor) == *high,
            Term::Label(l) => digest.label(c) == l,
        })
    }
}

/// The words of `text`, one space between them.
fn terms_text(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_read_against_the_factors() {
        let names = vec!["l1".to_string(), "s".to_string()];
        let f = Filter::parse("  fail  l1+ s- ", &names).unwrap().unwrap();
        assert_eq!(f.text, "fail l1+ s-");
        assert_eq!(
            f.terms,
            vec![
                Term::Fail,
                Term::Level {
                    factor: 0,
                    high: true
                },
                Term::Level {
                    factor: 1,
                    high: false
                }
            ]
        );
        assert_eq!(Filter::parse("   ", &names), Ok(None));
        let e = Filter::parse("h+", &names).unwrap_err();
        assert!(e.contains("no factor `h`") && e.contains("l1 s"), "{e}");
        let f = Filter::parse("ab", &names).unwrap().unwrap();
        assert_eq!(f.terms, vec![Term::Label("ab".into())]);
    }
}
