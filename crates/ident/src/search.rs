//! Small numerical helpers: a bracketed 1-D minimisation on a log scale and linear least
//! squares. (The nonlinear fits use the `levenberg-marquardt` crate.)

use nalgebra::{DMatrix, DVector};

/// Minimises `f` over `[lo, hi]` (both > 0): `n` log-spaced grid points, then the shared
/// golden-section search ([`piezogrip_lti::search::golden`]) on `ln x` between the neighbours of
/// the best point, to a width of 1e-6 in `ln x` (bounded at 200 iterations). Returns
/// `(x, f(x))`. Non-finite values of `f` count as +∞.
pub(crate) fn minimize_log(
    mut f: impl FnMut(f64) -> f64,
    lo: f64,
    hi: f64,
    n: usize,
) -> (f64, f64) {
    use piezogrip_lti::search::{Scale, Steps, golden, grid};
    let n = n.max(3);
    let xs = grid(lo, hi, n, Scale::Log);
    let mut g = |x: f64| {
        let v = f(x);
        if v.is_finite() { v } else { f64::INFINITY }
    };
    let mut best = (0, f64::INFINITY);
    for (i, &x) in xs.iter().enumerate() {
        let v = g(x);
        if v < best.1 {
            best = (i, v);
        }
    }
    let (a, b) = (
        xs[best.0.saturating_sub(1)],
        xs[(best.0 + 1).min(xs.len() - 1)],
    );
    match golden(a, b, Scale::Log, Steps::to_tolerance(1e-6, 200), |x| {
        Ok::<_, piezogrip_lti::Error>(g(x))
    }) {
        Ok(m) if m.value <= best.1 => (m.x, m.value),
        _ => (xs[best.0], best.1),
    }
}

/// Linear least squares `min ‖A θ − y‖` by SVD (rank-deficient columns get zero weight). `a` is
/// column-major, `m` rows. Returns `(θ, SSR)`, or `None` if the solve fails.
pub(crate) fn linear_lsq(a: &[f64], m: usize, y: &[f64]) -> Option<(Vec<f64>, f64)> {
    let p = a.len() / m.max(1);
    let mat = DMatrix::from_column_slice(m, p, a);
    // Scale columns to unit norm so the rank cut-off is relative.
    let norms: Vec<f64> = (0..p).map(|j| mat.column(j).norm()).collect();
    let mut scaled = mat.clone();
    for (j, &nj) in norms.iter().enumerate() {
        if nj > 0.0 {
            scaled.column_mut(j).scale_mut(1.0 / nj);
        }
    }
    let rhs = DVector::from_column_slice(y);
    let svd = scaled.svd(true, true);
    let theta = svd.solve(&rhs, 1e-12).ok()?;
    let theta: Vec<f64> = theta
        .iter()
        .zip(&norms)
        .map(|(t, &nj)| if nj > 0.0 { t / nj } else { 0.0 })
        .collect();
    let fitted = &mat * DVector::from_column_slice(&theta);
    let ssr = (fitted - rhs).norm_squared();
    ssr.is_finite().then_some((theta, ssr))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn golden_finds_log_minimum() {
        let (x, _) = minimize_log(|x: f64| (x.ln() - 3f64.ln()).powi(2), 1e-3, 1e3, 20);
        assert!((x - 3.0).abs() < 1e-5);
    }

    #[test]
    fn lsq_line() {
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 + 0.5 * t).collect();
        let mut a = vec![1.0; 10];
        a.extend(&t);
        let (th, ssr) = linear_lsq(&a, 10, &y).unwrap();
        assert!((th[0] - 2.0).abs() < 1e-12 && (th[1] - 0.5).abs() < 1e-12 && ssr < 1e-20);
    }
}
