//! The crate's one error type. Every variant that concerns a value in the file names its field
//! path (`controller.gain`), its 1-based line and column, the value as written and what is
//! allowed.

use std::ops::Range;

/// Everything that can go wrong reading or editing a gripper file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Not TOML, a value of the wrong type, an unknown key (the valid ones are listed) or a
    /// missing one — as the TOML reader reports it, at its place in the file.
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column (in characters).
        column: usize,
        /// What is wrong, with the field and the keys allowed there.
        message: String,
    },
    /// A well-typed value that is not allowed.
    #[error("line {line}, column {column}: {path} = {value}: {allowed}")]
    Invalid {
        /// Field path, e.g. `apparatus.gearbox.backlash`.
        path: String,
        /// 1-based line of the value (of the section header when the key is absent).
        line: usize,
        /// 1-based column of the value.
        column: usize,
        /// The value as written in the file.
        value: String,
        /// What is allowed, in words with the range and unit.
        allowed: String,
    },
    /// A command would overwrite a section whose values were changed by hand since the last
    /// command wrote it (its `written_hash` no longer matches).
    #[error(
        "[{section}] was edited by hand since a command last wrote it (its written_hash {stored} no longer matches its values, {actual}); pass --force to overwrite it"
    )]
    HandEdited {
        /// The section, e.g. `model`.
        section: String,
        /// The hash stored in the file.
        stored: String,
        /// The hash of the values now in the file.
        actual: String,
    },
}

/// Result alias for this crate.
pub type Result<T, E = Error> = core::result::Result<T, E>;

/// 1-based line and column (in characters) of byte `offset` of `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let mut start = offset;
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let before = &text[..start];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// A TOML reader error at its place, prefixed with the field path found there.
pub(crate) fn from_toml(text: &str, e: &toml::de::Error) -> Error {
    let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
    let message = e.message().trim().to_string();
    let path = e.span().and_then(|s| {
        let doc = toml_edit::Document::parse(text).ok()?;
        let mut path = Vec::new();
        path_at(doc.as_table(), s.start, &mut path);
        (!path.is_empty()).then(|| path.join("."))
    });
    Error::Syntax {
        line,
        column,
        message: match path {
            Some(p) => format!("{p}: {message}"),
            None => message,
        },
    }
}

/// The key path whose key or value span holds `offset` (the deepest one).
fn path_at(table: &dyn toml_edit::TableLike, offset: usize, path: &mut Vec<String>) {
    for (k, item) in table.iter() {
        let in_key = table
            .key(k)
            .and_then(|key| key.span())
            .is_some_and(|s| s.contains(&offset));
        let in_item = item.span().is_some_and(|s| s.contains(&offset));
        if in_key || in_item {
            path.push(k.to_string());
            if let Some(t) = item.as_table_like() {
                path_at(t, offset, path);
            }
            return;
        }
        // A [table] header's span covers only the header: look inside every table.
        if let Some(t) = item.as_table_like() {
            let before = path.len();
            path.push(k.to_string());
            path_at(t, offset, path);
            if path.len() > before + 1 {
                return;
            }
            path.truncate(before);
        }
    }
}

/// Where a field path points in the file, and its value as written: the value's span when the
/// key is present, else the deepest table present (its header), else the file's start.
pub(crate) fn locate(text: &str, doc: &toml_edit::Document<&str>, path: &str) -> Located {
    let mut item: Option<&toml_edit::Item> = None;
    let mut table: &dyn toml_edit::TableLike = doc.as_table();
    let mut span: Option<Range<usize>> = None;
    let mut found = true;
    for key in path.split('.') {
        match table.get(key) {
            Some(it) => {
                span = it.span().or(span);
                if let Some(t) = it.as_table_like() {
                    table = t;
                }
                item = Some(it);
            }
            None => {
                found = false;
                break;
            }
        }
    }
    let (line, column) = span.map_or((1, 1), |s| line_column(text, s.start));
    let value = match item {
        Some(it) if found => it
            .as_value()
            .map(|v| v.to_string().trim().to_string())
            .unwrap_or_else(|| "(a table)".into()),
        _ => "(absent)".into(),
    };
    Located {
        line,
        column,
        value,
    }
}

/// A field's place and text.
pub(crate) struct Located {
    pub line: usize,
    pub column: usize,
    pub value: String,
}

/// An [`Error::Invalid`] for `path` of `text`.
pub(crate) fn invalid(
    text: &str,
    doc: &toml_edit::Document<&str>,
    path: &str,
    allowed: impl Into<String>,
) -> Error {
    let at = locate(text, doc, path);
    Error::Invalid {
        path: path.to_string(),
        line: at.line,
        column: at.column,
        value: at.value,
        allowed: allowed.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_characters() {
        let t = "a = 1\nℓ = 2\n";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, 6), (2, 1));
        // "ℓ" is three bytes and one character: "=" is the third character of line 2.
        assert_eq!(line_column(t, 6 + 3 + 1), (2, 3));
    }
}
