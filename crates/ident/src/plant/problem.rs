//! The Levenberg–Marquardt problem: residuals and the exact Jacobian over the stacked
//! records, and the parameter covariance at the optimum.

use super::*;

/// The LM problem: residuals `ŷ − y` over the stacked records, parameters
/// `[ln|k|, ln a…, ln b…, y₀…]` — or, with the critical gain `K` imposed, `[ln a…, ln b…, y₀…]`
/// with `k = K_c(a, b; k = 1)/K` (the gain that puts the loop's critical gain at `K`).
pub(super) struct Problem<'a> {
    pub(super) s: &'a Stack,
    pub(super) nz: usize,
    pub(super) nb: usize,
    pub(super) sign: f64,
    pub(super) target: Option<f64>,
    pub(super) tau_max: f64,
    pub(super) x: DVector<f64>,
    // cache for the current x
    pub(super) k: f64,
    pub(super) a: Vec<f64>,
    pub(super) b: Vec<f64>,
    pub(super) grad: Vec<f64>,
    pub(super) exps: Vec<f64>,
    pub(super) model: Vec<f64>,
    pub(super) valid: bool,
}

impl<'a> Problem<'a> {
    pub(super) fn new(
        s: &'a Stack,
        nz: usize,
        nb: usize,
        sign: f64,
        target: Option<f64>,
        x: DVector<f64>,
    ) -> Self {
        let mut p = Self {
            s,
            nz,
            nb,
            sign,
            target,
            tau_max: s.tau_max(),
            x: x.clone(),
            k: 0.0,
            a: Vec::new(),
            b: Vec::new(),
            grad: Vec::new(),
            exps: Vec::new(),
            model: Vec::new(),
            valid: false,
        };
        p.set_params(&x);
        p
    }

    /// Index of the first zero parameter.
    pub(super) fn base(&self) -> usize {
        usize::from(self.target.is_none())
    }

    pub(super) fn offset(&self, r: usize) -> f64 {
        self.x[self.base() + self.nz + self.nb + r]
    }

    /// Decodes `x` into the cache; false if the model is outside the valid region.
    pub(super) fn decode(&mut self) -> bool {
        let base = self.base();
        self.a = (0..self.nz).map(|i| self.x[base + i].exp()).collect();
        self.b = (0..self.nb)
            .map(|j| self.x[base + self.nz + j].exp())
            .collect();
        match self.target {
            None => {
                self.k = self.sign * self.x[0].exp();
                self.grad.clear();
            }
            Some(kc) => match critical_gain_unit(&self.a, &self.b) {
                Some((unit, grad)) => {
                    self.k = self.sign * unit / kc;
                    self.grad = grad;
                }
                None => return false,
            },
        }
        self.x.iter().all(|v| v.is_finite())
            && self.k.is_finite()
            && self.k != 0.0
            && self.a.iter().all(|v| v.is_finite() && *v > 0.0)
            && poles_separated(&self.b, self.tau_max)
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
        self.valid = self.decode();
        if !self.valid {
            return;
        }
        self.exps = exponentials(&self.b, &self.s.tau);
        let mut unit = vec![0.0; self.s.len()];
        Expansion::step(self.k, &self.a, &self.b).accumulate(
            &self.s.tau,
            &self.exps,
            1.0,
            &mut unit,
        );
        self.model = unit
            .iter()
            .zip(&self.s.u)
            .zip(&self.s.rec)
            .map(|((v, u), &r)| u * v + self.offset(r))
            .collect();
        self.valid = self.model.iter().all(|v| v.is_finite());
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let m = self.s.len();
        if !self.valid {
            // A step into an invalid region: an enormous residual makes the solver reject it.
            return Some(DVector::from_element(m, 1e30));
        }
        Some(DVector::from_iterator(
            m,
            self.model.iter().zip(&self.s.y).map(|(f, y)| f - y),
        ))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        if !self.valid {
            return None;
        }
        let m = self.s.len();
        let p = self.x.len();
        let (k, a, b) = (self.k, &self.a, &self.b);
        let tau = &self.s.tau;
        let column = |e: Expansion, scale: f64, col: &mut [f64]| {
            e.accumulate(tau, &self.exps, scale, col);
            for (v, u) in col.iter_mut().zip(&self.s.u) {
                *v *= u;
            }
        };
        // ∂/∂ln k: the response itself; ∂/∂ln a = a·step(G/(s+a)); ∂/∂ln b = −b·step(G/(s+b)).
        let mut dk = vec![0.0; m];
        column(Expansion::step(k, a, b), 1.0, &mut dk);
        let mut jac = DMatrix::zeros(m, p);
        let base = self.base();
        {
            let data = jac.as_mut_slice();
            if base == 1 {
                data[..m].copy_from_slice(&dk);
            }
            for i in 0..self.nz {
                let c = base + i;
                column(
                    Expansion::d_zero(k, a, b, i),
                    a[i],
                    &mut data[c * m..(c + 1) * m],
                );
            }
            for j in 0..self.nb {
                let c = base + self.nz + j;
                column(
                    Expansion::d_pole(k, a, b, j),
                    -b[j],
                    &mut data[c * m..(c + 1) * m],
                );
            }
            // With the critical gain imposed, k moves with every zero and pole.
            for (q, g) in self.grad.iter().enumerate() {
                let col = &mut data[(base + q) * m..(base + q + 1) * m];
                for (v, d) in col.iter_mut().zip(&dk) {
                    *v += g * d;
                }
            }
            for r in 0..self.s.nrec {
                let c = base + self.nz + self.nb + r;
                let col = &mut data[c * m..(c + 1) * m];
                for (v, &q) in col.iter_mut().zip(&self.s.rec) {
                    *v = if q == r { 1.0 } else { 0.0 };
                }
            }
        }
        Some(jac)
    }
}

/// The parameter covariance `SSR/(N−p) · (JᵀJ)⁻¹`, or `None` when `JᵀJ` is singular.
pub(crate) fn covariance(jac: &DMatrix<f64>, ssr: f64) -> Option<DMatrix<f64>> {
    let (m, p) = jac.shape();
    if m <= p || !ssr.is_finite() {
        return None;
    }
    // Column scaling keeps the inverse well conditioned numerically.
    let norms: Vec<f64> = (0..p).map(|j| jac.column(j).norm()).collect();
    if norms.iter().any(|&n| !(n > 0.0 && n.is_finite())) {
        return None;
    }
    let mut js = jac.clone();
    for (j, &n) in norms.iter().enumerate() {
        js.column_mut(j).scale_mut(1.0 / n);
    }
    let inv = js.tr_mul(&js).cholesky()?.inverse();
    let s2 = ssr / (m - p) as f64;
    let mut cov = inv * s2;
    for i in 0..p {
        for j in 0..p {
            cov[(i, j)] /= norms[i] * norms[j];
        }
    }
    cov.iter().all(|v| v.is_finite()).then_some(cov)
}
