//! The workspace's one bisection and one golden-section search, both bounded.
//!
//! Every 1-D search in piezogrip (stability limits, edges of a feasible set, critical gains, the
//! minimum of a fit's profile) is one of these two. Both take an iteration limit
//! ([`Steps::max_iterations`], at most [`MAX_ITERATIONS`]) and check that their bracket is finite,
//! so no input — an infinite gain, a subnormal bracket, a predicate that flips at random — can
//! make them loop forever. On a [`Scale::Log`] bracket both work on `ln x`, so a bracket from 1 to
//! 1e308 is resolved in relative terms, not to within 1e300.

use crate::error::{Error, Result};

/// Hard ceiling on the iterations any search may be asked for (each halves the bracket, so 2,000
/// covers the full exponent range of `f64` on either scale).
pub const MAX_ITERATIONS: usize = 2_000;

/// Whether a bracket is searched on `x` or on `ln x`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Midpoints `(a + b)/2`.
    Linear,
    /// Midpoints `√(a b)`: both ends must be > 0.
    Log,
}

/// When a search stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steps {
    /// Largest number of iterations (bisection halvings or golden-section shrinks).
    pub max_iterations: usize,
    /// Stop when the bracket's width is at most this, relative to the larger end's magnitude
    /// ([`Scale::Linear`]) or in `ln x` ([`Scale::Log`]). `0` asks for exactly
    /// `max_iterations` steps (or until the bracket cannot shrink in floating point), and then
    /// running out of iterations is not an error.
    pub tolerance: f64,
}

impl Steps {
    /// Exactly `n` steps (or fewer when the bracket stops shrinking in floating point).
    pub fn fixed(n: usize) -> Self {
        Self {
            max_iterations: n,
            tolerance: 0.0,
        }
    }

    /// Until the relative width is `tolerance`, erroring after `max_iterations`.
    pub fn to_tolerance(tolerance: f64, max_iterations: usize) -> Self {
        Self {
            max_iterations,
            tolerance,
        }
    }
}

/// The result of [`bisect`]: the final bracket of the boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// The last point at which the predicate held.
    pub inside: f64,
    /// The last point at which it did not.
    pub outside: f64,
    /// Iterations used.
    pub iterations: usize,
}

impl Bracket {
    /// The bracket's midpoint (on its scale).
    pub fn mid(&self, scale: Scale) -> f64 {
        midpoint(self.inside, self.outside, scale)
    }
}

/// The result of [`golden`]: the best point evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Minimum {
    /// Where.
    pub x: f64,
    /// The objective there (+∞ if no evaluation was finite).
    pub value: f64,
    /// Iterations used.
    pub iterations: usize,
}

fn midpoint(a: f64, b: f64, scale: Scale) -> f64 {
    match scale {
        Scale::Linear => a + 0.5 * (b - a),
        Scale::Log => (0.5 * (a.ln() + b.ln())).exp(),
    }
}

fn to_axis(x: f64, scale: Scale) -> f64 {
    match scale {
        Scale::Linear => x,
        Scale::Log => x.ln(),
    }
}

fn from_axis(u: f64, scale: Scale) -> f64 {
    match scale {
        Scale::Linear => u,
        Scale::Log => u.exp(),
    }
}

fn check(a: f64, b: f64, scale: Scale, steps: Steps) -> Result<()> {
    if !a.is_finite() || !b.is_finite() {
        return Err(Error::NonFinite("search bracket end"));
    }
    if scale == Scale::Log && !(a > 0.0 && b > 0.0) {
        return Err(Error::OutOfRange {
            name: "search bracket end",
            value: a.min(b),
            expected: "> 0 on a logarithmic scale",
        });
    }
    if steps.max_iterations > MAX_ITERATIONS {
        return Err(Error::OutOfRange {
            name: "search iterations",
            value: steps.max_iterations as f64,
            expected: "at most 2,000",
        });
    }
    if !(steps.tolerance.is_finite() && steps.tolerance >= 0.0) {
        return Err(Error::OutOfRange {
            name: "search tolerance",
            value: steps.tolerance,
            expected: "a finite number ≥ 0",
        });
    }
    Ok(())
}

fn narrow_enough(a: f64, b: f64, scale: Scale, tol: f64) -> bool {
    match scale {
        Scale::Linear => (b - a).abs() <= tol * a.abs().max(b.abs()),
        Scale::Log => (b.ln() - a.ln()).abs() <= tol,
    }
}

/// Bisects the boundary of a predicate between `inside` (where it holds) and `outside` (where it
/// does not; neither end is evaluated). Stops at the tolerance, when the midpoint is no longer
/// strictly inside the bracket (floating-point resolution reached), or after
/// `max_iterations`; with a non-zero tolerance the last is [`Error::DidNotConverge`]. A predicate
/// error ends the search with that error.
pub fn bisect<E: From<Error>>(
    inside: f64,
    outside: f64,
    scale: Scale,
    steps: Steps,
    mut holds: impl FnMut(f64) -> core::result::Result<bool, E>,
) -> core::result::Result<Bracket, E> {
    check(inside, outside, scale, steps)?;
    let (mut a, mut b) = (inside, outside);
    for i in 0..steps.max_iterations {
        if steps.tolerance > 0.0 && narrow_enough(a, b, scale, steps.tolerance) {
            return Ok(Bracket {
                inside: a,
                outside: b,
                iterations: i,
            });
        }
        let m = midpoint(a, b, scale);
        if !(m.is_finite() && m != a && m != b) {
            return Ok(Bracket {
                inside: a,
                outside: b,
                iterations: i,
            });
        }
        if holds(m)? {
            a = m;
        } else {
            b = m;
        }
    }
    if steps.tolerance > 0.0 && !narrow_enough(a, b, scale, steps.tolerance) {
        return Err(Error::DidNotConverge {
            method: "bisection",
            iterations: steps.max_iterations,
        }
        .into());
    }
    Ok(Bracket {
        inside: a,
        outside: b,
        iterations: steps.max_iterations,
    })
}

/// Golden-section minimisation of `f` over `[a, b]`. Non-finite values count as +∞, so a region
/// where the objective is undefined is avoided rather than poisoning the comparison. Returns the
/// best point evaluated. Stops like [`bisect`]; an error from `f` ends the search with it.
pub fn golden<E: From<Error>>(
    a: f64,
    b: f64,
    scale: Scale,
    steps: Steps,
    mut f: impl FnMut(f64) -> core::result::Result<f64, E>,
) -> core::result::Result<Minimum, E> {
    check(a, b, scale, steps)?;
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut ua, mut ub) = (to_axis(a.min(b), scale), to_axis(a.max(b), scale));
    let mut g = |u: f64| -> core::result::Result<(f64, f64), E> {
        let x = from_axis(u, scale);
        let v = f(x)?;
        Ok((x, if v.is_finite() { v } else { f64::INFINITY }))
    };
    let mut uc = ub - r * (ub - ua);
    let mut ud = ua + r * (ub - ua);
    let mut fc = g(uc)?;
    let mut fd = g(ud)?;
    let mut best = if fd.1 < fc.1 { fd } else { fc };
    let width0 = (ub - ua).abs();
    let mut iterations = 0;
    while iterations < steps.max_iterations {
        let done = match scale {
            Scale::Linear => {
                let (xa, xb) = (from_axis(ua, scale), from_axis(ub, scale));
                steps.tolerance > 0.0 && narrow_enough(xa, xb, scale, steps.tolerance)
            }
            Scale::Log => steps.tolerance > 0.0 && (ub - ua).abs() <= steps.tolerance,
        };
        if done || !(uc > ua && ud < ub && uc <= ud) || (ub - ua) <= f64::EPSILON * width0 * 1e-3 {
            break;
        }
        if fc.1 <= fd.1 {
            ub = ud;
            ud = uc;
            fd = fc;
            uc = ub - r * (ub - ua);
            fc = g(uc)?;
            if fc.1 < best.1 {
                best = fc;
            }
        } else {
            ua = uc;
            uc = ud;
            fc = fd;
            ud = ua + r * (ub - ua);
            fd = g(ud)?;
            if fd.1 < best.1 {
                best = fd;
            }
        }
        iterations += 1;
    }
    let converged = steps.tolerance == 0.0
        || match scale {
            Scale::Linear => narrow_enough(
                from_axis(ua, scale),
                from_axis(ub, scale),
                scale,
                steps.tolerance,
            ),
            Scale::Log => (ub - ua).abs() <= steps.tolerance,
        }
        || iterations < steps.max_iterations;
    if !converged {
        return Err(Error::DidNotConverge {
            method: "golden-section search",
            iterations,
        }
        .into());
    }
    Ok(Minimum {
        x: best.0,
        value: best.1,
        iterations,
    })
}

/// `n` points from `lo` to `hi` inclusive, evenly spaced on `scale` (a single point `lo` when
/// `n ≤ 1` or `lo == hi`). The ends are exact.
pub fn grid(lo: f64, hi: f64, n: usize, scale: Scale) -> Vec<f64> {
    if n <= 1 || lo == hi {
        return vec![lo];
    }
    let (ua, ub) = (to_axis(lo, scale), to_axis(hi, scale));
    (0..n)
        .map(|i| match i {
            0 => lo,
            _ if i + 1 == n => hi,
            _ => from_axis(ua + (ub - ua) * i as f64 / (n - 1) as f64, scale),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ok<T>(v: T) -> Result<T> {
        Ok(v)
    }

    #[test]
    fn bisection_finds_square_root_of_two() {
        let b = bisect(
            1.0,
            2.0,
            Scale::Linear,
            Steps::to_tolerance(1e-14, 200),
            |x| ok(x * x < 2.0),
        )
        .unwrap();
        assert!((b.mid(Scale::Linear) - 2f64.sqrt()).abs() < 4e-14);
        assert!(b.inside * b.inside < 2.0 && b.outside * b.outside >= 2.0);
    }

    #[test]
    fn log_bisection_resolves_a_huge_bracket_relatively() {
        // Boundary at 4380 in [1, 1e308]: on ln x, 60 halvings give 1e-15 relative.
        let b = bisect(
            1.0,
            1e308,
            Scale::Log,
            Steps::to_tolerance(1e-12, 200),
            |x| ok(x < 4380.0),
        )
        .unwrap();
        assert!((b.mid(Scale::Log) / 4380.0 - 1.0).abs() < 1e-11, "{b:?}");
    }

    #[test]
    fn unreachable_tolerance_is_an_error_not_a_hang() {
        let e = bisect(
            0.0,
            1.0,
            Scale::Linear,
            Steps::to_tolerance(1e-30, 10),
            |x| ok(x < 0.3),
        )
        .unwrap_err();
        assert_eq!(
            e,
            Error::DidNotConverge {
                method: "bisection",
                iterations: 10
            }
        );
    }

    #[test]
    fn non_finite_and_bad_brackets_are_refused() {
        assert_eq!(
            bisect(0.0, f64::INFINITY, Scale::Linear, Steps::fixed(10), |_| ok(
                true
            )),
            Err(Error::NonFinite("search bracket end"))
        );
        assert!(golden(0.0, 1.0, Scale::Log, Steps::fixed(10), ok).is_err());
        assert!(golden(1.0, 2.0, Scale::Linear, Steps::fixed(1_000_000), ok).is_err());
    }

    #[test]
    fn golden_finds_parabola_and_log_minimum() {
        let m = golden(
            -3.0,
            5.0,
            Scale::Linear,
            Steps::to_tolerance(1e-9, 200),
            |x| ok((x - 1.25) * (x - 1.25)),
        )
        .unwrap();
        assert!((m.x - 1.25).abs() < 1e-8, "{m:?}");
        let m = golden(
            1e-3,
            1e3,
            Scale::Log,
            Steps::to_tolerance(1e-7, 200),
            |x: f64| ok((x.ln() - 3f64.ln()).powi(2)),
        )
        .unwrap();
        assert!((m.x - 3.0).abs() < 1e-5, "{m:?}");
    }

    #[test]
    fn golden_treats_nan_as_worst() {
        let m = golden(
            0.0,
            10.0,
            Scale::Linear,
            Steps::to_tolerance(1e-9, 200),
            |x| ok(if x < 5.0 { f64::NAN } else { (x - 7.0).abs() }),
        )
        .unwrap();
        assert!((m.x - 7.0).abs() < 1e-7, "{m:?}");
    }

    #[test]
    fn grid_ends_are_exact() {
        let g = grid(1.0, 1e6, 7, Scale::Log);
        assert_eq!(g[0], 1.0);
        assert_eq!(g[6], 1e6);
        assert!((g[3] - 1e3).abs() < 1e-9);
    }

    proptest! {
        /// Whatever the bracket (any finite f64s, subnormals included) and whatever the
        /// predicate, both searches end within their bound: the property of the class "endless
        /// loop on extreme numbers".
        #[test]
        fn searches_always_end(a in proptest::num::f64::ANY, b in proptest::num::f64::ANY,
                               t in proptest::num::f64::ANY, seed in 0u64..1000) {
            let mut s = seed;
            let mut flip = |_x: f64| { s = s.wrapping_mul(6364136223846793005).wrapping_add(1); ok((s >> 33) & 1 == 1) };
            for scale in [Scale::Linear, Scale::Log] {
                let _ = bisect(a, b, scale, Steps::to_tolerance(1e-9, 300), &mut flip);
                let _ = golden(a, b, scale, Steps::to_tolerance(1e-9, 300), |x| ok((x - t).abs()));
                let _ = golden(a, b, scale, Steps::fixed(300), |x| ok((x - t).abs()));
            }
        }

        /// Bisection agrees with the exact boundary of a threshold predicate.
        #[test]
        fn bisection_finds_threshold(lo in 1e-300f64..1.0, hi in 1.0f64..1e300, frac in 0.01f64..0.99) {
            let target = (lo.ln() + frac * (hi.ln() - lo.ln())).exp();
            let b = bisect(lo, hi, Scale::Log, Steps::to_tolerance(1e-12, 300), |x| ok(x < target)).unwrap();
            prop_assert!(b.inside < target || b.inside == lo);
            prop_assert!(b.outside >= target);
            prop_assert!((b.mid(Scale::Log) / target - 1.0).abs() < 1e-10);
        }
    }
}
