//! Query parameters: decoded by hand and validated one by one, so that every bad value is an
//! [`Error::BadParameter`] naming the field, the value and what was expected.
//!
//! Rules that hold for every endpoint: a parameter the endpoint does not know is rejected (a typo
//! such as `gian=300` is not silently ignored); a parameter given twice is rejected; numbers must
//! parse as `f64`, be finite (`NaN`, `inf` are rejected) and lie in the documented range; an empty
//! value is "empty", not the default. Expressions are limited in length and order so that one
//! request cannot occupy the machine (see [`MAX_EXPRESSION_CHARS`], [`MAX_ORDER`]).

use crate::error::{Error, Result};
use piezogrip_lti::TransferFunction;
use piezogrip_thesis::{ForceLoop, LoopKind};

/// Longest expression accepted for `plant` or `rate_sensor`, in characters.
pub const MAX_EXPRESSION_CHARS: usize = 400;
/// Highest order (denominator degree) accepted for `plant` or `rate_sensor`.
pub const MAX_ORDER: usize = 20;
/// Longest value accepted for any other parameter, in characters.
const MAX_VALUE_CHARS: usize = 64;

/// A closed or half-open interval of accepted numbers, with its description for error bodies.
#[derive(Debug, Clone, Copy)]
pub struct Bounds {
    /// Lower end.
    pub lo: f64,
    /// Whether `lo` itself is accepted.
    pub lo_closed: bool,
    /// Upper end (always accepted).
    pub hi: f64,
    /// Shown as `expected`.
    pub expected: &'static str,
}

impl Bounds {
    fn contains(&self, x: f64) -> bool {
        (if self.lo_closed {
            x >= self.lo
        } else {
            x > self.lo
        }) && x <= self.hi
    }
}

/// K (V/V): positive — the thesis's loops are negative feedback with K > 0, and K = 0 is no loop.
pub const GAIN: Bounds = Bounds {
    lo: 0.0,
    lo_closed: false,
    hi: 1e5,
    expected: "a finite number in (0, 100000] (feedforward gain K, V/V; K = 0 leaves no loop)",
};
/// ℓ (V/V): either sign (§4.1: a negative ℓ reduces the damping).
pub const RATE_GAIN: Bounds = Bounds {
    lo: -1e4,
    lo_closed: true,
    hi: 1e4,
    expected: "a finite number in [-10000, 10000] (rate feedback gain ℓ, V/V)",
};

/// The decoded query string of one request.
#[derive(Debug, Default)]
pub struct Params {
    pairs: Vec<(String, String)>,
    /// The defaults; `None` is the thesis's gripper.
    served: Option<std::sync::Arc<crate::gripper::Served>>,
}

impl Params {
    /// Decodes `raw` and checks every name is in `allowed` and appears once.
    pub fn parse(raw: Option<&str>, allowed: &[&str]) -> Result<Self> {
        let pairs: Vec<(String, String)> = form_urlencoded::parse(raw.unwrap_or("").as_bytes())
            .map(|(k, v)| (k.into_owned(), v.into_owned()))
            .collect();
        for (i, (name, value)) in pairs.iter().enumerate() {
            if !allowed.contains(&name.as_str()) {
                return Err(Error::bad(
                    name.clone(),
                    value.clone(),
                    "unknown parameter",
                    if allowed.is_empty() {
                        "no parameters (this endpoint takes none)".to_string()
                    } else {
                        format!("one of: {}", allowed.join(", "))
                    },
                ));
            }
            if pairs[..i].iter().any(|(n, _)| n == name) {
                return Err(Error::bad(
                    name.clone(),
                    value.clone(),
                    "given more than once",
                    "each parameter at most once",
                ));
            }
        }
        Ok(Self {
            pairs,
            served: None,
        })
    }

    /// The same parameters with `served`'s defaults (K, ℓ, loop, G(s), R(s), sample rate).
    pub fn with_served(mut self, served: std::sync::Arc<crate::gripper::Served>) -> Self {
        self.served = Some(served);
        self
    }

    /// The gripper whose defaults apply: the one served, else the thesis's.
    pub fn served(&self) -> &crate::gripper::Served {
        match self.served.as_deref() {
            Some(s) => s,
            None => crate::gripper::Served::thesis(),
        }
    }

    /// The raw value, if given.
    pub fn raw(&self, name: &str) -> Option<&str> {
        self.pairs
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    fn short_value(&self, name: &str, expected: &str) -> Result<Option<&str>> {
        match self.raw(name) {
            None => Ok(None),
            Some(v) if v.trim().is_empty() => Err(Error::bad(name, v, "empty", expected)),
            Some(v) if v.chars().count() > MAX_VALUE_CHARS => Err(Error::bad(
                name,
                truncate(v),
                format!("longer than {MAX_VALUE_CHARS} characters"),
                expected,
            )),
            Some(v) => Ok(Some(v.trim())),
        }
    }

    /// A number in `bounds`, or `default` when absent (`None`: required).
    pub fn number(&self, name: &str, default: Option<f64>, bounds: &Bounds) -> Result<f64> {
        let Some(v) = self.short_value(name, bounds.expected)? else {
            return default.ok_or_else(|| Error::bad(name, "", "missing", bounds.expected));
        };
        let x: f64 = v
            .parse()
            .map_err(|_| Error::bad(name, v, "not a number", bounds.expected))?;
        if !x.is_finite() {
            return Err(Error::bad(name, v, "not a finite number", bounds.expected));
        }
        if !bounds.contains(x) {
            return Err(Error::bad(name, v, "out of range", bounds.expected));
        }
        // A subnormal such as 1e-320 is inside (0, …] but beyond what the analysis carries
        // (issue 16: it once hung the worker, and every later request behind it).
        if piezogrip_lti::representable(x, "value").is_err() {
            return Err(Error::bad(
                name,
                v,
                "too small to analyse (non-zero magnitudes below 1e-300 are refused)",
                bounds.expected,
            ));
        }
        Ok(x)
    }

    /// An optional number in `bounds`.
    pub fn optional_number(&self, name: &str, bounds: &Bounds) -> Result<Option<f64>> {
        match self.raw(name) {
            None => Ok(None),
            Some(_) => self.number(name, None, bounds).map(Some),
        }
    }

    /// K, checked against [`GAIN`] with a specific word for zero.
    pub fn gain(&self, name: &str, default: Option<f64>) -> Result<f64> {
        self.number(name, default, &GAIN).map_err(|e| match e {
            Error::BadParameter {
                field,
                value,
                expected,
                ..
            } if value.trim().parse::<f64>() == Ok(0.0) => Error::BadParameter {
                field,
                value,
                problem: "K = 0 leaves no loop".into(),
                expected,
            },
            e => e,
        })
    }

    /// A non-negative integer.
    pub fn unsigned(&self, name: &str, default: u64, expected: &'static str) -> Result<u64> {
        match self.short_value(name, expected)? {
            None => Ok(default),
            Some(v) => v
                .parse()
                .map_err(|_| Error::bad(name, v, "not a non-negative integer", expected)),
        }
    }

    /// `true`/`false` (also `1`/`0`, `on`/`off`).
    pub fn boolean(&self, name: &str, default: bool) -> Result<bool> {
        const EXPECTED: &str = "true or false";
        match self.short_value(name, EXPECTED)? {
            None => Ok(default),
            Some("true" | "1" | "on") => Ok(true),
            Some("false" | "0" | "off") => Ok(false),
            Some(v) => Err(Error::bad(name, v, "not a boolean", EXPECTED)),
        }
    }

    /// One of `options` by name.
    pub fn choice<T: Copy>(&self, name: &str, default: T, options: &[(&str, T)]) -> Result<T> {
        let expected = || {
            format!(
                "one of: {}",
                options.iter().map(|o| o.0).collect::<Vec<_>>().join(", ")
            )
        };
        match self.short_value(name, &expected())? {
            None => Ok(default),
            Some(v) => options
                .iter()
                .find(|o| o.0 == v)
                .map(|o| o.1)
                .ok_or_else(|| Error::bad(name, v, "unknown value", expected())),
        }
    }

    /// `loop=fig1|fig23`, default the served gripper's (`fig1` for the thesis's).
    pub fn loop_kind(&self) -> Result<LoopKind> {
        self.choice(
            "loop",
            self.served().law,
            &LoopKind::ALL.map(|l| (l.name(), l)),
        )
    }

    /// `plant` and `rate_sensor`; defaults the served gripper's G(s) and R(s) (for the thesis's,
    /// eq. (3) and eq. (4)).
    pub fn models(&self) -> Result<(TransferFunction, TransferFunction)> {
        let plant = expression("plant", self.raw("plant").unwrap_or(&self.served().plant))?;
        if plant.num().is_zero() {
            return Err(Error::bad(
                "plant",
                self.raw("plant").unwrap_or(""),
                "the plant is identically zero",
                EXPRESSION_EXPECTED,
            ));
        }
        let rate = expression(
            "rate_sensor",
            self.raw("rate_sensor")
                .unwrap_or(&self.served().rate_sensor),
        )?;
        Ok((plant, rate))
    }

    /// The loop the parameters `gain`, `rate_gain`, `loop`, `plant` and `rate_sensor` describe
    /// (defaults: the served gripper's; for the thesis's K = 300, ℓ = 25, Figure 1, eq. (3),
    /// eq. (4): §4.1 Test 1).
    pub fn force_loop(&self) -> Result<ForceLoop> {
        let gain = self.gain("gain", Some(self.served().gain))?;
        let rate_gain = self.number("rate_gain", Some(self.served().rate_gain), &RATE_GAIN)?;
        let kind = self.loop_kind()?;
        let (plant, rate_sensor) = self.models()?;
        Ok(ForceLoop {
            plant,
            rate_sensor,
            kind,
            gain,
            rate_gain,
        })
    }
}

/// K of §4.1 Test 1.
pub const DEFAULT_GAIN: f64 = 300.0;
/// ℓ of §4.1 Test 1.
pub const DEFAULT_RATE_GAIN: f64 = 25.0;

/// The parameters every loop endpoint takes.
pub const LOOP_PARAMS: [&str; 5] = ["gain", "rate_gain", "loop", "plant", "rate_sensor"];

const EXPRESSION_EXPECTED: &str = "a proper transfer function in s of order at most 20 and at most 400 characters, such as 830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))";

fn truncate(v: &str) -> String {
    let mut s: String = v.chars().take(80).collect();
    if v.chars().count() > 80 {
        s.push('…');
    }
    s
}

/// Parses and checks a model expression: length, nesting of powers, syntax, order, properness.
pub fn expression(name: &str, value: &str) -> Result<TransferFunction> {
    let bad = |problem: String| Error::bad(name, truncate(value), problem, EXPRESSION_EXPECTED);
    if value.trim().is_empty() {
        return Err(bad("empty".into()));
    }
    let chars = value.chars().count();
    if chars > MAX_EXPRESSION_CHARS {
        return Err(bad(format!("too long ({chars} characters)")));
    }
    if let Some(at) = nested_power(value) {
        return Err(bad(format!(
            "at position {at}: a power of a group that itself contains a power, such as ((s+1)^2)^3, is not accepted (write (s+1)^6)"
        )));
    }
    let tf = piezogrip_lti::parse(value).map_err(|e| match e {
        piezogrip_lti::Error::Parse {
            position,
            expected,
            found,
        } => bad(format!(
            "does not parse: at position {position}, expected {expected}, found {found}"
        )),
        other => bad(format!("does not parse: {other}")),
    })?;
    if !(tf.num().is_finite() && tf.den().is_finite()) {
        return Err(bad("a coefficient overflows".into()));
    }
    let order = tf.den().degree();
    if order > MAX_ORDER {
        return Err(bad(format!("order {order} is above {MAX_ORDER}")));
    }
    tf.ensure_proper().map_err(|e| bad(format!("{e}")))?;
    Ok(tf)
}

/// The position of the first `^` whose base is a parenthesised group containing a `^`.
///
/// The parser multiplies powers out, so `(((s+1)^64)^64)^64` would be a polynomial of degree
/// 262,144 built by repeated multiplication — minutes of one core from 20 characters. Without
/// nested powers, the degree of anything that fits in [`MAX_EXPRESSION_CHARS`] stays in the
/// thousands, which the parser builds in milliseconds before the order check rejects it.
fn nested_power(expr: &str) -> Option<usize> {
    let mut open: Vec<bool> = Vec::new(); // per open '(': does the group contain a '^'?
    let mut closed_has_power = false;
    let mut previous = None;
    for (i, c) in expr.chars().enumerate() {
        match c {
            '(' => open.push(false),
            ')' => {
                closed_has_power = open.pop().unwrap_or(false);
                if closed_has_power && let Some(top) = open.last_mut() {
                    *top = true;
                }
            }
            '^' => {
                if previous == Some(')') && closed_has_power {
                    return Some(i);
                }
                if let Some(top) = open.last_mut() {
                    *top = true;
                }
            }
            _ => {}
        }
        if !c.is_whitespace() {
            previous = Some(c);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_powers_are_found() {
        assert_eq!(nested_power("((s+1)^2)^3"), Some(9));
        assert_eq!(nested_power("(s^2 + 1) ^ 2"), Some(10));
        assert_eq!(nested_power("(s+1)^2*(s+2)^3/(s^(2))"), None);
        assert_eq!(nested_power(piezogrip_thesis::PLANT_EXPR), None);
        assert_eq!(nested_power(piezogrip_thesis::RATE_SENSOR_EXPR), None);
    }

    #[test]
    fn unknown_and_repeated_names_are_rejected() {
        let e = Params::parse(Some("gian=3"), &["gain"]).unwrap_err();
        assert!(matches!(e, Error::BadParameter { ref field, .. } if field == "gian"));
        let e = Params::parse(Some("gain=3&gain=4"), &["gain"]).unwrap_err();
        assert!(e.to_string().contains("more than once"));
    }
}
