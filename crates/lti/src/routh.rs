//! The Routh–Hurwitz stability criterion, and the critical gain it implies.
//!
//! The table is built the textbook way (Ogata, *Modern Control Engineering*, §5-6): the first two
//! rows hold alternate coefficients from the highest power down; each further entry is
//! `(r₁[0]·r₀[j+1] − r₀[0]·r₁[j+1]) / r₁[0]`. The two special cases are handled as Ogata does: a
//! zero first element in an otherwise non-zero row is replaced by a small ε of the row's sign
//! scale; a row of zeros is replaced by the derivative of the auxiliary polynomial formed from
//! the row above, whose roots (symmetric about the origin) are roots of the polynomial — on the
//! imaginary axis at a critical gain.
//!
//! The critical gain of `A(s) + K·B(s)` is found from the table alone: the set of gains for which
//! the first column has no sign change is bracketed on a logarithmic scan and its ends bisected.
//! It is deliberately independent of the root finder, so that tests can check one against the
//! other (the root locus's imaginary-axis crossing).

use crate::error::{Error, Result};
use crate::poly::Poly;

/// What happened while building a Routh table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum RouthEvent {
    /// The first element of the row for `s^power` was zero and was replaced by ε.
    EpsilonSubstituted {
        /// Power of s labelling the row.
        power: usize,
    },
    /// The row for `s^power` vanished; it was replaced by the derivative of the auxiliary
    /// polynomial from the row above (given here, ascending coefficients in s).
    ZeroRow {
        /// Power of s labelling the row.
        power: usize,
        /// The auxiliary polynomial.
        auxiliary: Vec<f64>,
    },
}

/// A Routh array.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RouthTable {
    /// `rows[i]` is labelled `s^(n−i)`.
    pub rows: Vec<Vec<f64>>,
    /// Special cases met.
    pub events: Vec<RouthEvent>,
    /// Sign changes down the first column: the number of roots in the open right half-plane
    /// (exact when no special case occurred).
    pub sign_changes: usize,
}

impl RouthTable {
    /// The first column.
    pub fn first_column(&self) -> Vec<f64> {
        self.rows.iter().map(|r| r[0]).collect()
    }

    /// Stable (all roots in the open left half-plane): no sign change and no special case.
    pub fn is_stable(&self) -> bool {
        self.sign_changes == 0 && self.events.is_empty()
    }

    /// Label of row `i`: the power of s.
    pub fn power(&self, i: usize) -> usize {
        self.rows.len() - 1 - i
    }
}

/// Builds the Routh table of `p` (degree ≥ 1, finite coefficients). An entry counts as zero
/// (triggering a special case) when it is below 1e-9 of the two products it is the difference
/// of, i.e. zero to within rounding.
pub fn routh(p: &Poly) -> Result<RouthTable> {
    routh_with_tolerance(p, 1e-9)
}

/// As [`routh`], with the relative tolerance below which an entry counts as zero (0: only exact
/// zeros).
pub fn routh_with_tolerance(p: &Poly, rel_tol: f64) -> Result<RouthTable> {
    if !p.is_finite() {
        return Err(Error::NonFinite("polynomial coefficient"));
    }
    if p.is_zero() || p.degree() == 0 {
        return Err(Error::OutOfRange {
            name: "polynomial degree",
            value: p.degree() as f64,
            expected: "≥ 1",
        });
    }
    let n = p.degree();
    let d = p.descending();
    let width = n / 2 + 1;
    let row_from = |start: usize| -> Vec<f64> {
        (0..width)
            .map(|j| d.get(start + 2 * j).copied().unwrap_or(0.0))
            .collect()
    };
    let mut rows = vec![row_from(0), row_from(1)];
    let mut events = Vec::new();
    // ε for the first special case: small against the coefficients, of the sign of the row above.
    let eps = 1e-12 * p.max_abs_coeff().max(f64::MIN_POSITIVE);
    // The s^(n-1) row can itself be zero (e.g. s^2 + 1).
    let zero1: Vec<bool> = rows[1].iter().map(|&v| v == 0.0).collect();
    fix_row(&mut rows, 1, n, &mut events, eps, &zero1);
    for i in 2..=n {
        let (r0, r1) = (&rows[i - 2], &rows[i - 1]);
        let mut zero = Vec::with_capacity(width);
        let row: Vec<f64> = (0..width)
            .map(|j| {
                let a = r0.get(j + 1).copied().unwrap_or(0.0);
                let b = r1.get(j + 1).copied().unwrap_or(0.0);
                let (x, y) = (r1[0] * a, r0[0] * b);
                let v = (x - y) / r1[0];
                zero.push(v == 0.0 || (x - y).abs() <= rel_tol * x.abs().max(y.abs()));
                v
            })
            .collect();
        rows.push(row);
        fix_row(&mut rows, i, n, &mut events, eps, &zero);
    }
    let mut sign_changes = 0;
    for w in rows.windows(2) {
        if w[0][0].signum() != w[1][0].signum() {
            sign_changes += 1;
        }
    }
    Ok(RouthTable {
        rows,
        events,
        sign_changes,
    })
}

/// Applies the two special cases to row `i` (labelled `s^(n−i)`).
fn fix_row(
    rows: &mut [Vec<f64>],
    i: usize,
    n: usize,
    events: &mut Vec<RouthEvent>,
    eps: f64,
    zero: &[bool],
) {
    let power = n - i;
    if zero.iter().all(|&z| z) {
        // Auxiliary polynomial from the row above: Σ r[j] s^(power+1−2j); use its derivative.
        let above = rows[i - 1].clone();
        let top = power + 1;
        let mut aux = vec![0.0; top + 1];
        for (j, &c) in above.iter().enumerate() {
            if 2 * j <= top {
                aux[top - 2 * j] = c;
            }
        }
        let aux_poly = Poly::new(aux.clone());
        let der = aux_poly.derivative().descending();
        let width = rows[i].len();
        rows[i] = (0..width)
            .map(|j| der.get(2 * j).copied().unwrap_or(0.0))
            .collect();
        events.push(RouthEvent::ZeroRow {
            power,
            auxiliary: aux,
        });
        if rows[i][0] == 0.0 {
            rows[i][0] = eps;
        }
    } else if zero[0] {
        rows[i][0] = eps * rows[i - 1][0].signum();
        events.push(RouthEvent::EpsilonSubstituted { power });
    }
}

/// The range of gains `K > 0` for which `A(s) + K·B(s)` is stable, by the Routh criterion.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StabilityRange {
    /// Smallest stabilising gain, when the loop is unstable for small `K`.
    pub lower: Option<f64>,
    /// Critical gain: the largest stabilising gain, when the loop becomes unstable above it.
    pub upper: Option<f64>,
}

fn stable_at(a: &Poly, b: &Poly, k: f64) -> bool {
    let p = a + &b.scale(k);
    if p.degree() < a.degree() {
        return false;
    }
    routh_with_tolerance(&p, 0.0)
        .map(|t| t.is_stable())
        .unwrap_or(false)
}

/// The first interval of positive gains over which `A + K B` is stable, scanning `K` from
/// `k_min` to `k_max` (both > 0) on 40 points per decade and bisecting each end to 1e-13
/// relative. `Ok(None)` if no scanned gain is stable.
pub fn stability_range(
    a: &Poly,
    b: &Poly,
    k_min: f64,
    k_max: f64,
) -> Result<Option<StabilityRange>> {
    crate::error::representable(k_min, "k_min")?;
    crate::error::representable(k_max, "k_max")?;
    if !(k_min > 0.0 && k_max > k_min) {
        return Err(Error::OutOfRange {
            name: "k_min",
            value: k_min,
            expected: "0 < k_min < k_max",
        });
    }
    let decades = (k_max / k_min).log10();
    let steps = (decades * 40.0).ceil().max(1.0) as usize;
    let gain = |i: usize| k_min * 10f64.powf(decades * i as f64 / steps as f64);
    let mut first_stable = None;
    for i in 0..=steps {
        if stable_at(a, b, gain(i)) {
            first_stable = Some(i);
            break;
        }
    }
    let Some(i0) = first_stable else {
        return Ok(None);
    };
    let lower = if i0 > 0 {
        Some(bisect(a, b, gain(i0 - 1), gain(i0), false)?)
    } else {
        None
    };
    let mut upper = None;
    for i in i0 + 1..=steps {
        if !stable_at(a, b, gain(i)) {
            upper = Some(bisect(a, b, gain(i - 1), gain(i), true)?);
            break;
        }
    }
    Ok(Some(StabilityRange { lower, upper }))
}

/// Bisects the stability boundary between `lo` and `hi`; `stable_below` says which side is stable.
fn bisect(a: &Poly, b: &Poly, lo: f64, hi: f64, stable_below: bool) -> Result<f64> {
    use crate::search::{Scale, Steps, bisect};
    let br = bisect(
        lo,
        hi,
        Scale::Linear,
        Steps::to_tolerance(1e-13, 200),
        |k| Ok::<_, Error>(stable_at(a, b, k) == stable_below),
    )?;
    Ok(br.mid(Scale::Linear))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ogata_example() {
        // s^4 + 2 s^3 + 3 s^2 + 4 s + 5: first column 1, 2, 1, −6, 5 — two sign changes.
        let t = routh(&Poly::from_descending(&[1.0, 2.0, 3.0, 4.0, 5.0])).unwrap();
        assert_eq!(t.first_column(), vec![1.0, 2.0, 1.0, -6.0, 5.0]);
        assert_eq!(t.sign_changes, 2);
    }

    #[test]
    fn zero_row_gives_auxiliary_polynomial() {
        // s^3 + s^2 + s + 1 = (s + 1)(s^2 + 1): the s^1 row vanishes, auxiliary s^2 + 1.
        let t = routh(&Poly::from_descending(&[1.0, 1.0, 1.0, 1.0])).unwrap();
        assert!(!t.is_stable());
        match &t.events[0] {
            RouthEvent::ZeroRow { power, auxiliary } => {
                assert_eq!(*power, 1);
                assert_eq!(auxiliary, &vec![1.0, 0.0, 1.0]);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn critical_gain_of_textbook_loop() {
        // s^3 + 3 s^2 + 2 s + K: stable for 0 < K < 6.
        let a = Poly::from_descending(&[1.0, 3.0, 2.0, 0.0]);
        let r = stability_range(&a, &Poly::constant(1.0), 1e-6, 1e6)
            .unwrap()
            .unwrap();
        assert_eq!(r.lower, None); // stable from the first scanned gain on
        assert!((r.upper.unwrap() - 6.0).abs() < 1e-12);
    }
}
