//! Step records from oscilloscope CSV text.
//!
//! The thesis's records (Figures 18 and 21) are oscilloscope traces; exported, they look like
//! any of
//!
//! ```text
//! "Time","CH1","CH2"          Zeit;Kanal 1;Kanal 2        X,CH1,Start,Increment,
//! "(s)","(V)","(mV)"          -0,0001;0,0;2,501           Second,Volt,-6.0e-03,2.0e-06,
//! -1.000e-04,0.0,2.501        0,0000;7,0;2,502            -6.0e-03,0.04,,
//! ```
//!
//! so [`parse_csv`] takes: a header line naming the columns (or none: then columns are chosen
//! by 1-based index); units rows between the header and the data (`(s)`, `Volt`, `mV`), and unit
//! annotations in the header (`Time (ms)`, `CH1 [mV]`), which scale the column to SI unless a
//! unit is given in [`CsvOptions`]; comment lines (`#`, `%`, `//`, and `;` when `;` is not the
//! field separator); `,`, `;`, tab or whitespace separated fields, detected from the header;
//! decimal commas when the separator is not a comma (European scopes); quoted fields; scientific
//! notation; trailing empty columns; blank lines; a UTF-8 byte-order mark. Bytes that are not
//! UTF-8 (a Latin-1 `µ`) are read as Latin-1 by [`read_csv`].
//!
//! Everything that is wrong is an [`Error`] naming the **1-based line as an editor shows it**
//! (every line counts: header, units rows, comments, blank lines) and the column: a missing
//! column, a short row, a value that is not a number, NaN or infinity, time that repeats or goes
//! backwards, too few samples, a flat output. Nothing here panics on any input (a property test
//! feeds it arbitrary text).
//!
//! The parser is a line splitter rather than the `csv` crate because the oscilloscope dialects
//! above need multi-character and separator-dependent comment prefixes, units rows that are
//! neither header nor data, and decimal commas, and because error positions must be editor
//! lines, which a line splitter has by construction.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::Read;

/// A column of the CSV file: by its 1-based position or by its header name.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Column {
    /// 1-based position, as a spreadsheet counts.
    Index(usize),
    /// Header name, matched without regard to ASCII case, quotes or a unit annotation (`time`
    /// matches `"Time (ms)"`).
    Name(String),
}

impl Column {
    /// `"3"` → `Index(3)`, anything else → `Name`. Errors on `"0"` (positions are 1-based).
    pub fn parse(s: &str) -> Result<Self> {
        let t = s.trim();
        if !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()) {
            match t.parse::<usize>() {
                Ok(i) if i >= 1 => Ok(Column::Index(i)),
                _ => Err(Error::InvalidOption {
                    name: "column",
                    value: t.to_string(),
                    expected: "a 1-based column number or a header name",
                }),
            }
        } else if t.is_empty() {
            Err(Error::InvalidOption {
                name: "column",
                value: String::new(),
                expected: "a 1-based column number or a header name",
            })
        } else {
            Ok(Column::Name(t.to_string()))
        }
    }

    /// How errors name the column: `'CH2'` or `#3`.
    pub fn label(&self) -> String {
        match self {
            Column::Index(i) => format!("#{i}"),
            Column::Name(n) => format!("'{n}'"),
        }
    }
}

impl std::str::FromStr for Column {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Column::parse(s)
    }
}

/// The field separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Delimiter {
    /// Detected from the first non-comment line: tab, else `;`, else `,`, else whitespace.
    #[default]
    Auto,
    /// `,`
    Comma,
    /// `;`
    Semicolon,
    /// `\t`
    Tab,
    /// Runs of spaces or tabs.
    Whitespace,
}

/// The decimal separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum DecimalSeparator {
    /// `.` always; `,` too when the field separator is not `,` (European scopes write
    /// `0,0012;2,501`).
    #[default]
    Auto,
    /// `.` only.
    Point,
    /// `,` only (a `.` in a number is then an error).
    Comma,
}

/// How to read a CSV record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CsvOptions {
    /// The time column. Default: column 1.
    pub time: Column,
    /// The input (drive voltage) column, when the file has one. Default: none.
    pub input: Option<Column>,
    /// The output (force signal, rate signal) column. Default: column 2.
    pub output: Column,
    /// Unit of the time column as written (`"ms"`, `"us"`); overrides the file's units row or
    /// header annotation. Values are scaled to seconds.
    pub time_unit: Option<String>,
    /// Unit of the input column as written (`"mV"`); scaled to volts.
    pub input_unit: Option<String>,
    /// Unit of the output column as written (`"mV"`); scaled to volts.
    pub output_unit: Option<String>,
    /// Field separator.
    pub delimiter: Delimiter,
    /// Decimal separator.
    pub decimal: DecimalSeparator,
    /// Line prefixes (after leading whitespace) that mark a comment. `";"` only counts when `;`
    /// is not the field separator. Default `#`, `%`, `//`, `;`.
    pub comments: Vec<String>,
    /// Fewest data rows accepted. Default 16.
    pub min_samples: usize,
}

impl Default for CsvOptions {
    fn default() -> Self {
        Self {
            time: Column::Index(1),
            input: None,
            output: Column::Index(2),
            time_unit: None,
            input_unit: None,
            output_unit: None,
            delimiter: Delimiter::Auto,
            decimal: DecimalSeparator::Auto,
            comments: vec!["#".into(), "%".into(), "//".into(), ";".into()],
            min_samples: 16,
        }
    }
}

/// The names under which a record's columns were found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnNames {
    /// Time column (header name, or `#N`).
    pub time: String,
    /// Input column, if read.
    pub input: Option<String>,
    /// Output column.
    pub output: String,
}

/// The factors that took each column to SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scales {
    /// Time factor (to s).
    pub time: f64,
    /// Input factor (to V).
    pub input: f64,
    /// Output factor (to V).
    pub output: f64,
}

/// A measured record: samples in SI units, in file order, time strictly increasing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Input samples (V), when an input column was read.
    pub input: Option<Vec<f64>>,
    /// Output samples (V).
    pub output: Vec<f64>,
    /// The 1-based file line of each sample, for error messages.
    pub lines: Vec<usize>,
    /// The columns read.
    pub columns: ColumnNames,
    /// The unit factors applied.
    pub scales: Scales,
}

impl Record {
    /// A record from samples (no file): lines are numbered as if written by
    /// [`crate::synth::to_csv`] (header on line 1, data from line 2). Checks times and values as
    /// the parser does, except the minimum length and flatness.
    pub fn from_samples(time: Vec<f64>, input: Option<Vec<f64>>, output: Vec<f64>) -> Result<Self> {
        let n = time.len();
        let bad_len = |what: &str, got: usize| Error::InvalidOption {
            name: "samples",
            value: format!("{what} has {got} values, time has {n}"),
            expected: "columns of equal length",
        };
        if output.len() != n {
            return Err(bad_len("output", output.len()));
        }
        if let Some(u) = &input
            && u.len() != n
        {
            return Err(bad_len("input", u.len()));
        }
        let lines: Vec<usize> = (2..n + 2).collect();
        for k in 0..n {
            let line = lines[k];
            let check = |v: f64, col: &str| {
                if v.is_finite() {
                    Ok(())
                } else {
                    Err(Error::NonFinite {
                        line,
                        column: col.to_string(),
                        value: v.to_string(),
                    })
                }
            };
            check(time[k], "'time'")?;
            check(output[k], "'output'")?;
            if let Some(u) = &input {
                check(u[k], "'input'")?;
            }
            if k > 0 {
                check_time(line, time[k], time[k - 1])?;
            }
        }
        Ok(Self {
            time,
            input: input.clone(),
            output,
            lines,
            columns: ColumnNames {
                time: "time".into(),
                input: input.map(|_| "input".into()),
                output: "output".into(),
            },
            scales: Scales {
                time: 1.0,
                input: 1.0,
                output: 1.0,
            },
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The line of sample `k` (clamped), or 0 for an empty record.
    pub(crate) fn line(&self, k: usize) -> usize {
        line_of(&self.lines, k)
    }
}

/// The file line of sample `k` in `lines`, clamped to the last sample; 0 when there is none.
pub(crate) fn line_of(lines: &[usize], k: usize) -> usize {
    lines
        .get(k.min(lines.len().saturating_sub(1)))
        .copied()
        .unwrap_or(0)
}

fn check_time(line: usize, t: f64, previous: f64) -> Result<()> {
    if t == previous {
        Err(Error::RepeatedTime { line, time: t })
    } else if t < previous {
        Err(Error::NonMonotonicTime {
            line,
            time: t,
            previous,
        })
    } else {
        Ok(())
    }
}

/// The factor that takes a value written in `unit` to SI, for the units oscilloscopes print:
/// `s`, `ms`, `us`/`µs`/`μs`, `ns`, `V`, `mV`, `uV`, `kV`, `N`, `mN`, `A`, `mA` (any SI prefix
/// from p to G before `s`, `V`, `N`, `A`), the words `second(s)`, `sec`, `volt(s)`, `newton(s)`,
/// `amp(s)`, `msec`, `usec`, `nsec`, and the same wrapped in `()` or `[]`. `None` if not
/// recognised — and a header or units row naming a selected column's unit that is not
/// recognised is [`Error::UnknownUnit`] listing [`KNOWN_UNITS`], never read as SI (issue 16:
/// `time (msec)` and `mS` once gave poles 1000× off).
pub fn unit_scale(unit: &str) -> Option<f64> {
    let u = unit
        .trim()
        .trim_matches(|c| c == '(' || c == ')' || c == '[' || c == ']')
        .trim();
    if u.is_empty() {
        return None;
    }
    let lower = u.to_lowercase();
    match lower.as_str() {
        "s" | "sec" | "secs" | "second" | "seconds" | "v" | "volt" | "volts" | "newton"
        | "newtons" | "amp" | "amps" | "ampere" | "amperes" => return Some(1.0),
        "mv" | "msec" | "msecs" => return Some(1e-3),
        "usec" | "usecs" | "µsec" | "μsec" => return Some(1e-6),
        "nsec" | "nsecs" => return Some(1e-9),
        _ => {}
    }
    let mut chars = u.chars();
    let first = chars.next()?;
    let rest: String = chars.collect();
    let base_ok = |b: &str| matches!(b, "s" | "V" | "N" | "A");
    if base_ok(u) {
        return Some(1.0);
    }
    let prefix = match first {
        'p' => 1e-12,
        'n' => 1e-9,
        'u' | 'µ' | 'μ' => 1e-6,
        'm' => 1e-3,
        'k' => 1e3,
        'M' => 1e6,
        'G' => 1e9,
        _ => return None,
    };
    if base_ok(&rest) || (rest == "v" && first == 'm') {
        Some(prefix)
    } else {
        None
    }
}

/// Parses one value. `comma` allows a decimal comma.
fn parse_number(s: &str, comma: bool, point: bool) -> std::result::Result<f64, bool> {
    // Err(false): not a number; Err(true): a number that is NaN or infinite.
    let t = s.trim();
    if t.is_empty() {
        return Err(false);
    }
    let owned;
    let text = if t.contains(',') {
        if !comma || t.contains('.') {
            return Err(false);
        }
        owned = t.replace(',', ".");
        owned.as_str()
    } else {
        if !point && t.contains('.') {
            return Err(false);
        }
        t
    };
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(true),
        Err(_) => Err(false),
    }
}

/// Splits a line into trimmed, unquoted fields.
fn split_fields(line: &str, delim: Delimiter) -> Vec<String> {
    let sep = match delim {
        Delimiter::Whitespace | Delimiter::Auto => {
            return line
                .split_whitespace()
                .map(|f| f.trim_matches('"').to_string())
                .collect();
        }
        Delimiter::Comma => ',',
        Delimiter::Semicolon => ';',
        Delimiter::Tab => '\t',
    };
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut in_quotes = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        if in_quotes {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    field.push('"');
                    chars.next();
                } else {
                    in_quotes = false;
                }
            } else {
                field.push(c);
            }
        } else if c == '"' && field.trim().is_empty() {
            field.clear();
            in_quotes = true;
        } else if c == sep {
            fields.push(field.trim().to_string());
            field.clear();
        } else {
            field.push(c);
        }
    }
    fields.push(field.trim().to_string());
    fields
}

/// Counts separator candidates outside quotes.
fn detect_delimiter(line: &str) -> Delimiter {
    let (mut tabs, mut semis, mut commas) = (0, 0, 0);
    let mut in_quotes = false;
    for c in line.chars() {
        match c {
            '"' => in_quotes = !in_quotes,
            '\t' if !in_quotes => tabs += 1,
            ';' if !in_quotes => semis += 1,
            ',' if !in_quotes => commas += 1,
            _ => {}
        }
    }
    if tabs > 0 {
        Delimiter::Tab
    } else if semis > 0 {
        Delimiter::Semicolon
    } else if commas > 0 {
        Delimiter::Comma
    } else {
        Delimiter::Whitespace
    }
}

/// The units [`unit_scale`] knows, as listed in an [`Error::UnknownUnit`] message.
pub const KNOWN_UNITS: &str = "s, ms, us, µs, ns (any prefix p n u m k M G before s, V, N, A), \
V, mV, kV, N, mN, kN, A, mA, sec, msec, usec, nsec, second(s), volt(s), newton(s), amp(s)";

/// A header cell's annotation: absent, a known unit's scale, or an unknown unit's text.
#[derive(Debug, Clone, PartialEq)]
enum Annotation {
    None,
    Scale(f64),
    Unknown(String),
}

impl Annotation {
    fn scale(&self) -> Option<f64> {
        match self {
            Annotation::Scale(s) => Some(*s),
            _ => None,
        }
    }
}

/// A header cell without its unit annotation, and the annotation: `Time (ms)` → (`Time`,
/// 1e-3); `time (msec)` is known, `Time (furlong)` is an unknown unit.
fn split_annotation(cell: &str) -> (String, Annotation) {
    let c = cell.trim();
    for (open, close) in [('(', ')'), ('[', ']')] {
        if c.ends_with(close)
            && let Some(i) = c.rfind(open)
        {
            let name = c[..i].trim();
            let unit = &c[i + 1..c.len() - close.len_utf8()];
            if !name.is_empty() {
                return (
                    name.to_string(),
                    match unit_scale(unit) {
                        Some(f) => Annotation::Scale(f),
                        None => Annotation::Unknown(unit.trim().to_string()),
                    },
                );
            }
        }
    }
    (c.to_string(), Annotation::None)
}

fn is_comment(trimmed: &str, prefixes: &[String], delim: Delimiter) -> bool {
    prefixes.iter().any(|p| {
        !p.is_empty()
            && trimmed.starts_with(p.as_str())
            && !(p == ";" && delim == Delimiter::Semicolon)
    })
}

/// Largest record [`read_csv`] reads, bytes (256 MiB: ten million samples of three columns
/// as an oscilloscope writes them). `/dev/zero` or an endless pipe stops here with
/// [`Error::InputTooLarge`] instead of filling memory.
pub const MAX_RECORD_BYTES: u64 = 256 << 20;

/// Reads a record from a byte stream (a file, stdin): UTF-8, or Latin-1 where the bytes are not
/// UTF-8, reading at most [`MAX_RECORD_BYTES`]. See [`parse_csv`] and [`read_csv_limited`].
pub fn read_csv(reader: impl Read, opts: &CsvOptions) -> Result<Record> {
    read_csv_limited(reader, opts, MAX_RECORD_BYTES)
}

/// [`read_csv`] with a caller's size limit (bytes): one byte more is [`Error::InputTooLarge`],
/// and nothing beyond it is read.
pub fn read_csv_limited(reader: impl Read, opts: &CsvOptions, limit: u64) -> Result<Record> {
    let mut bytes = Vec::new();
    reader
        .take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::Read(e.to_string()))?;
    if bytes.len() as u64 > limit {
        return Err(Error::InputTooLarge { limit });
    }
    let text = match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => e.into_bytes().iter().map(|&b| b as char).collect(),
    };
    parse_csv(&text, opts)
}

/// Where each selected column sits, and how it is named and scaled.
struct Selected {
    index: usize,
    label: String,
    explicit: Option<f64>,
    from_file: Option<f64>,
}

impl Selected {
    fn scale(&self) -> f64 {
        self.explicit.or(self.from_file).unwrap_or(1.0)
    }
}

/// What each selected column is, for messages (time, input, output).
const SLOT_NAMES: [&str; 3] = ["time column", "input column", "output column"];

fn explicit_scale(unit: &Option<String>, what: &'static str) -> Result<Option<f64>> {
    match unit {
        None => Ok(None),
        Some(u) => unit_scale(u).map(Some).ok_or_else(|| Error::UnknownUnit {
            what,
            unit: u.clone(),
        }),
    }
}

/// Parses CSV text into a [`Record`] (the module documentation lists the dialects). Samples are
/// scaled to SI; time must increase strictly.
pub fn parse_csv(text: &str, opts: &CsvOptions) -> Result<Record> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let explicit = [
        explicit_scale(&opts.time_unit, "time column")?,
        explicit_scale(&opts.input_unit, "input column")?,
        explicit_scale(&opts.output_unit, "output column")?,
    ];
    // The first line that is neither blank, nor a comment, nor starting with ';' fixes the
    // delimiter; only then can ';' lines be told apart (comments unless ';' separates fields).
    let hard: Vec<String> = opts
        .comments
        .iter()
        .filter(|p| *p != ";")
        .cloned()
        .collect();
    let delim = match opts.delimiter {
        Delimiter::Auto => text
            .lines()
            .map(str::trim)
            .find(|l| {
                !l.is_empty() && !is_comment(l, &hard, Delimiter::Auto) && !l.starts_with(';')
            })
            .map(detect_delimiter)
            .unwrap_or(Delimiter::Comma),
        d => d,
    };
    let (comma, point) = match opts.decimal {
        DecimalSeparator::Auto => (delim != Delimiter::Comma, true),
        DecimalSeparator::Point => (false, true),
        DecimalSeparator::Comma => (true, false),
    };

    let wanted: Vec<(usize, &Column)> = [Some(&opts.time), opts.input.as_ref(), Some(&opts.output)]
        .into_iter()
        .enumerate()
        .filter_map(|(i, c)| c.map(|c| (i, c)))
        .collect();

    if let Some((_, c)) = wanted.iter().find(|(_, c)| **c == Column::Index(0)) {
        return Err(Error::InvalidOption {
            name: "column",
            value: c.label(),
            expected: "a 1-based column number or a header name",
        });
    }
    let mut selected: Vec<Option<Selected>> = vec![None, None, None];
    let mut header_line = 0usize;
    let mut time = Vec::new();
    let mut input = Vec::new();
    let mut output = Vec::new();
    let mut lines = Vec::new();
    let mut started = false;

    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() || is_comment(trimmed, &opts.comments, delim) {
            continue;
        }
        let fields = split_fields(raw, delim);
        if fields.iter().all(|f| f.is_empty()) {
            continue;
        }
        if header_line == 0 {
            header_line = line;
            let numeric = fields.iter().filter(|f| !f.is_empty()).all(|f| {
                parse_number(f, comma, point).is_ok() || parse_number(f, comma, point) == Err(true)
            });
            if numeric {
                // Headerless: positions only.
                for &(slot, col) in &wanted {
                    match col {
                        Column::Index(k) => {
                            selected[slot] = Some(Selected {
                                index: k - 1,
                                label: col.label(),
                                explicit: explicit[slot],
                                from_file: None,
                            })
                        }
                        Column::Name(_) => {
                            return Err(Error::MissingColumn {
                                line,
                                column: col.label(),
                                available: "none: the file has no header line".into(),
                            });
                        }
                    }
                }
                // Fall through: this line is data.
            } else {
                let cells: Vec<(String, Annotation)> =
                    fields.iter().map(|f| split_annotation(f)).collect();
                for &(slot, col) in &wanted {
                    let (index, label) = match col {
                        Column::Index(k) => {
                            let name = fields
                                .get(k - 1)
                                .filter(|f| !f.is_empty())
                                .map(|f| format!("'{f}'"))
                                .unwrap_or_else(|| col.label());
                            (k - 1, name)
                        }
                        Column::Name(n) => {
                            let want = n.trim().trim_matches('"');
                            let hit = fields.iter().zip(&cells).position(|(f, (base, _))| {
                                f.eq_ignore_ascii_case(want) || base.eq_ignore_ascii_case(want)
                            });
                            match hit {
                                Some(k) => (k, format!("'{}'", fields[k])),
                                None => {
                                    let available = fields
                                        .iter()
                                        .filter(|f| !f.is_empty())
                                        .map(|f| format!("'{f}'"))
                                        .collect::<Vec<_>>()
                                        .join(", ");
                                    return Err(Error::MissingColumn {
                                        line,
                                        column: col.label(),
                                        available,
                                    });
                                }
                            }
                        }
                    };
                    if let Some((_, Annotation::Unknown(unit))) = cells.get(index)
                        && explicit[slot].is_none()
                    {
                        return Err(Error::UnknownUnit {
                            what: SLOT_NAMES[slot],
                            unit: unit.clone(),
                        });
                    }
                    selected[slot] = Some(Selected {
                        index,
                        label,
                        explicit: explicit[slot],
                        from_file: cells.get(index).and_then(|c| c.1.scale()),
                    });
                }
                continue;
            }
        }
        // A role given the time column itself (`--output-col 1`) fits time against time.
        if let Some(t) = &selected[0] {
            for slot in [1, 2] {
                if let Some(sel) = &selected[slot]
                    && sel.index == t.index
                {
                    return Err(Error::SameColumn {
                        what: SLOT_NAMES[slot],
                        column: sel.label.clone(),
                    });
                }
            }
        }
        // A data row, or a units row before the data.
        let mut values = [0.0f64; 3];
        let mut failures: Vec<(usize, Error)> = Vec::new();
        let mut parsed = 0;
        for (slot, sel) in selected.iter().enumerate() {
            let Some(sel) = sel else { continue };
            let Some(field) = fields.get(sel.index) else {
                failures.push((
                    slot,
                    Error::MissingField {
                        line,
                        column: sel.label.clone(),
                        fields: fields.len(),
                    },
                ));
                continue;
            };
            match parse_number(field, comma, point) {
                Ok(v) => {
                    values[slot] = v * sel.scale();
                    parsed += 1;
                }
                Err(true) => {
                    parsed += 1;
                    failures.push((
                        slot,
                        Error::NonFinite {
                            line,
                            column: sel.label.clone(),
                            value: field.clone(),
                        },
                    ))
                }
                Err(false) => failures.push((
                    slot,
                    Error::BadNumber {
                        line,
                        column: sel.label.clone(),
                        value: field.clone(),
                    },
                )),
            }
        }
        if let Some((_, err)) = failures.first() {
            let units_row = !started
                && parsed == 0
                && failures
                    .iter()
                    .all(|(_, e)| matches!(e, Error::BadNumber { .. }));
            if units_row {
                // A row naming at least one known unit is a units row, and then every selected
                // column's entry must be known; a row naming none (a second title line) is
                // skipped as before.
                let units_row = selected.iter().flatten().any(|sel| {
                    fields
                        .get(sel.index)
                        .is_some_and(|f| unit_scale(f).is_some())
                });
                for (slot, sel) in selected.iter_mut().enumerate() {
                    let Some(sel) = sel else { continue };
                    if !units_row {
                        break;
                    }
                    let Some(field) = fields.get(sel.index).filter(|f| !f.trim().is_empty()) else {
                        continue;
                    };
                    match unit_scale(field) {
                        Some(scale) => sel.from_file = Some(scale),
                        None if sel.explicit.is_none() => {
                            return Err(Error::UnknownUnit {
                                what: SLOT_NAMES[slot],
                                unit: field.clone(),
                            });
                        }
                        None => {}
                    }
                }
                continue;
            }
            return Err(err.clone());
        }
        started = true;
        let t = values[0];
        if let Some(&previous) = time.last() {
            check_time(line, t, previous)?;
        }
        time.push(t);
        if selected[1].is_some() {
            input.push(values[1]);
        }
        output.push(values[2]);
        lines.push(line);
    }
    if header_line == 0 {
        return Err(Error::Empty);
    }
    let n = time.len();
    let (first_line, last_line) = match (lines.first(), lines.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => (header_line, header_line),
    };
    if n < opts.min_samples.max(1) {
        return Err(Error::TooFewSamples {
            what: "the record",
            got: n,
            needed: opts.min_samples.max(1),
            first_line,
            last_line,
        });
    }
    let label = |slot: usize| {
        selected[slot]
            .as_ref()
            .map(|s| s.label.clone())
            .unwrap_or_default()
    };
    if output.iter().all(|&v| v == output[0]) {
        return Err(Error::FlatOutput {
            column: label(2),
            value: output[0],
            first_line,
            last_line,
        });
    }
    let scale = |slot: usize| selected[slot].as_ref().map(Selected::scale).unwrap_or(1.0);
    Ok(Record {
        time,
        input: selected[1].is_some().then_some(input),
        output,
        lines,
        columns: ColumnNames {
            time: label(0),
            input: selected[1].as_ref().map(|s| s.label.clone()),
            output: label(2),
        },
        scales: Scales {
            time: scale(0),
            input: scale(1),
            output: scale(2),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(input: bool) -> CsvOptions {
        CsvOptions {
            input: input.then_some(Column::Index(2)),
            output: Column::Index(if input { 3 } else { 2 }),
            min_samples: 3,
            ..CsvOptions::default()
        }
    }

    fn data(n: usize) -> String {
        (0..n)
            .map(|k| format!("{},{},{}\n", k as f64 * 1e-3, 1.0, k as f64 * 0.5))
            .collect()
    }

    #[test]
    fn quoted_header_units_row_and_annotations() {
        let text =
            "\"Time\",\"CH1\",\"CH2 [mV]\"\n\"(ms)\",\"(V)\",\"\"\n0,0,100\n1,7,200\n2,7,300\n";
        let r = parse_csv(
            text,
            &CsvOptions {
                input: Some(Column::Name("ch1".into())),
                output: Column::Name("CH2".into()),
                min_samples: 3,
                ..CsvOptions::default()
            },
        )
        .unwrap();
        assert_eq!(r.time, vec![0.0, 1e-3, 2e-3]);
        assert_eq!(r.input.as_deref(), Some(&[0.0, 7.0, 7.0][..]));
        assert!((r.output[2] - 0.3).abs() < 1e-15);
        assert_eq!(r.lines, vec![3, 4, 5]);
        assert_eq!(r.scales.output, 1e-3);
    }

    #[test]
    fn european_scope() {
        let text = "; exported by scope\nZeit;Kanal 1;Kanal 2\n-0,001;0,0;2,5\n0,000;7,0;2,51\n0,001;7,0;2,53\n";
        let r = parse_csv(text, &opts(true)).unwrap();
        assert_eq!(r.time, vec![-0.001, 0.0, 0.001]);
        assert_eq!(r.output, vec![2.5, 2.51, 2.53]);
        assert_eq!(r.lines, vec![3, 4, 5]);
    }

    #[test]
    fn rigol_style_with_trailing_columns() {
        let text = "X,CH1,Start,Increment,\nSecond,Volt,-6.0e-03,2.0e-06,\n-6.0e-03,4.0e-02,,\n-5.998e-03,4.4e-02,,\n-5.996e-03,4.8e-02,,\n";
        let r = parse_csv(text, &opts(false)).unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!(r.output[1], 4.4e-2);
        assert_eq!(r.columns.output, "'CH1'");
    }

    #[test]
    fn headerless_and_explicit_units() {
        let text = "# no header\n0 1 10\n1 1 20\n2 1 30\n";
        let r = parse_csv(
            text,
            &CsvOptions {
                time_unit: Some("us".into()),
                output_unit: Some("mV".into()),
                ..opts(true)
            },
        )
        .unwrap();
        assert_eq!(r.time[2], 2e-6);
        assert!((r.output[0] - 0.01).abs() < 1e-15);
    }

    #[test]
    fn errors_name_the_line() {
        let o = opts(true);
        let mut t = format!("time,u,y\n{}", data(5));
        t.push_str("0.0035,1,3\n");
        assert!(matches!(
            parse_csv(&t, &o),
            Err(Error::NonMonotonicTime { line: 7, .. })
        ));
        let t = format!("time,u,y\n{}0.004,1,2\n", data(5));
        assert!(matches!(
            parse_csv(&t, &o),
            Err(Error::RepeatedTime { line: 7, .. })
        ));
        let t = "time,u,y\n# c\n\n0,1,2\n0.1,1,NaN\n";
        assert!(matches!(
            parse_csv(t, &o),
            Err(Error::NonFinite { line: 5, .. })
        ));
        let t = "time,u,y\n0,1,2\n0.1,1\n";
        assert!(matches!(
            parse_csv(t, &o),
            Err(Error::MissingField { line: 3, .. })
        ));
        let t = "time,u,y\n0,1,2\n0.1,1,x\n";
        let e = parse_csv(t, &o).unwrap_err();
        assert_eq!(e.to_string(), "line 3, column 'y': 'x' is not a number");
        let t = "time,u,y\n0,1,2\n0.1,1,2\n";
        assert!(matches!(
            parse_csv(
                t,
                &CsvOptions {
                    min_samples: 16,
                    ..o.clone()
                }
            ),
            Err(Error::TooFewSamples {
                got: 2,
                first_line: 2,
                last_line: 3,
                ..
            })
        ));
        let t = format!(
            "time,u,y\n{}",
            (0..5).map(|k| format!("{k},1,2\n")).collect::<String>()
        );
        assert!(matches!(
            parse_csv(&t, &o),
            Err(Error::FlatOutput {
                first_line: 2,
                last_line: 6,
                ..
            })
        ));
        let e = parse_csv(
            "time,u,y\n0,1,2\n",
            &CsvOptions {
                output: Column::Name("force".into()),
                ..o
            },
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 1: no column 'force' in the header (columns: 'time', 'u', 'y')"
        );
    }

    #[test]
    fn units() {
        assert_eq!(unit_scale("mV"), Some(1e-3));
        assert_eq!(unit_scale("(ms)"), Some(1e-3));
        assert_eq!(unit_scale("µs"), Some(1e-6));
        assert_eq!(unit_scale("Volt"), Some(1.0));
        assert_eq!(unit_scale("kN"), Some(1e3));
        assert_eq!(unit_scale("furlong"), None);
        assert_eq!(Column::parse("3").unwrap(), Column::Index(3));
        assert!(Column::parse("0").is_err());
    }
}
