//! Names of factors and of the columns of `deltatol analyze`: what a name
//! may be so that every term (`l1*l2`) and ANOVA row is unambiguous. The
//! study validates its factor names with the same rule.

/// Longest factor name.
const MAX_NAME_CHARS: usize = 32;
/// Names the ANOVA table gives its group rows (compared without case), and
/// the column names `deltatol analyze` reads as replicates or blocks.
pub const RESERVED_NAMES: [&str; 7] = [
    "Model",
    "Linear",
    "Blocks",
    "Error",
    "Total",
    "replicate",
    "block",
];

/// The identity of a defining relation and of a term product
/// (`I = A*B*C*D`): no factor may be named so.
const IDENTITY_NAME: &str = "I";

/// A factor name (also a column name of `deltatol analyze`): a letter,
/// then letters, digits, `_`, `-` or `.`, at most 32 characters, and none
/// of [`RESERVED_NAMES`], `I` or `N-Way Interactions`, so that every term
/// and ANOVA row is unambiguous.
pub fn check_name(name: &str) -> Result<(), String> {
    let shown: String = name
        .chars()
        .take(MAX_NAME_CHARS + 1)
        .collect::<String>()
        .escape_debug()
        .to_string();
    let mut chars = name.chars();
    let first_ok = chars.next().is_some_and(|c| c.is_ascii_alphabetic());
    let rest_ok = chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if !first_ok || !rest_ok || name.chars().count() > MAX_NAME_CHARS {
        return Err(format!(
            "`{shown}`: a name is a letter, then letters, digits, `_`, `-` or `.`, \
             at most {MAX_NAME_CHARS} characters"
        ));
    }
    if RESERVED_NAMES.iter().any(|r| r.eq_ignore_ascii_case(name)) {
        return Err(format!(
            "`{name}` is reserved (ANOVA rows and analyze columns use the names {})",
            RESERVED_NAMES.join(", ")
        ));
    }
    if name == IDENTITY_NAME {
        return Err(format!(
            "`{IDENTITY_NAME}` is reserved: it is the identity of a defining relation \
             (`I = A*B*C*D`), which a factor of that name would read as"
        ));
    }
    Ok(())
}
