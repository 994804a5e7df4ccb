//! The binary's error: a usage error (exit 2) or a failure (exit 1).

use std::fmt::Display;

/// An error with its exit code.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: a flag, expression or file that cannot be used.
    Usage(anyhow::Error),
    /// The input was fine but the computation failed (unstable, infeasible, I/O).
    Failure(anyhow::Error),
}

impl CliError {
    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Failure(_) => 1,
        }
    }

    /// One line: the error and its causes joined by ": ".
    pub fn message(&self) -> String {
        let e = match self {
            CliError::Usage(e) | CliError::Failure(e) => e,
        };
        e.chain()
            .map(|c| one_line(&c.to_string()))
            .collect::<Vec<_>>()
            .join(": ")
    }
}

/// A message on one line: the source snippets some parsers add (`1 | text`, `  ^`) dropped,
/// the remaining lines joined with ": ".
fn one_line(msg: &str) -> String {
    msg.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .filter(|l| !l.starts_with('|') && !l.chars().all(|c| c == '^' || c == ' ' || c == '-'))
        .filter(|l| {
            // "12 | code" snippet lines
            let digits = l.chars().take_while(|c| c.is_ascii_digit()).count();
            !(digits > 0 && l[digits..].trim_start().starts_with('|'))
        })
        .collect::<Vec<_>>()
        .join(": ")
}

/// Result alias.
pub type Result<T, E = CliError> = core::result::Result<T, E>;

/// Wraps as a usage error with context.
pub fn usage<E: Into<anyhow::Error>>(context: impl Display) -> impl FnOnce(E) -> CliError {
    move |e| CliError::Usage(e.into().context(context.to_string()))
}

/// Wraps as a failure with context.
pub fn failure<E: Into<anyhow::Error>>(context: impl Display) -> impl FnOnce(E) -> CliError {
    move |e| CliError::Failure(e.into().context(context.to_string()))
}

/// A usage error from a message.
pub fn usage_msg(msg: impl Display) -> CliError {
    CliError::Usage(anyhow::anyhow!("{msg}"))
}

#[cfg(test)]
mod tests {
    use super::one_line;

    #[test]
    fn toml_snippets_are_folded_into_one_line() {
        let m = "TOML parse error at line 1, column 3\n  |\n1 | vm\n  |   ^\nkey with no value, expected `=`\n";
        assert_eq!(
            one_line(m),
            "TOML parse error at line 1, column 3: key with no value, expected `=`"
        );
    }
}
