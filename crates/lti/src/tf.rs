//! Continuous-time SISO transfer functions `num(s)/den(s)`.
//!
//! The denominator is kept monic, so two equal systems have equal coefficients and printing is
//! canonical. Arithmetic is exact polynomial arithmetic with no automatic cancellation (as in
//! python-control); call [`TransferFunction::minreal`] to cancel pole/zero pairs.

use crate::C64;
use crate::error::{Error, Result, representable};
use crate::poly::Poly;
use core::fmt;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A rational transfer function in `s` with real coefficients.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TransferFunction {
    num: Poly,
    den: Poly,
}

/// The sign of a feedback connection, as python-control's `feedback(sys1, sys2, sign=-1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// Negative feedback: `G / (1 + G H)`.
    Negative,
    /// Positive feedback: `G / (1 - G H)`.
    Positive,
}

/// Largest polynomial degree of a numerator or denominator, whatever the route (expression,
/// coefficient file, arithmetic through [`TransferFunction::new`]): far above any model of this
/// field (the thesis's loops are of order 6), low enough that root finding and realisation stay
/// within milliseconds.
pub const MAX_DEGREE: usize = 200;

impl TransferFunction {
    /// `num/den`. Errors if the denominator is zero, a coefficient is not finite or is outside
    /// the magnitudes [`crate::error::representable`] accepts (before and after making the
    /// denominator monic), or a degree exceeds [`MAX_DEGREE`]. Improper systems are allowed here
    /// (they are useful intermediate results); time responses check.
    pub fn new(num: Poly, den: Poly) -> Result<Self> {
        for (p, name) in [
            (&num, "numerator coefficient"),
            (&den, "denominator coefficient"),
        ] {
            if p.degree() > MAX_DEGREE {
                return Err(Error::DegreeTooHigh {
                    degree: p.degree(),
                    max: MAX_DEGREE,
                });
            }
            for &c in p.coeffs() {
                representable(c, name)?;
            }
        }
        if den.is_zero() {
            return Err(Error::ZeroDenominator);
        }
        let lead = den.leading();
        // Divide (rather than multiply by 1/lead) so the leading coefficient is exactly 1.
        let (num, den) = if lead == 1.0 {
            (num, den)
        } else {
            let div = |p: &Poly| Poly::new(p.coeffs().iter().map(|c| c / lead).collect());
            (div(&num), div(&den))
        };
        for &c in num.coeffs().iter().chain(den.coeffs()) {
            representable(
                c,
                "coefficient divided by the leading denominator coefficient",
            )?;
        }
        Ok(Self { num, den })
    }

    /// From descending coefficient lists, as `control.tf([1, 5, 5], [1, 1.65, 5, 6.5, 2])`.
    pub fn from_descending(num: &[f64], den: &[f64]) -> Result<Self> {
        Self::new(Poly::from_descending(num), Poly::from_descending(den))
    }

    /// A static gain.
    pub fn constant(k: f64) -> Result<Self> {
        Self::new(Poly::constant(k), Poly::constant(1.0))
    }

    /// The differentiator `s`.
    pub fn s() -> Self {
        Self {
            num: Poly::s(),
            den: Poly::constant(1.0),
        }
    }

    /// `k · Π(s − zᵢ) / Π(s − pⱼ)`; complex zeros and poles must be listed in conjugate pairs.
    pub fn from_zpk(zeros: &[C64], poles: &[C64], k: f64) -> Result<Self> {
        Self::new(Poly::from_roots(zeros).scale(k), Poly::from_roots(poles))
    }

    /// Numerator polynomial.
    pub fn num(&self) -> &Poly {
        &self.num
    }

    /// Denominator polynomial (monic).
    pub fn den(&self) -> &Poly {
        &self.den
    }

    /// Order: the degree of the denominator.
    pub fn order(&self) -> usize {
        self.den.degree()
    }

    /// `deg den − deg num` (negative for an improper system); the zero system counts as
    /// strictly proper with relative degree `deg den + 1`.
    pub fn relative_degree(&self) -> isize {
        if self.num.is_zero() {
            return self.den.degree() as isize + 1;
        }
        self.den.degree() as isize - self.num.degree() as isize
    }

    /// Whether `deg num ≤ deg den`.
    pub fn is_proper(&self) -> bool {
        self.relative_degree() >= 0
    }

    /// Errors with [`Error::NotProper`] unless the system is proper.
    pub fn ensure_proper(&self) -> Result<()> {
        if self.is_proper() {
            Ok(())
        } else {
            Err(Error::NotProper {
                num_degree: self.num.degree(),
                den_degree: self.den.degree(),
            })
        }
    }

    /// Poles: roots of the denominator.
    pub fn poles(&self) -> Result<Vec<C64>> {
        self.den.roots()
    }

    /// Zeros: roots of the numerator (none for a constant or zero numerator).
    pub fn zeros(&self) -> Result<Vec<C64>> {
        if self.num.degree() == 0 {
            return Ok(Vec::new());
        }
        self.num.roots()
    }

    /// Value at a complex frequency.
    pub fn eval(&self, s: C64) -> C64 {
        self.num.eval_complex(s) / self.den.eval_complex(s)
    }

    /// Frequency response at `ω` rad/s: `G(jω)`.
    pub fn freq_response(&self, omega: f64) -> C64 {
        self.eval(C64::new(0.0, omega))
    }

    /// DC gain `lim_{s→0} G(s)`. Powers of `s` common to numerator and denominator are cancelled
    /// exactly first, so `s/(s(s+1))` has gain 1 (python-control returns NaN there, its issue
    /// #640). A pole at the origin that does not cancel gives ±∞.
    pub fn dc_gain(&self) -> f64 {
        if self.num.is_zero() {
            return 0.0;
        }
        let k = self
            .num
            .zero_root_multiplicity()
            .min(self.den.zero_root_multiplicity());
        let n0 = self.num.shift_down(k).coeff(0);
        let d0 = self.den.shift_down(k).coeff(0);
        if d0 == 0.0 {
            if n0 == 0.0 {
                0.0
            } else {
                n0.signum() * f64::INFINITY
            }
        } else {
            n0 / d0
        }
    }

    /// Multiplies by a constant.
    pub fn scale(&self, k: f64) -> Result<Self> {
        Self::new(self.num.scale(k), self.den.clone())
    }

    /// Series connection `self · other`.
    pub fn series(&self, other: &Self) -> Self {
        self * other
    }

    /// Parallel connection `self + other`.
    pub fn parallel(&self, other: &Self) -> Self {
        self + other
    }

    /// The closed loop of `self` in the forward path and `other` in the feedback path:
    /// `G/(1 + G H)` for [`Sign::Negative`], `G/(1 − G H)` for [`Sign::Positive`]; computed as
    /// `n_G d_H / (d_G d_H ± n_G n_H)`, without cancellation.
    pub fn feedback(&self, other: &Self, sign: Sign) -> Result<Self> {
        let ng_dh = &self.num * &other.den;
        let dg_dh = &self.den * &other.den;
        let ng_nh = &self.num * &other.num;
        let den = match sign {
            Sign::Negative => &dg_dh + &ng_nh,
            Sign::Positive => &dg_dh - &ng_nh,
        };
        Self::new(ng_dh, den)
    }

    /// `1/self`; errors if the numerator is zero.
    pub fn inv(&self) -> Result<Self> {
        Self::new(self.den.clone(), self.num.clone())
    }

    /// `self^n` for any integer `n` (negative powers invert).
    pub fn powi(&self, n: i32) -> Result<Self> {
        let base = if n < 0 { self.inv()? } else { self.clone() };
        let mut acc = Self::constant(1.0)?;
        for _ in 0..n.unsigned_abs() {
            acc = &acc * &base;
        }
        Ok(acc)
    }

    /// Cancels pole/zero pairs closer than `tol` (relative to `max(1, |pole|)`), as MATLAB's and
    /// python-control's `minreal`. Conjugate pairs cancel together. When nothing cancels the
    /// system is returned unchanged (rebuilding from roots would only add rounding).
    pub fn minreal(&self, tol: f64) -> Result<Self> {
        if self.num.is_zero() || self.num.degree() == 0 {
            return Ok(self.clone());
        }
        let mut zeros = self.zeros()?;
        let mut poles = self.poles()?;
        let mut cancelled = false;
        let mut i = 0;
        while i < zeros.len() {
            let z = zeros[i];
            let hit = poles
                .iter()
                .enumerate()
                .map(|(j, p)| (j, (z - p).norm() / p.norm().max(1.0)))
                .filter(|&(_, d)| d <= tol)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((j, _)) = hit {
                zeros.remove(i);
                poles.remove(j);
                cancelled = true;
            } else {
                i += 1;
            }
        }
        if !cancelled {
            return Ok(self.clone());
        }
        // Keep conjugate symmetry: a zero cancelled against one member of a pair must take the
        // other with it; the pairing above is by distance, so conjugates go together unless two
        // pairs are within `tol`, in which case `from_roots` discards the tiny imaginary residue.
        let gain = self.num.leading() / self.den.leading();
        Self::new(
            Poly::from_roots(&zeros).scale(gain),
            Poly::from_roots(&poles),
        )
    }
}

impl fmt::Display for TransferFunction {
    /// Prints an expression that [`crate::parse`] reads back to the same coefficients, e.g.
    /// `(830*s + 4316)/(s^4 + 165*s^3 + 7250*s^2 + 75000*s)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let num = poly_expr(&self.num);
        if self.den.degree() == 0 && self.den.coeff(0) == 1.0 {
            return write!(f, "{num}");
        }
        write!(f, "({num})/({})", poly_expr(&self.den))
    }
}

/// A number printed so that parsing it gives the same `f64` back.
pub(crate) fn fmt_number(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-4..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A polynomial as an expression in `s`, highest power first.
pub fn poly_expr(p: &Poly) -> String {
    if p.is_zero() {
        return "0".into();
    }
    let mut out = String::new();
    for i in (0..=p.degree()).rev() {
        let c = p.coeff(i);
        if c == 0.0 {
            continue;
        }
        let neg = c.is_sign_negative();
        let a = c.abs();
        if out.is_empty() {
            if neg {
                out.push('-');
            }
        } else {
            out.push_str(if neg { " - " } else { " + " });
        }
        let power = match i {
            0 => String::new(),
            1 => "s".into(),
            _ => format!("s^{i}"),
        };
        if i == 0 {
            out.push_str(&fmt_number(a));
        } else if a == 1.0 {
            out.push_str(&power);
        } else {
            out.push_str(&fmt_number(a));
            out.push('*');
            out.push_str(&power);
        }
    }
    out
}

impl Add for &TransferFunction {
    type Output = TransferFunction;
    fn add(self, rhs: &TransferFunction) -> TransferFunction {
        if self.den == rhs.den {
            return TransferFunction {
                num: &self.num + &rhs.num,
                den: self.den.clone(),
            };
        }
        TransferFunction {
            num: &(&self.num * &rhs.den) + &(&rhs.num * &self.den),
            den: &self.den * &rhs.den,
        }
    }
}

impl Sub for &TransferFunction {
    type Output = TransferFunction;
    fn sub(self, rhs: &TransferFunction) -> TransferFunction {
        self + &(-rhs)
    }
}

impl Mul for &TransferFunction {
    type Output = TransferFunction;
    fn mul(self, rhs: &TransferFunction) -> TransferFunction {
        // Both denominators are monic, so is the product: no renormalisation needed.
        TransferFunction {
            num: &self.num * &rhs.num,
            den: &self.den * &rhs.den,
        }
    }
}

impl Div for &TransferFunction {
    type Output = Result<TransferFunction>;
    fn div(self, rhs: &TransferFunction) -> Result<TransferFunction> {
        TransferFunction::new(&self.num * &rhs.den, &self.den * &rhs.num)
    }
}

impl Neg for &TransferFunction {
    type Output = TransferFunction;
    fn neg(self) -> TransferFunction {
        TransferFunction {
            num: -&self.num,
            den: self.den.clone(),
        }
    }
}

impl Mul<f64> for &TransferFunction {
    type Output = TransferFunction;
    fn mul(self, k: f64) -> TransferFunction {
        TransferFunction {
            num: self.num.scale(k),
            den: self.den.clone(),
        }
    }
}

macro_rules! forward_owned {
    ($tr:ident, $m:ident, $out:ty) => {
        impl $tr for TransferFunction {
            type Output = $out;
            fn $m(self, rhs: TransferFunction) -> $out {
                (&self).$m(&rhs)
            }
        }
    };
}
forward_owned!(Add, add, TransferFunction);
forward_owned!(Sub, sub, TransferFunction);
forward_owned!(Mul, mul, TransferFunction);
forward_owned!(Div, div, Result<TransferFunction>);

#[cfg(test)]
mod tests {
    use super::*;

    fn g() -> TransferFunction {
        // eq. (3): 830 (s + 5.2) / (s (s + 100)(s + 50)(s + 15))
        TransferFunction::from_descending(&[830.0, 4316.0], &[1.0, 165.0, 7250.0, 75000.0, 0.0])
            .unwrap()
    }

    #[test]
    fn dc_gain_with_cancelling_integrator() {
        // s / (s (s + 1)) -> 1, python-control issue #640
        let t = TransferFunction::from_descending(&[1.0, 0.0], &[1.0, 1.0, 0.0]).unwrap();
        assert_eq!(t.dc_gain(), 1.0);
        assert_eq!(g().dc_gain(), f64::INFINITY);
        let c = TransferFunction::from_descending(&[2.0], &[1.0, 4.0]).unwrap();
        assert_eq!(c.dc_gain(), 0.5);
    }

    #[test]
    fn unity_feedback_of_plant() {
        // G/(1+G) for the thesis plant: den + num
        let one = TransferFunction::constant(1.0).unwrap();
        let t = g()
            .scale(300.0)
            .unwrap()
            .feedback(&one, Sign::Negative)
            .unwrap();
        assert_eq!(
            t.den().descending(),
            vec![1.0, 165.0, 7250.0, 75000.0 + 300.0 * 830.0, 300.0 * 4316.0]
        );
        assert_eq!(t.dc_gain(), 1.0);
    }

    #[test]
    fn minreal_cancels_pair() {
        // (s+1)(s+2)/((s+1)(s+3)) -> (s+2)/(s+3)
        let t = TransferFunction::from_descending(&[1.0, 3.0, 2.0], &[1.0, 4.0, 3.0]).unwrap();
        let m = t.minreal(1e-8).unwrap();
        assert_eq!(m.order(), 1);
        assert!((m.num().coeff(0) - 2.0).abs() < 1e-12);
        assert!((m.den().coeff(0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn display() {
        assert_eq!(
            g().to_string(),
            "(830*s + 4316)/(s^4 + 165*s^3 + 7250*s^2 + 75000*s)"
        );
        let r = TransferFunction::from_descending(&[1e6, 0.0], &[1.0, 1.4e4, 1.8e9]).unwrap();
        assert_eq!(r.to_string(), "(1000000*s)/(s^2 + 14000*s + 1800000000)");
        let n = TransferFunction::from_descending(&[-1.0, 0.5], &[2.0, 1e-7]).unwrap();
        assert_eq!(n.to_string(), "(-0.5*s + 0.25)/(s + 5e-8)");
    }

    #[test]
    fn normalisation_and_errors() {
        assert_eq!(
            TransferFunction::new(Poly::constant(1.0), Poly::zero()),
            Err(Error::ZeroDenominator)
        );
        assert!(TransferFunction::from_descending(&[f64::NAN], &[1.0]).is_err());
        let s = TransferFunction::s();
        assert!(!s.is_proper());
        assert!(matches!(
            s.ensure_proper(),
            Err(Error::NotProper {
                num_degree: 1,
                den_degree: 0
            })
        ));
    }
}
