//! Root loci of `A(s) + k·B(s) = 0`: poles against gain, breakaway points, asymptotes and
//! imaginary-axis crossings.
//!
//! For a loop `k·L(s)` with `L = N/D` the characteristic polynomial is `D + k N`, so
//! `A = D, B = N`; the thesis's Figure 1 loop against K is `A = d_G d_R`,
//! `B = n_G (d_R + ℓ n_R)`, and the Figure 23 loop is `A = d_G d_R + ℓ n_G n_R`, `B = n_G d_R`.

use crate::C64;
use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::roots::roots;
use crate::tf::TransferFunction;

/// Closed-loop poles against gain, one branch per pole, branches continuous in `k`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RootLocus {
    /// Gains, as given.
    pub gains: Vec<f64>,
    /// `branches[i][j]`: branch `i` at `gains[j]`.
    pub branches: Vec<Vec<C64>>,
}

/// The asymptotes of the branches that go to infinity.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Asymptotes {
    /// Real-axis intersection `(Σ poles − Σ zeros)/(n − m)`.
    pub centroid: f64,
    /// Angles in degrees, `(2q + 1)·180/(n − m)` for positive gain.
    pub angles_deg: Vec<f64>,
}

/// A point where the locus meets the imaginary axis.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AxisCrossing {
    /// Frequency `ω ≥ 0` of the crossing (rad/s).
    pub omega: f64,
    /// Gain at which it happens (> 0).
    pub gain: f64,
}

/// A breakaway or break-in point on the real axis.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Breakaway {
    /// The point (1/s).
    pub point: f64,
    /// Gain there (> 0).
    pub gain: f64,
}

/// Everything about a locus that can be computed without tracing it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LocusFeatures {
    /// Open-loop poles (roots of `A`).
    pub poles: Vec<C64>,
    /// Open-loop zeros (roots of `B`).
    pub zeros: Vec<C64>,
    /// Asymptotes, when `deg A > deg B`.
    pub asymptotes: Option<Asymptotes>,
    /// Breakaway and break-in points for positive gain.
    pub breakaway: Vec<Breakaway>,
    /// Imaginary-axis crossings for positive gain, by increasing gain.
    pub axis_crossings: Vec<AxisCrossing>,
}

fn check(a: &Poly, b: &Poly) -> Result<()> {
    if a.is_zero() || b.is_zero() {
        return Err(Error::OutOfRange {
            name: "root locus polynomial",
            value: 0.0,
            expected: "non-zero A(s) and B(s)",
        });
    }
    if b.degree() > a.degree() {
        return Err(Error::NotProper {
            num_degree: b.degree(),
            den_degree: a.degree(),
        });
    }
    if !a.is_finite() || !b.is_finite() {
        return Err(Error::NonFinite("root locus coefficient"));
    }
    Ok(())
}

/// Roots of `A + k B` at each gain, matched into continuous branches (each new set of roots is
/// assigned to the previous one by the greedy nearest-pair rule).
pub fn root_locus(a: &Poly, b: &Poly, gains: &[f64]) -> Result<RootLocus> {
    check(a, b)?;
    for &k in gains {
        crate::error::representable(k, "gain")?;
    }
    let n = a.degree();
    let mut branches: Vec<Vec<C64>> = vec![Vec::with_capacity(gains.len()); n];
    let mut prev: Option<Vec<C64>> = None;
    for &k in gains {
        let p = a + &b.scale(k);
        let mut r = roots(&p)?;
        // A leading coefficient that vanishes at this k sends a root to infinity.
        while r.len() < n {
            r.push(C64::new(f64::INFINITY, 0.0));
        }
        let ordered = match &prev {
            None => r,
            Some(prev) => match_roots(prev, &r),
        };
        for (i, z) in ordered.iter().enumerate() {
            branches[i].push(*z);
        }
        prev = Some(ordered);
    }
    Ok(RootLocus {
        gains: gains.to_vec(),
        branches,
    })
}

/// The locus of the loop `k·L(s)` (python-control's `root_locus_map`).
pub fn root_locus_map(loop_tf: &TransferFunction, gains: &[f64]) -> Result<RootLocus> {
    root_locus(loop_tf.den(), loop_tf.num(), gains)
}

fn match_roots(prev: &[C64], new: &[C64]) -> Vec<C64> {
    let n = prev.len();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(n * n);
    for (i, p) in prev.iter().enumerate() {
        for (j, q) in new.iter().enumerate() {
            let d = (p - q).norm();
            pairs.push((if d.is_nan() { f64::INFINITY } else { d }, i, j));
        }
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out = vec![C64::new(f64::NAN, 0.0); n];
    let mut used_i = vec![false; n];
    let mut used_j = vec![false; n];
    for (_, i, j) in pairs {
        if !used_i[i] && !used_j[j] {
            out[i] = new[j];
            used_i[i] = true;
            used_j[j] = true;
        }
    }
    out
}

/// `p(jω)` split into real polynomials in ω: `(Re, Im)`.
pub(crate) fn split_jw(p: &Poly) -> (Poly, Poly) {
    let mut re = vec![0.0; p.degree() + 1];
    let mut im = vec![0.0; p.degree() + 1];
    for (i, &c) in p.coeffs().iter().enumerate() {
        // (jω)^i = j^i ω^i, j^i cycles 1, j, −1, −j
        match i % 4 {
            0 => re[i] = c,
            1 => im[i] = c,
            2 => re[i] = -c,
            _ => im[i] = -c,
        }
    }
    (Poly::new(re), Poly::new(im))
}

/// Real, non-negative roots of a real polynomial (imaginary parts below 1e-7 relative).
pub(crate) fn nonnegative_real_roots(p: &Poly) -> Result<Vec<f64>> {
    if p.is_zero() {
        return Ok(Vec::new());
    }
    let mut out: Vec<f64> = roots(p)?
        .into_iter()
        .filter(|z| z.im.abs() <= 1e-7 * z.norm().max(1e-300) && z.re >= 0.0)
        .map(|z| z.re)
        .collect();
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(1.0));
    Ok(out)
}

/// Asymptotes, breakaway points and imaginary-axis crossings of `A + k B`, `k > 0`.
pub fn locus_features(a: &Poly, b: &Poly) -> Result<LocusFeatures> {
    check(a, b)?;
    let poles = roots(a)?;
    let zeros = if b.degree() == 0 {
        Vec::new()
    } else {
        roots(b)?
    };
    let excess = a.degree() - b.degree();
    let asymptotes = (excess > 0).then(|| {
        let sp: f64 = poles.iter().map(|p| p.re).sum();
        let sz: f64 = zeros.iter().map(|z| z.re).sum();
        Asymptotes {
            centroid: (sp - sz) / excess as f64,
            angles_deg: (0..excess)
                .map(|q| (2 * q + 1) as f64 * 180.0 / excess as f64)
                .collect(),
        }
    });

    // dk/ds = 0 with k = −A/B: A'B − AB' = 0, real roots with k > 0.
    let w = &(&a.derivative() * b) - &(a * &b.derivative());
    let mut breakaway = Vec::new();
    if !w.is_zero() && w.degree() > 0 {
        for z in roots(&w)? {
            if z.im.abs() <= 1e-9 * z.norm().max(1.0) {
                let s = z.re;
                let bs = b.eval(s);
                if bs != 0.0 {
                    let k = -a.eval(s) / bs;
                    if k > 0.0 && k.is_finite() {
                        breakaway.push(Breakaway { point: s, gain: k });
                    }
                }
            }
        }
    }
    breakaway.sort_by(|x, y| x.point.total_cmp(&y.point));

    // A(jω) + k B(jω) = 0: Ar Bi − Ai Br = 0, then k = −Ar/Br (or −Ai/Bi).
    let (ar, ai) = split_jw(a);
    let (br, bi) = split_jw(b);
    let cross = &(&ar * &bi) - &(&ai * &br);
    let mut axis_crossings = Vec::new();
    let mut candidates = nonnegative_real_roots(&cross)?;
    if !candidates.contains(&0.0) {
        candidates.push(0.0);
    }
    for omega in candidates {
        let (brw, biw) = (br.eval(omega), bi.eval(omega));
        let k = if brw.abs() >= biw.abs() {
            -ar.eval(omega) / brw
        } else {
            -ai.eval(omega) / biw
        };
        if !(k > 0.0 && k.is_finite()) {
            continue;
        }
        // Check that s = jω really is a root at this gain.
        let p = a + &b.scale(k);
        let v = p.eval_complex(C64::new(0.0, omega)).norm();
        let scale = p
            .coeffs()
            .iter()
            .enumerate()
            .map(|(i, c)| c.abs() * omega.powi(i as i32))
            .fold(0.0, f64::max);
        if v <= 1e-8 * scale.max(1e-300) {
            axis_crossings.push(AxisCrossing { omega, gain: k });
        }
    }
    axis_crossings.sort_by(|x, y| x.gain.total_cmp(&y.gain));
    Ok(LocusFeatures {
        poles,
        zeros,
        asymptotes,
        breakaway,
        axis_crossings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textbook_locus() {
        // k / (s (s + 1)(s + 2)): asymptotes at −1, 60/180/300°, breakaway at −1 + 1/√3,
        // jω crossing at ω = √2 with k = 6.
        let a = Poly::from_descending(&[1.0, 3.0, 2.0, 0.0]);
        let b = Poly::constant(1.0);
        let f = locus_features(&a, &b).unwrap();
        let asy = f.asymptotes.unwrap();
        assert!((asy.centroid + 1.0).abs() < 1e-14);
        assert_eq!(asy.angles_deg, vec![60.0, 180.0, 300.0]);
        assert_eq!(f.breakaway.len(), 1);
        assert!((f.breakaway[0].point - (-1.0 + 1.0 / 3.0_f64.sqrt())).abs() < 1e-12);
        assert_eq!(f.axis_crossings.len(), 1);
        assert!((f.axis_crossings[0].omega - 2.0_f64.sqrt()).abs() < 1e-12);
        assert!((f.axis_crossings[0].gain - 6.0).abs() < 1e-12);
    }

    #[test]
    fn branches_are_continuous() {
        let a = Poly::from_descending(&[1.0, 3.0, 2.0, 0.0]);
        let b = Poly::constant(1.0);
        let gains: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let rl = root_locus(&a, &b, &gains).unwrap();
        assert_eq!(rl.branches.len(), 3);
        for br in &rl.branches {
            for w in br.windows(2) {
                assert!((w[1] - w[0]).norm() < 0.5, "jump {} -> {}", w[0], w[1]);
            }
        }
        // at k = 0 the branches start at the open-loop poles
        let mut starts: Vec<f64> = rl.branches.iter().map(|b| b[0].re).collect();
        starts.sort_by(f64::total_cmp);
        assert_eq!(starts, vec![-2.0, -1.0, 0.0]);
    }
}
