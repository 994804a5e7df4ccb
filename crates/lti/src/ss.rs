//! SISO state-space models, realization of transfer functions, and exact discretization.
//!
//! `x' = A x + B u, y = C x + D u`. A transfer function is realized in controllable canonical
//! form and then balanced by a diagonal similarity transform (powers of two, so exact), because
//! the thesis's loops have characteristic coefficients from 1 to ~1e16 and an unbalanced
//! companion matrix loses most of its digits inside a matrix exponential.
//!
//! Discretization is by the matrix exponential (nalgebra's Padé scaling-and-squaring, Higham
//! 2005): zero-order hold from `expm([[A, B], [0, 0]]·dt)`, first-order hold from the
//! three-block augmented matrix, and Tustin (trapezoidal) in closed form.

use crate::error::{Error, Result, finite};
use crate::tf::TransferFunction;
use nalgebra::{DMatrix, DVector, RowDVector};

/// A continuous-time SISO state-space model.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix (n × n), 1/s.
    pub a: DMatrix<f64>,
    /// Input vector (n).
    pub b: DVector<f64>,
    /// Output row (n).
    pub c: RowDVector<f64>,
    /// Feedthrough.
    pub d: f64,
}

/// A discrete-time SISO state-space model with its sample period.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteStateSpace {
    /// State transition matrix.
    pub a: DMatrix<f64>,
    /// Input vector for `u[k]`.
    pub b: DVector<f64>,
    /// Output row.
    pub c: RowDVector<f64>,
    /// Feedthrough.
    pub d: f64,
    /// Sample period (s).
    pub dt: f64,
}

/// Discretization method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Discretization {
    /// Zero-order hold: exact for inputs constant over each sample period.
    Zoh,
    /// Bilinear (trapezoidal) transform `s = (2/T)(z−1)/(z+1)`.
    Tustin,
}

impl StateSpace {
    /// Builds a model, checking dimensions and finiteness.
    pub fn new(a: DMatrix<f64>, b: DVector<f64>, c: RowDVector<f64>, d: f64) -> Result<Self> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(Error::LengthMismatch {
                what: "A rows and columns",
                left: n,
                right: a.ncols(),
            });
        }
        if b.len() != n {
            return Err(Error::LengthMismatch {
                what: "A and B",
                left: n,
                right: b.len(),
            });
        }
        if c.len() != n {
            return Err(Error::LengthMismatch {
                what: "A and C",
                left: n,
                right: c.len(),
            });
        }
        if a.iter()
            .chain(b.iter())
            .chain(c.iter())
            .any(|v| !v.is_finite())
        {
            return Err(Error::NonFinite("state-space matrix entry"));
        }
        finite(d, "D")?;
        Ok(Self { a, b, c, d })
    }

    /// Controllable canonical realization of a proper transfer function, balanced.
    pub fn from_tf(tf: &TransferFunction) -> Result<Self> {
        tf.ensure_proper()?;
        let den = tf.den(); // monic
        let n = den.degree();
        let d = if tf.num().degree() == n && !tf.num().is_zero() {
            tf.num().coeff(n)
        } else {
            0.0
        };
        // Strictly proper remainder num − d·den, degree < n.
        let rem = tf.num() - &den.scale(d);
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n.saturating_sub(1) {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..n {
            a[(n - 1, j)] = -den.coeff(j);
        }
        let mut b = DVector::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0;
        }
        let c = RowDVector::from_iterator(n, (0..n).map(|j| rem.coeff(j)));
        let mut ss = Self::new(a, b, c, d)?;
        ss.balance()?;
        Ok(ss)
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Balances `A` by a diagonal similarity `T⁻¹ A T` with power-of-two entries, updating `B`
    /// and `C` so the transfer function is unchanged.
    pub fn balance(&mut self) -> Result<()> {
        let t = balance(&mut self.a)?;
        for (i, f) in t.iter().enumerate() {
            // x_i' = x_i / f  =>  b_i / f, c_i * f
            self.b[i] /= f;
            self.c[i] *= f;
        }
        if self.b.iter().chain(self.c.iter()).any(|v| !v.is_finite()) {
            return Err(Error::NonFinite("balanced state-space entry"));
        }
        Ok(())
    }

    /// Exact discretization with sample period `dt` (s).
    pub fn c2d(&self, dt: f64, method: Discretization) -> Result<DiscreteStateSpace> {
        check_dt(dt)?;
        let n = self.order();
        match method {
            Discretization::Zoh => {
                let (phi, gamma) = self.zoh_blocks(dt);
                if phi.iter().chain(gamma.iter()).any(|v| !v.is_finite()) {
                    return Err(Error::NonFinite(
                        "the discretized model (A·dt too large for a matrix exponential)",
                    ));
                }
                Ok(DiscreteStateSpace {
                    a: phi,
                    b: gamma,
                    c: self.c.clone(),
                    d: self.d,
                    dt,
                })
            }
            Discretization::Tustin => {
                let alpha = dt / 2.0;
                let i = DMatrix::<f64>::identity(n, n);
                let m = (&i - &self.a * alpha)
                    .try_inverse()
                    .ok_or(Error::OutOfRange {
                        name: "dt",
                        value: dt,
                        expected: "a period for which I − A·dt/2 is invertible (2/dt is a pole)",
                    })?;
                let a = &m * (&i + &self.a * alpha);
                let b = &m * &self.b * dt;
                let c = &self.c * &m;
                let d = self.d + alpha * (&self.c * &m * &self.b)[(0, 0)];
                Ok(DiscreteStateSpace { a, b, c, d, dt })
            }
        }
    }

    /// `(Φ, Γ) = (e^{A dt}, ∫₀^dt e^{Aτ} dτ B)` from one augmented exponential.
    pub fn zoh_blocks(&self, dt: f64) -> (DMatrix<f64>, DVector<f64>) {
        let n = self.order();
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&self.a * dt));
        m.view_mut((0, n), (n, 1)).copy_from(&(&self.b * dt));
        let e = bounded_exp(&m);
        (
            e.view((0, 0), (n, n)).into_owned(),
            e.view((0, n), (n, 1)).column(0).into_owned(),
        )
    }

    /// First-order-hold blocks `(Φ, Γ₁, Γ₂)`: with the input linear between samples,
    /// `x[k+1] = Φ x[k] + Γ₁ u[k] + Γ₂ (u[k+1] − u[k])`.
    pub fn foh_blocks(&self, dt: f64) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
        let n = self.order();
        let mut m = DMatrix::zeros(n + 2, n + 2);
        m.view_mut((0, 0), (n, n)).copy_from(&(&self.a * dt));
        m.view_mut((0, n), (n, 1)).copy_from(&(&self.b * dt));
        m[(n, n + 1)] = 1.0;
        let e = bounded_exp(&m);
        (
            e.view((0, 0), (n, n)).into_owned(),
            e.view((0, n), (n, 1)).column(0).into_owned(),
            e.view((0, n + 1), (n, 1)).column(0).into_owned(),
        )
    }

    /// The state at time `t` (s) after a unit step applied at 0 from rest, exactly:
    /// `x(t) = ∫₀^t e^{Aτ} dτ B`.
    pub fn step_state(&self, t: f64) -> DVector<f64> {
        if t <= 0.0 {
            return DVector::zeros(self.order());
        }
        self.zoh_blocks(t).1
    }
}

impl DiscreteStateSpace {
    /// Output sequence for the input sequence `u`, from rest.
    pub fn simulate(&self, u: &[f64]) -> Vec<f64> {
        let mut x = DVector::zeros(self.a.nrows());
        let mut y = Vec::with_capacity(u.len());
        let mut next = DVector::zeros(self.a.nrows());
        for &uk in u {
            y.push((&self.c * &x)[(0, 0)] + self.d * uk);
            next.gemv(1.0, &self.a, &x, 0.0);
            next.axpy(uk, &self.b, 1.0);
            core::mem::swap(&mut x, &mut next);
        }
        y
    }
}

/// Parlett–Reinsch balancing by powers of two (exact in floating point): the diagonal similarity
/// `T⁻¹ A T` that makes row and column norms comparable, so eigenvalues and matrix exponentials
/// are computed to the accuracy the entries deserve. Returns the diagonal of `T`.
///
/// Bounded: at most [`BALANCE_SWEEPS`] sweeps, and each scaling factor is found in at most
/// [`BALANCE_FACTOR_STEPS`] doublings (the whole exponent range of `f64`). A matrix with a
/// non-finite entry, or whose row and column sums overflow, is refused with
/// [`Error::NonFinite`] before it is touched (it once made the loop below spin forever, as
/// `inf / 4 = inf`); a factor that would make an entry non-finite is not applied.
pub fn balance(a: &mut DMatrix<f64>) -> Result<Vec<f64>> {
    let n = a.nrows();
    if a.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite("matrix entry to balance"));
    }
    let mut t = vec![1.0; n];
    for _sweep in 0..BALANCE_SWEEPS {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if !(c.is_finite() && r.is_finite()) {
                return Err(Error::NonFinite("row or column sum while balancing"));
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0_f64;
            let mut g = r / 2.0;
            let mut steps = 0;
            while c < g && steps < BALANCE_FACTOR_STEPS && (c * 4.0).is_finite() {
                f *= 2.0;
                c *= 4.0;
                steps += 1;
            }
            g = r * 2.0;
            steps = 0;
            while c > g && steps < BALANCE_FACTOR_STEPS && f / 2.0 > 0.0 {
                f /= 2.0;
                c /= 4.0;
                steps += 1;
            }
            if (c + r) / f < 0.95 * s && (c + r) / f > 0.0 {
                // Apply only if every scaled entry stays finite and non-zero entries stay
                // non-zero (no overflow to ∞, no underflow to 0).
                let safe = (0..n).all(|j| {
                    let row = a[(i, j)] / f;
                    let col = a[(j, i)] * f;
                    row.is_finite()
                        && col.is_finite()
                        && (a[(i, j)] == 0.0 || row != 0.0)
                        && (a[(j, i)] == 0.0 || col != 0.0)
                });
                if !safe {
                    continue;
                }
                converged = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
                t[i] *= f;
            }
        }
        if converged {
            break;
        }
    }
    Ok(t)
}

/// Sweeps of [`balance`] at most (it converges in a handful on this project's matrices).
pub const BALANCE_SWEEPS: usize = 100;

/// Doublings per scaling factor in [`balance`] at most: 2¹¹⁰⁰ spans every `f64` ratio.
pub const BALANCE_FACTOR_STEPS: usize = 1_100;

/// Largest 1-norm of `A·dt` whose exponential is attempted (1e18: the Padé scaling and squaring
/// then needs about 60 squarings). Beyond it, or with a non-finite entry, nalgebra's `exp`
/// computes a scaling exponent of ∞ and squares "forever" (`inf as u64` iterations); the
/// result here is a matrix of NaN instead, which every caller reports as non-finite.
pub const EXPM_MAX_NORM: f64 = 1e18;

/// `e^M`, or NaN everywhere when `M` is non-finite or its 1-norm exceeds [`EXPM_MAX_NORM`].
pub(crate) fn bounded_exp(m: &DMatrix<f64>) -> DMatrix<f64> {
    let norm = m
        .column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0_f64, f64::max);
    if !(norm.is_finite() && norm <= EXPM_MAX_NORM) || m.iter().any(|v| !v.is_finite()) {
        return DMatrix::from_element(m.nrows(), m.ncols(), f64::NAN);
    }
    m.exp()
}

pub(crate) fn check_dt(dt: f64) -> Result<()> {
    if !dt.is_finite() {
        return Err(Error::NonFinite("dt"));
    }
    if dt <= 0.0 {
        return Err(Error::OutOfRange {
            name: "dt",
            value: dt,
            expected: "> 0 s",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_of_first_order_matches_closed_form() {
        // 1/(s + a): Φ = e^{−a T}, Γ = (1 − e^{−a T})/a.
        let a = 3.0;
        let t = 0.1;
        let ss =
            StateSpace::from_tf(&TransferFunction::from_descending(&[1.0], &[1.0, a]).unwrap())
                .unwrap();
        let dss = ss.c2d(t, Discretization::Zoh).unwrap();
        assert!((dss.a[(0, 0)] - (-a * t).exp()).abs() < 1e-15);
        let g = (dss.c * dss.b.clone())[(0, 0)];
        assert!((g - (1.0 - (-a * t).exp()) / a).abs() < 1e-15);
    }

    #[test]
    fn tustin_of_first_order_matches_bilinear_formula() {
        // 1/(s+a) -> T(z+1)/((2+aT)z − (2−aT)); check at z = 2.
        let (a, t) = (3.0, 0.1);
        let ss =
            StateSpace::from_tf(&TransferFunction::from_descending(&[1.0], &[1.0, a]).unwrap())
                .unwrap();
        let d = ss.c2d(t, Discretization::Tustin).unwrap();
        let z = 2.0;
        let h = d.c[0] * d.b[0] / (z - d.a[(0, 0)]) + d.d;
        let want = t * (z + 1.0) / ((2.0 + a * t) * z - (2.0 - a * t));
        assert!((h - want).abs() < 1e-15, "{h} vs {want}");
    }

    #[test]
    fn realization_preserves_transfer_function() {
        // (2 s^2 + 3 s + 1)/(s^3 + 4 s^2 + 5 s + 6) at s = 1 + 2j
        let tf =
            TransferFunction::from_descending(&[2.0, 3.0, 1.0], &[1.0, 4.0, 5.0, 6.0]).unwrap();
        let ss = StateSpace::from_tf(&tf).unwrap();
        let s = crate::C64::new(1.0, 2.0);
        let n = ss.order();
        let m = DMatrix::<crate::C64>::from_fn(n, n, |i, j| {
            let id = if i == j { s } else { crate::C64::new(0.0, 0.0) };
            id - crate::C64::new(ss.a[(i, j)], 0.0)
        });
        let b = DVector::<crate::C64>::from_fn(n, |i, _| crate::C64::new(ss.b[i], 0.0));
        let x = m.lu().solve(&b).unwrap();
        let y: crate::C64 = (0..n).map(|i| x[i] * ss.c[i]).sum::<crate::C64>() + ss.d;
        assert!((y - tf.eval(s)).norm() < 1e-14);
    }

    #[test]
    fn bad_dt() {
        let ss =
            StateSpace::from_tf(&TransferFunction::from_descending(&[1.0], &[1.0, 1.0]).unwrap())
                .unwrap();
        assert!(ss.c2d(0.0, Discretization::Zoh).is_err());
        assert!(ss.c2d(f64::NAN, Discretization::Zoh).is_err());
    }

    /// Issue 16: `step --gain 1e-320` hung in `balance` (`while c > g { c /= 4 }` with c = ∞).
    /// The gain is refused at the boundary, with the allowed range, and `balance` itself is
    /// bounded and refuses non-finite matrices.
    #[test]
    fn subnormal_gain_and_infinite_entries_do_not_hang() {
        let g = TransferFunction::from_descending(
            &[830.0, 4316.0],
            &[1.0, 165.0, 7250.0, 75000.0, 0.0],
        )
        .unwrap();
        let e = g.scale(1e-320).unwrap_err();
        assert!(e.to_string().contains("[1e-300, 1e300]"), "{e}");
        let mut m = DMatrix::from_row_slice(2, 2, &[0.0, f64::INFINITY, 1.0, 0.0]);
        assert_eq!(
            balance(&mut m),
            Err(Error::NonFinite("matrix entry to balance"))
        );
        // Entries 600 decades apart: bounded, and the similarity keeps the product of the
        // off-diagonal pair (the characteristic polynomial λ² − bc) exactly.
        let mut m = DMatrix::from_row_slice(2, 2, &[0.0, 1e-300, 1e300, 0.0]);
        let t = balance(&mut m).unwrap();
        assert_eq!(t.len(), 2);
        assert!((m[(0, 1)] * m[(1, 0)] - 1.0).abs() < 1e-15);
    }

    proptest::proptest! {
        /// Any matrix of any f64 entries (subnormal, huge, infinite, NaN): `balance` returns.
        #[test]
        fn balance_always_ends(v in proptest::collection::vec(proptest::num::f64::ANY, 9)) {
            let mut m = DMatrix::from_row_slice(3, 3, &v);
            let _ = balance(&mut m);
        }

        /// Any coefficient: building, realising and discretising returns, never hangs.
        #[test]
        fn realisation_always_ends(c in proptest::collection::vec(proptest::num::f64::ANY, 4)) {
            if let Ok(tf) = TransferFunction::from_descending(&[c[0]], &[1.0, c[1], c[2], c[3]]) {
                if let Ok(ss) = StateSpace::from_tf(&tf) {
                    let _ = ss.c2d(1e-3, Discretization::Zoh);
                }
                let _ = tf.poles();
            }
        }
    }
}
