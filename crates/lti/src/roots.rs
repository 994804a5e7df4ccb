//! Polynomial roots.
//!
//! The method is the one MATLAB's `roots` and numpy's `roots` use — the eigenvalues of the
//! companion matrix — with three additions that matter for this project's polynomials, whose
//! coefficients span fifteen decades (the PVDF sensor's `1.8e9` next to the gripper's unit
//! leading terms):
//! 1. exact roots at `s = 0` are split off first (the plant is type 1, eq. (1));
//! 2. the variable is scaled, `s = σ·z` with σ the geometric mean of the root magnitudes, and the
//!    companion matrix is balanced (Parlett–Reinsch, radix 2) before the Schur decomposition;
//! 3. every eigenvalue is polished by Newton steps on the original polynomial, a step being kept
//!    only when it reduces `|p(z)|`, and conjugate pairs are made exactly conjugate.

use crate::C64;
use crate::error::{Error, Result};
use crate::poly::Poly;
use nalgebra::DMatrix;

/// Iteration limit for the Schur decomposition (per eigenvalue, nalgebra counts in total).
const SCHUR_MAX_ITER: usize = 10_000;

/// All roots of `p` (with multiplicity), sorted by ascending real part, then by descending
/// imaginary part. Errors on a zero or non-finite polynomial.
pub fn roots(p: &Poly) -> Result<Vec<C64>> {
    if !p.is_finite() {
        return Err(Error::NonFinite("polynomial coefficient"));
    }
    if p.is_zero() {
        return Err(Error::OutOfRange {
            name: "polynomial",
            value: 0.0,
            expected: "a non-zero polynomial",
        });
    }
    let m = p.zero_root_multiplicity();
    let q = p.shift_down(m);
    let mut out: Vec<C64> = vec![C64::new(0.0, 0.0); m];
    out.extend(nonzero_roots(&q)?);
    sort_roots(&mut out);
    Ok(out)
}

fn nonzero_roots(q: &Poly) -> Result<Vec<C64>> {
    let n = q.degree();
    // An even polynomial (the crossover polynomials in ω are) has roots in ± pairs of equal
    // modulus, on which the shifted QR iteration can stall: solve for x = s² instead.
    if n >= 4 && n.is_multiple_of(2) && q.coeffs().iter().skip(1).step_by(2).all(|&c| c == 0.0) {
        let half = Poly::new(q.coeffs().iter().step_by(2).copied().collect());
        let mut out = Vec::with_capacity(n);
        for x in nonzero_roots(&half)? {
            let r = if x.im == 0.0 && x.re >= 0.0 {
                C64::new(x.re.sqrt(), 0.0)
            } else if x.im == 0.0 {
                C64::new(0.0, (-x.re).sqrt())
            } else {
                x.sqrt()
            };
            out.push(polish(q, r));
            out.push(polish(q, -r));
        }
        make_conjugate_pairs(q, &mut out);
        return Ok(out);
    }
    match n {
        0 => return Ok(Vec::new()),
        1 => return Ok(vec![C64::new(-q.coeff(0) / q.coeff(1), 0.0)]),
        2 => return Ok(quadratic(q.coeff(2), q.coeff(1), q.coeff(0))),
        _ => {}
    }
    let lead = q.leading();
    // s = σ z puts the roots near the unit circle.
    let sigma = (q.coeff(0) / lead).abs().powf(1.0 / n as f64);
    let sigma = if sigma.is_finite() && sigma > 0.0 {
        sigma
    } else {
        1.0
    };
    // Monic polynomial in z: a_i = c_i σ^i / (c_n σ^n), computed as c_i/c_n · σ^(i-n).
    let a: Vec<f64> = (0..n)
        .map(|i| q.coeff(i) / lead * sigma.powi(i as i32 - n as i32))
        .collect();
    let mut c = DMatrix::<f64>::zeros(n, n);
    for i in 1..n {
        c[(i, i - 1)] = 1.0;
    }
    for i in 0..n {
        c[(i, n - 1)] = -a[i];
    }
    crate::ss::balance(&mut c)?;
    let mut r: Vec<C64> = match nalgebra::linalg::Schur::try_new(c, f64::EPSILON, SCHUR_MAX_ITER) {
        Some(schur) => schur
            .complex_eigenvalues()
            .iter()
            .map(|z| z * sigma)
            .collect(),
        // The QR iteration can stall on unlucky spectra; Aberth's method, started on a circle,
        // does not need the matrix at all.
        None => aberth(&a)?.into_iter().map(|z| z * sigma).collect(),
    };
    for z in r.iter_mut() {
        *z = polish(q, *z);
    }
    make_conjugate_pairs(q, &mut r);
    Ok(r)
}

/// Aberth–Ehrlich simultaneous iteration for the monic polynomial `z^n + Σ a_i z^i` (roots of
/// modulus near 1 after scaling), from starting points on a circle.
fn aberth(a: &[f64]) -> Result<Vec<C64>> {
    let n = a.len();
    let mut coeffs = a.to_vec();
    coeffs.push(1.0);
    let p = Poly::new(coeffs);
    // Cauchy's bound on the root moduli.
    let radius = 1.0 + a.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    let radius = radius.clamp(0.5, 2.0);
    let mut z: Vec<C64> = (0..n)
        .map(|k| {
            C64::from_polar(
                radius,
                core::f64::consts::TAU * (k as f64 + 0.25) / n as f64,
            )
        })
        .collect();
    const MAX_ITER: usize = 500;
    for _ in 0..MAX_ITER {
        let mut moved = 0.0_f64;
        for i in 0..n {
            let (v, dv) = p.eval_with_derivative(z[i]);
            if v.norm() == 0.0 {
                continue;
            }
            let ratio = v / dv;
            let mut sum = C64::new(0.0, 0.0);
            for (j, zj) in z.iter().enumerate() {
                if j != i {
                    sum += C64::new(1.0, 0.0) / (z[i] - zj);
                }
            }
            let step = ratio / (C64::new(1.0, 0.0) - ratio * sum);
            if step.re.is_finite() && step.im.is_finite() {
                z[i] -= step;
                moved = moved.max(step.norm() / z[i].norm().max(1e-300));
            }
        }
        if moved < 1e-15 {
            return Ok(z);
        }
    }
    Err(Error::DidNotConverge {
        method: "Aberth iteration",
        iterations: MAX_ITER,
    })
}

/// Roots of a x² + b x + c without cancellation.
fn quadratic(a: f64, b: f64, c: f64) -> Vec<C64> {
    let disc = b * b - 4.0 * a * c;
    if disc >= 0.0 {
        let sq = disc.sqrt();
        let t = -0.5 * (b + b.signum() * sq);
        let t = if t == 0.0 { -0.5 * sq } else { t };
        let r1 = t / a;
        let r2 = if t != 0.0 { c / t } else { 0.0 };
        vec![C64::new(r1, 0.0), C64::new(r2, 0.0)]
    } else {
        let re = -b / (2.0 * a);
        let im = (-disc).sqrt() / (2.0 * a).abs();
        vec![C64::new(re, im), C64::new(re, -im)]
    }
}

/// Newton steps on `p` from `z`, each kept only if it reduces `|p|`.
fn polish(p: &Poly, mut z: C64) -> C64 {
    let (mut pz, mut dpz) = p.eval_with_derivative(z);
    for _ in 0..10 {
        if pz.norm() == 0.0 || dpz.norm() == 0.0 {
            break;
        }
        let step = pz / dpz;
        let cand = z - step;
        let (pc, dpc) = p.eval_with_derivative(cand);
        if pc.norm() < pz.norm() {
            z = cand;
            pz = pc;
            dpz = dpc;
            if step.norm() <= 1e-17 * z.norm() {
                break;
            }
        } else {
            break;
        }
    }
    z
}

/// A real polynomial's complex roots come in conjugate pairs; rounding breaks the symmetry
/// slightly. Roots whose imaginary part is negligible become real; the rest are paired with the
/// nearest conjugate and averaged.
fn make_conjugate_pairs(p: &Poly, r: &mut [C64]) {
    for z in r.iter_mut() {
        if z.im.abs() <= 1e-10 * z.norm() {
            let real = polish(p, C64::new(z.re, 0.0));
            *z = C64::new(real.re, 0.0);
        }
    }
    let n = r.len();
    let mut used = vec![false; n];
    for i in 0..n {
        if used[i] || r[i].im <= 0.0 {
            continue;
        }
        let target = r[i].conj();
        let mut best = None;
        let mut best_d = f64::INFINITY;
        for j in 0..n {
            if j != i && !used[j] && r[j].im < 0.0 {
                let d = (r[j] - target).norm();
                if d < best_d {
                    best_d = d;
                    best = Some(j);
                }
            }
        }
        if let Some(j) = best {
            let re = 0.5 * (r[i].re + r[j].re);
            let im = 0.5 * (r[i].im - r[j].im);
            r[i] = C64::new(re, im);
            r[j] = C64::new(re, -im);
            used[i] = true;
            used[j] = true;
        }
    }
}

/// Sorts by ascending real part; within equal real parts, positive imaginary part first.
pub fn sort_roots(r: &mut [C64]) {
    r.sort_by(|a, b| {
        a.re.partial_cmp(&b.re)
            .unwrap_or(core::cmp::Ordering::Equal)
            .then(
                b.im.partial_cmp(&a.im)
                    .unwrap_or(core::cmp::Ordering::Equal),
            )
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: C64, b: C64, rel: f64) -> bool {
        (a - b).norm() <= rel * b.norm().max(1e-300)
    }

    #[test]
    fn thesis_plant_denominator() {
        // s (s + 100)(s + 50)(s + 15), eq. (3)
        let p = Poly::from_descending(&[1.0, 165.0, 7250.0, 75000.0, 0.0]);
        let r = roots(&p).unwrap();
        let want = [-100.0, -50.0, -15.0, 0.0];
        for (z, w) in r.iter().zip(want) {
            assert!(
                z.im == 0.0 && (z.re - w).abs() <= 1e-12 * w.abs().max(1.0),
                "{z} vs {w}"
            );
        }
    }

    #[test]
    fn pvdf_sensor_poles() {
        // s^2 + 1.4e4 s + 1.8e9: -7000 ± j sqrt(1.8e9 - 4.9e7)
        let p = Poly::from_descending(&[1.0, 1.4e4, 1.8e9]);
        let r = roots(&p).unwrap();
        let im = (1.8e9_f64 - 4.9e7).sqrt();
        assert!(close(r[0], C64::new(-7000.0, im), 1e-14));
        assert!(close(r[1], C64::new(-7000.0, -im), 1e-14));
    }

    #[test]
    fn wide_range_product() {
        // Roots spanning 1e-3 .. 1e5 and a conjugate pair: the thesis loop's kind of spread.
        let want = [
            C64::new(-1e5, 0.0),
            C64::new(-7000.0, 41845.0),
            C64::new(-7000.0, -41845.0),
            C64::new(-38.5, 45.7),
            C64::new(-38.5, -45.7),
            C64::new(-4.3, 0.0),
            C64::new(-1e-3, 0.0),
        ];
        let p = Poly::from_roots(&want);
        let r = roots(&p).unwrap();
        for w in want {
            let best = r
                .iter()
                .map(|z| (z - w).norm() / w.norm())
                .fold(f64::INFINITY, f64::min);
            assert!(best < 1e-9, "root {w} recovered to {best}");
        }
    }

    #[test]
    fn even_polynomial_with_wide_coefficients() {
        // The ω-polynomial of the thesis loop's jω crossings (a regression: the Schur iteration
        // stalled on it): only even powers, coefficients from 830 to 1e27.
        let p = Poly::new(vec![
            -1.048788e27,
            0.0,
            -1.71893652981252e25,
            0.0,
            2.6892180594451163e21,
            0.0,
            -2825325305360.0,
            0.0,
            830.0,
        ]);
        let r = roots(&p).unwrap();
        assert_eq!(r.len(), 8);
        for z in &r {
            let v = p.eval_complex(*z).norm();
            let scale: f64 = p
                .coeffs()
                .iter()
                .enumerate()
                .map(|(i, c)| c.abs() * z.norm().powi(i as i32))
                .sum();
            assert!(v <= 1e-12 * scale, "|p({z})| = {v} vs {scale}");
        }
    }

    #[test]
    fn aberth_agrees_with_companion() {
        // (z − 0.5)(z + 0.8)(z² + 0.2 z + 0.9), monic: a = ascending without the leading 1.
        let want = [
            C64::new(0.5, 0.0),
            C64::new(-0.8, 0.0),
            C64::new(-0.1, (0.9_f64 - 0.01).sqrt()),
            C64::new(-0.1, -(0.9_f64 - 0.01).sqrt()),
        ];
        let p = Poly::from_roots(&want);
        let a: Vec<f64> = p.coeffs()[..4].to_vec();
        let z = aberth(&a).unwrap();
        for w in want {
            assert!(
                z.iter().any(|x| (x - w).norm() < 1e-12),
                "{w} not found in {z:?}"
            );
        }
    }

    #[test]
    fn errors() {
        assert!(roots(&Poly::zero()).is_err());
        assert!(roots(&Poly::new(vec![1.0, f64::NAN])).is_err());
        assert!(roots(&Poly::constant(3.0)).unwrap().is_empty());
    }
}
