//! A parser for transfer-function expressions in `s`.
//!
//! Grammar (whitespace is ignored; juxtaposition multiplies, so `830(s+5.2)` and `2s` work):
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/')? unary)*
//! unary   := ('+' | '-') unary | power
//! power   := primary ('^' exponent)?        exponent := ('+' | '-')? integer | '(' ... ')'
//! primary := number | 's' | '(' expr ')'
//! number  := digits ['.' digits] [('e' | 'E') ['+' | '-'] digits]   (also '.5')
//! ```
//! `-s^2` is `-(s^2)`; `^` takes an integer exponent only (a transfer function raised to a
//! fraction is not rational). Errors name the character position and what was expected.
//!
//! Hostile input is bounded: parentheses nest at most [`MAX_NESTING`] deep (the parser is
//! recursive only through them; runs of unary signs are folded in a loop), an expression has at
//! most [`MAX_EXPRESSION_CHARS`] characters, and what an error quotes is shortened by
//! [`shorten`]. [`from_json`] reads the `{"num": [...], "den": [...]}` coefficient form with a
//! size cap; both routes build through [`TransferFunction::new`], which holds the degree cap.

use crate::error::{Error, Result, representable};
use crate::tf::TransferFunction;

/// Largest exponent accepted after `^` (keeps `s^99999999` from allocating a huge polynomial).
const MAX_EXPONENT: u32 = 64;

/// Largest polynomial degree an expression may build, in numerator or denominator (the shared
/// [`crate::tf::MAX_DEGREE`]): nested powers such as `((s+1)^64)^64` are refused before they take
/// minutes.
pub use crate::tf::MAX_DEGREE;

/// Parses an expression such as `830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))` or
/// `1e6*s/(s^2+1.4e4*s+1.8e9)` into a transfer function. The result may be improper; call
/// [`TransferFunction::ensure_proper`] where that matters.
pub fn parse(input: &str) -> Result<TransferFunction> {
    if input.len() > MAX_EXPRESSION_CHARS {
        return Err(Error::Parse {
            position: MAX_EXPRESSION_CHARS,
            expected: format!("an expression of at most {MAX_EXPRESSION_CHARS} characters"),
            found: format!("{} bytes ({})", input.len(), shorten(input, QUOTE_CHARS)),
        });
    }
    let chars: Vec<char> = input.chars().collect();
    let mut p = Parser {
        chars,
        pos: 0,
        depth: 0,
    };
    p.skip_ws();
    if p.peek().is_none() {
        return Err(p.error("an expression"));
    }
    let tf = p.expr()?;
    p.skip_ws();
    if p.peek().is_some() {
        return Err(p.error("an operator (+ - * / ^) or the end of the expression"));
    }
    Ok(tf)
}

/// Deepest nesting of parentheses accepted (each level is one recursion of the parser; 7,000
/// once overflowed the stack). Far above anything written by hand.
pub const MAX_NESTING: usize = 100;

/// Longest expression accepted, in bytes.
pub const MAX_EXPRESSION_CHARS: usize = 10_000;

/// How many characters of user text an error quotes at most.
pub const QUOTE_CHARS: usize = 40;

/// `text` cut to at most `max` characters, with `…` and the full length when it was cut, so an
/// error message that quotes user input stays one readable line.
pub fn shorten(text: &str, max: usize) -> String {
    let n = text.chars().count();
    if n <= max {
        return text.to_string();
    }
    let head: String = text.chars().take(max).collect();
    format!("{head}… ({n} characters)")
}

/// Largest `@file.json` coefficient file accepted by [`from_json`], bytes (1 MiB: 200-degree
/// polynomials written out in full take under 10 KB).
pub const MAX_JSON_BYTES: u64 = 1 << 20;

/// Reads a transfer function from JSON `{"num": [...], "den": [...]}` (descending coefficients)
/// from a reader, reading at most [`MAX_JSON_BYTES`] (a larger input is
/// [`Error::InputTooLarge`], not read further). The coefficients go through
/// [`TransferFunction::new`], so the degree cap and the magnitude range hold here as for
/// [`parse`].
pub fn from_json(reader: impl std::io::Read) -> Result<TransferFunction> {
    let bytes = read_limited(reader, MAX_JSON_BYTES, "the coefficient file")?;
    let text = std::str::from_utf8(&bytes).map_err(|e| Error::Input {
        what: "the coefficient file",
        message: format!("not UTF-8 text ({e})"),
    })?;
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct NumDen {
        num: Vec<f64>,
        den: Vec<f64>,
    }
    let nd: NumDen = serde_json::from_str(text).map_err(|e| Error::Input {
        what: "the coefficient file",
        message: format!(
            "{e}; expected JSON with \"num\" and \"den\" arrays of descending coefficients"
        ),
    })?;
    for (v, name) in [(&nd.num, "num"), (&nd.den, "den")] {
        if v.len() > MAX_DEGREE + 1 {
            return Err(Error::DegreeTooHigh {
                degree: v.len() - 1,
                max: MAX_DEGREE,
            })
            .map_err(|e| Error::Input {
                what: "the coefficient file",
                message: format!("\"{name}\": {e}"),
            });
        }
    }
    TransferFunction::from_descending(&nd.num, &nd.den)
}

/// Reads all of `reader` but at most `limit` bytes: one byte more is [`Error::InputTooLarge`]
/// naming `what`, and nothing beyond it is read (so `/dev/zero` costs `limit` bytes, not memory
/// without end).
pub fn read_limited(reader: impl std::io::Read, limit: u64, what: &'static str) -> Result<Vec<u8>> {
    use std::io::Read;
    let mut out = Vec::new();
    reader
        .take(limit.saturating_add(1))
        .read_to_end(&mut out)
        .map_err(|e| Error::Input {
            what,
            message: e.to_string(),
        })?;
    if out.len() as u64 > limit {
        return Err(Error::InputTooLarge { what, limit });
    }
    Ok(out)
}

struct Parser {
    chars: Vec<char>,
    pos: usize,
    depth: usize,
}

/// Refuses a result whose numerator or denominator exceeds [`MAX_DEGREE`].
fn bounded(tf: TransferFunction, at: usize) -> Result<TransferFunction> {
    let d = tf.num().degree().max(tf.den().degree());
    if d > MAX_DEGREE {
        return Err(Error::Parse {
            position: at,
            expected: format!("an expression of degree at most {MAX_DEGREE}"),
            found: format!("degree {d}"),
        });
    }
    Ok(tf)
}

impl Parser {
    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).copied()
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.pos += 1;
        }
    }

    fn found(&self) -> String {
        match self.peek() {
            None => "the end of the expression".into(),
            Some(c) => format!("'{c}'"),
        }
    }

    fn error(&self, expected: &str) -> Error {
        Error::Parse {
            position: self.pos,
            expected: expected.into(),
            found: self.found(),
        }
    }

    fn error_at(&self, position: usize, expected: &str, found: String) -> Error {
        Error::Parse {
            position,
            expected: expected.into(),
            found,
        }
    }

    fn expr(&mut self) -> Result<TransferFunction> {
        let mut acc = self.term()?;
        loop {
            self.skip_ws();
            match self.peek() {
                Some('+') => {
                    let at = self.pos;
                    self.pos += 1;
                    let rhs = self.term()?;
                    acc = bounded(&acc + &rhs, at)?;
                }
                Some('-') => {
                    let at = self.pos;
                    self.pos += 1;
                    let rhs = self.term()?;
                    acc = bounded(&acc - &rhs, at)?;
                }
                _ => return Ok(acc),
            }
        }
    }

    fn term(&mut self) -> Result<TransferFunction> {
        let mut acc = self.unary()?;
        loop {
            self.skip_ws();
            match self.peek() {
                Some('*') => {
                    let at = self.pos;
                    self.pos += 1;
                    let rhs = self.unary()?;
                    acc = bounded(&acc * &rhs, at)?;
                }
                Some('/') => {
                    let at = self.pos;
                    self.pos += 1;
                    let rhs = self.unary()?;
                    acc = (&acc / &rhs).map_err(|e| match e {
                        Error::ZeroDenominator => self.error_at(
                            at,
                            "a divisor that is not identically zero",
                            "division by zero".into(),
                        ),
                        other => other,
                    })?;
                    acc = bounded(acc, at)?;
                }
                // Juxtaposition: `2s`, `830(s+5.2)`, `(s+1)(s+2)`.
                Some(c) if c == 's' || c == '(' || c.is_ascii_digit() || c == '.' => {
                    let at = self.pos;
                    let rhs = self.power()?;
                    acc = bounded(&acc * &rhs, at)?;
                }
                _ => return Ok(acc),
            }
        }
    }

    fn unary(&mut self) -> Result<TransferFunction> {
        // A run of signs is folded in a loop (100,000 of them once overflowed the stack).
        let mut negative = false;
        loop {
            self.skip_ws();
            match self.peek() {
                Some('-') => negative = !negative,
                Some('+') => {}
                _ => break,
            }
            self.pos += 1;
        }
        let p = self.power()?;
        Ok(if negative { -&p } else { p })
    }

    fn power(&mut self) -> Result<TransferFunction> {
        let base = self.primary()?;
        self.skip_ws();
        if self.peek() != Some('^') {
            return Ok(base);
        }
        self.pos += 1;
        let n = self.exponent()?;
        let at = self.pos;
        let d = base.num().degree().max(base.den().degree());
        if d * n.unsigned_abs() as usize > MAX_DEGREE {
            return Err(Error::Parse {
                position: at,
                expected: format!("an expression of degree at most {MAX_DEGREE}"),
                found: format!("degree {}", d * n.unsigned_abs() as usize),
            });
        }
        base.powi(n).map_err(|e| match e {
            Error::ZeroDenominator => {
                self.error_at(at, "a non-zero base for a negative power", "zero".into())
            }
            other => other,
        })
    }

    fn exponent(&mut self) -> Result<i32> {
        self.skip_ws();
        let paren = self.peek() == Some('(');
        if paren {
            self.pos += 1;
            self.skip_ws();
        }
        let mut sign = 1;
        match self.peek() {
            Some('-') => {
                sign = -1;
                self.pos += 1;
            }
            Some('+') => self.pos += 1,
            _ => {}
        }
        self.skip_ws();
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.error("an integer exponent"));
        }
        if self.peek() == Some('.') {
            return Err(self.error("an integer exponent (fractional powers are not rational)"));
        }
        let text: String = self.chars[start..self.pos].iter().collect();
        let n: u32 = text
            .parse()
            .ok()
            .filter(|&n| n <= MAX_EXPONENT)
            .ok_or_else(|| {
                self.error_at(
                    start,
                    "an exponent of at most 64",
                    format!("'{}'", shorten(&text, QUOTE_CHARS)),
                )
            })?;
        if paren {
            self.skip_ws();
            if self.peek() != Some(')') {
                return Err(self.error("')' closing the exponent"));
            }
            self.pos += 1;
        }
        Ok(sign * n as i32)
    }

    fn primary(&mut self) -> Result<TransferFunction> {
        self.skip_ws();
        match self.peek() {
            Some('s') => {
                self.pos += 1;
                if self.peek().is_some_and(|c| c.is_alphanumeric() || c == '_') {
                    return Err(self.error("an operator after 's' (the only variable is s)"));
                }
                Ok(TransferFunction::s())
            }
            Some('(') => {
                let open = self.pos;
                if self.depth >= MAX_NESTING {
                    return Err(self.error_at(
                        open,
                        &format!("parentheses nested at most {MAX_NESTING} deep"),
                        "a deeper '('".into(),
                    ));
                }
                self.pos += 1;
                self.depth += 1;
                let inner = self.paren_body(open);
                self.depth -= 1;
                inner
            }
            Some(c) if c.is_ascii_digit() || c == '.' => self.number(),
            _ => Err(self.error("a number, 's' or '('")),
        }
    }

    fn paren_body(&mut self, open: usize) -> Result<TransferFunction> {
        self.skip_ws();
        if self.peek() == Some(')') {
            return Err(self.error("an expression inside the parentheses"));
        }
        let inner = self.expr()?;
        self.skip_ws();
        if self.peek() != Some(')') {
            let found = self.found();
            return Err(self.error_at(
                self.pos,
                &format!("')' to close the '(' at position {open}"),
                found,
            ));
        }
        self.pos += 1;
        Ok(inner)
    }

    fn number(&mut self) -> Result<TransferFunction> {
        let start = self.pos;
        let digits = |p: &mut Parser| {
            let s = p.pos;
            while p.peek().is_some_and(|c| c.is_ascii_digit()) {
                p.pos += 1;
            }
            p.pos - s
        };
        let int = digits(self);
        let mut frac = 0;
        if self.peek() == Some('.') {
            self.pos += 1;
            frac = digits(self);
        }
        if int + frac == 0 {
            return Err(self.error_at(start, "a digit", "'.'".into()));
        }
        if matches!(self.peek(), Some('e' | 'E')) {
            let e_at = self.pos;
            self.pos += 1;
            if matches!(self.peek(), Some('+' | '-')) {
                self.pos += 1;
            }
            if digits(self) == 0 {
                let found = self.found();
                return Err(self.error_at(
                    self.pos,
                    &format!("the digits of the exponent begun at position {e_at}"),
                    found,
                ));
            }
        }
        let text: String = self.chars[start..self.pos].iter().collect();
        let quoted = format!("'{}'", shorten(&text, QUOTE_CHARS));
        let value: f64 = text
            .parse()
            .map_err(|_| self.error_at(start, "a number", quoted.clone()))?;
        if !value.is_finite() {
            return Err(self.error_at(start, "a finite number", quoted));
        }
        if representable(value, "number").is_err() {
            return Err(self.error_at(
                start,
                "0 or a number of magnitude between 1e-300 and 1e300",
                quoted,
            ));
        }
        TransferFunction::constant(value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_expressions() {
        let g = parse("830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))").unwrap();
        assert_eq!(g.num().descending(), vec![830.0, 830.0 * 5.2]);
        assert_eq!(g.den().descending(), vec![1.0, 165.0, 7250.0, 75000.0, 0.0]);
        let r = parse("1e6*s/(s^2+1.4e4*s+1.8e9)").unwrap();
        assert_eq!(r.num().descending(), vec![1e6, 0.0]);
        assert_eq!(r.den().descending(), vec![1.0, 1.4e4, 1.8e9]);
    }

    #[test]
    fn juxtaposition_unary_and_powers() {
        assert_eq!(parse("2s").unwrap(), parse("2*s").unwrap());
        assert_eq!(parse("830(s+5.2)").unwrap(), parse("830*(s+5.2)").unwrap());
        assert_eq!(
            parse("-s^2").unwrap().num().descending(),
            vec![-1.0, 0.0, 0.0]
        );
        assert_eq!(parse("(s+1)^-1").unwrap(), parse("1/(s+1)").unwrap());
        assert_eq!(parse("s^(2)").unwrap(), parse("s*s").unwrap());
        assert_eq!(parse(".5").unwrap(), parse("0.5").unwrap());
    }

    fn err(input: &str) -> (usize, String) {
        match parse(input) {
            Err(Error::Parse {
                position, expected, ..
            }) => (position, expected),
            other => panic!("{input}: expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn errors_name_position_and_expectation() {
        assert_eq!(err("").0, 0);
        assert_eq!(err("(s+1").0, 4);
        assert!(err("(s+1").1.contains("')'"));
        assert_eq!(err("s+*2").0, 2);
        assert_eq!(err("1/(s-s)").0, 1);
        assert!(err("s^1.5").1.contains("integer"));
        assert_eq!(err("1e").0, 2);
        assert_eq!(err("x+1").0, 0);
        assert_eq!(err("sin(s)").0, 1);
        assert_eq!(err("s^1000").0, 2);
        assert_eq!(err("()").0, 1);
        assert_eq!(err("1e999").0, 0);
        assert!(err("((s+1)^64)^64").1.contains("degree"));
        assert!(
            err("(s+1)^40*(s+2)^40*(s+3)^40*(s+4)^40*(s+5)^41")
                .1
                .contains("degree")
        );
    }

    /// Issue 16: 7,000 nested parentheses and 100,000 unary minus signs aborted the process
    /// (stack overflow). Now: a clear error past the documented depth, and sign runs folded.
    #[test]
    fn hostile_nesting_and_signs_are_bounded() {
        // The reproducer itself is longer than the length cap: a clean error.
        let deep = format!("{}s{}", "(".repeat(7000), ")".repeat(7000));
        assert!(err(&deep).1.contains("at most 10000 characters"));
        let deep = format!("{}s{}", "(".repeat(3000), ")".repeat(3000));
        let (pos, expected) = err(&deep);
        assert_eq!(pos, MAX_NESTING);
        assert!(expected.contains("nested at most 100"), "{expected}");
        let ok = format!("{}s{}", "(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING));
        assert_eq!(parse(&ok).unwrap(), TransferFunction::s());
        // 100,000 minus signs: an even count is +s (independent check: parity).
        let minus = format!("{}s", "-".repeat(100_000));
        assert!(err(&minus).1.contains("at most 10000 characters"));
        let minus = format!("{}s", "-".repeat(9_998));
        assert_eq!(parse(&minus).unwrap(), TransferFunction::s());
        let minus = format!("{}s", "- ".repeat(4_999));
        assert_eq!(parse(&minus).unwrap(), -&TransferFunction::s());
    }

    #[test]
    fn long_input_is_refused_and_quoted_short() {
        let long = "1".repeat(100_000);
        let e = parse(&long).unwrap_err().to_string();
        assert!(e.len() < 300, "{} chars: {e}", e.len());
        assert!(e.contains("100000 bytes"), "{e}");
        let e = parse(&format!("{}e999", "9".repeat(5000)))
            .unwrap_err()
            .to_string();
        assert!(e.len() < 300, "{e}");
    }

    #[test]
    fn subnormal_and_huge_numbers_are_refused_with_the_range() {
        let e = parse("1e-320/(s+1)").unwrap_err().to_string();
        assert!(e.contains("1e-300") && e.contains("1e300"), "{e}");
        assert!(parse("1e301*s").is_err());
        assert!(parse("1e-300/(s+1)").is_ok());
    }

    #[test]
    fn json_coefficients_share_the_degree_cap_and_size_cap() {
        let ok = br#"{"num": [830, 4316], "den": [1, 165, 7250, 75000, 0]}"#;
        assert_eq!(
            from_json(&ok[..]).unwrap(),
            parse("830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))").unwrap()
        );
        // Degree 3,000 once ran for minutes; now refused like the expression path's degree 201.
        let den: Vec<String> = (0..3001).map(|_| "1".to_string()).collect();
        let big = format!(r#"{{"num": [1], "den": [{}]}}"#, den.join(","));
        let e = from_json(big.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("at most 200"), "{e}");
        let den: Vec<String> = (0..202).map(|_| "1".to_string()).collect();
        let e =
            TransferFunction::from_descending(&[1.0], &den.iter().map(|_| 1.0).collect::<Vec<_>>())
                .unwrap_err();
        assert_eq!(
            e,
            Error::DegreeTooHigh {
                degree: 201,
                max: MAX_DEGREE
            }
        );
        // An endless reader (like /dev/zero) is cut at the cap.
        let e = from_json(std::io::repeat(b' ')).unwrap_err();
        assert_eq!(
            e,
            Error::InputTooLarge {
                what: "the coefficient file",
                limit: MAX_JSON_BYTES
            }
        );
        assert!(from_json(&br#"{"num": [1e-320], "den": [1, 1]}"#[..]).is_err());
        assert!(from_json(&b"[1, 2]"[..]).is_err());
    }

    proptest::proptest! {
        /// Any string: parse returns (never panics, never overflows the stack).
        #[test]
        fn any_string_returns(s in "[-+()s0-9.e^*/ ]{0,400}") {
            let _ = parse(&s);
        }
    }
}
