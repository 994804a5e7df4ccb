//! The fit: [`fit_plant`] (start, Levenberg–Marquardt, natural parameters and their standard
//! errors) and the solver call [`lsq`] shared with the §3.1 procedure.

use super::*;

/// Fits eq. (1) to one or several step records sharing one model (see the module
/// documentation).
pub fn fit_plant(records: &[StepRecord], opts: &PlantFitOptions) -> Result<PlantReport> {
    if records.is_empty() {
        return Err(Error::InvalidOption {
            name: "records",
            value: "none".into(),
            expected: "at least one step record",
        });
    }
    let (nz, np) = match &opts.start {
        Some(s) => (s.a.len(), s.b.len() + 1),
        None => (opts.zeros, opts.poles),
    };
    if np < 1 {
        return Err(Error::Structure {
            zeros: nz,
            poles: np,
            reason: "eq. (1) has at least the integrator",
        });
    }
    if np <= nz {
        return Err(Error::Structure {
            zeros: nz,
            poles: np,
            reason: "the model must be strictly proper (more poles than zeros)",
        });
    }
    let nb = np - 1;
    if let Some(kc) = opts.critical_gain {
        check_option("critical gain", kc, kc > 0.0, "a positive gain (V/V)")?;
    }
    check_option(
        "saturation fraction",
        opts.saturation_fraction,
        opts.saturation_fraction > 0.0 && opts.saturation_fraction < 1.0,
        "a fraction in (0, 1)",
    )?;
    if opts.method == Method::Thesis {
        if nz != 1 || np != 4 {
            return Err(Error::Structure {
                zeros: nz,
                poles: np,
                reason: "the thesis method builds eq. (3)'s form: 1 zero and 4 poles",
            });
        }
        if opts.critical_gain.is_none() {
            return Err(Error::InvalidOption {
                name: "critical gain",
                value: "none".into(),
                expected: "the measured critical gain K for the thesis method's last pole (§3.1)",
            });
        }
    }

    // Windows: up to the plateau when asked.
    let mut ends = Vec::with_capacity(records.len());
    let mut saturation = Vec::with_capacity(records.len());
    for r in records {
        let sat = saturation_index(r, opts.saturation_fraction);
        saturation.push(sat);
        let end = if opts.until_saturation {
            sat.unwrap_or(r.len())
        } else {
            r.len()
        };
        let post = end.saturating_sub(r.pre_trigger_samples);
        let needed = (nz + nb + 2 + records.len()).max(20);
        if post < needed {
            return Err(Error::TooFewSamples {
                what: if opts.until_saturation {
                    "the rise before saturation"
                } else {
                    "the record after the step"
                },
                got: post,
                needed,
                first_line: r.line(r.pre_trigger_samples),
                last_line: r.line(end.saturating_sub(1)),
            });
        }
        ends.push(end);
    }
    if opts.method == Method::Lsq
        && opts.impose_critical_gain
        && opts.critical_gain.is_some()
        && np < nz + 3
    {
        return Err(Error::Structure {
            zeros: nz,
            poles: np,
            reason: "a critical gain can only be imposed with relative degree 3 or more",
        });
    }

    // The §3.1 procedure, on at most 4000 samples.
    let coarse = Stack::new(records, &ends, false, Some(4000));
    let mut warnings = Vec::new();
    let thesis = if opts.start.is_some() {
        None
    } else {
        match procedure(&coarse, opts.critical_gain) {
            Ok(t) => Some(t),
            Err(e) if opts.method == Method::Lsq => {
                warnings.push(Warning::new(
                    WarningKind::NoThesisStart,
                    format!("the §3.1 procedure could not start the fit ({e}); a ramp-asymptote start was used"),
                ));
                None
            }
            Err(e) => return Err(e),
        }
    };

    let full = Stack::new(records, &ends, false, None);
    let mut start = None;
    let (model, offsets, std, solver) =
        match opts.method {
            Method::Thesis => {
                let model = thesis.as_ref().map(|t| t.model.clone()).ok_or_else(|| {
                    Error::ThesisMethod {
                        step: "result",
                        reason: "no model".into(),
                    }
                })?;
                let offsets = thesis
                    .as_ref()
                    .map(|t| t.offsets.clone())
                    .unwrap_or_default();
                let std = PlantStdErrors {
                    gain: None,
                    zeros: vec![None; nz],
                    poles: vec![None; np],
                    offsets: vec![None; records.len()],
                    critical_gain: None,
                };
                (model, offsets, std, None)
            }
            Method::Lsq => {
                let first = match (&opts.start, &thesis) {
                    (Some(s), _) => s.clone(),
                    (None, Some(t)) => adapt(&t.model, nz, nb, coarse.tau_max()),
                    (None, None) => fallback_start(&coarse, nz, nb)?,
                };
                start = Some(first.clone());
                let start = first;
                let target = opts.critical_gain.filter(|_| opts.impose_critical_gain);
                let initial: Vec<f64> = thesis
                    .as_ref()
                    .map(|t| t.offsets.clone())
                    .unwrap_or_else(|| vec![0.0; records.len()]);
                let out = lsq(&full, &start, &initial, opts.patience.max(1), target)?;
                (out.model, out.offsets, out.std, Some(out.solver))
            }
        };

    build_report(
        start,
        records,
        &ends,
        &saturation,
        opts,
        model,
        offsets,
        std,
        solver,
        thesis,
        warnings,
    )
}

/// The model in natural parameters (zeros and poles sorted) and their standard errors from the
/// covariance of the solver's parameters (delta method).
pub(super) fn natural(
    problem: &Problem,
    cov: Option<DMatrix<f64>>,
) -> (PlantModel, PlantStdErrors) {
    let (nz, nb, nrec) = (problem.nz, problem.nb, problem.s.nrec);
    let base = problem.base();
    let sd = |i: usize| {
        cov.as_ref()
            .map(|c| c[(i, i)])
            .filter(|v| *v >= 0.0)
            .map(f64::sqrt)
    };
    let (k, a, b) = (problem.k, &problem.a, &problem.b);
    let gain_sd = match problem.target {
        None => sd(0).map(|s| s * k.abs()),
        Some(_) => cov.as_ref().and_then(|c| {
            // ln k = ln Kc(a, b) − ln K: delta method through the gradient.
            let g = &problem.grad;
            let mut v = 0.0;
            for (i, gi) in g.iter().enumerate() {
                for (j, gj) in g.iter().enumerate() {
                    v += gi * c[(i, j)] * gj;
                }
            }
            (v >= 0.0).then(|| v.sqrt() * k.abs())
        }),
    };
    let mut za: Vec<(f64, Option<f64>)> = (0..nz)
        .map(|i| (a[i], sd(base + i).map(|s| s * a[i])))
        .collect();
    let mut pb: Vec<(f64, Option<f64>)> = (0..nb)
        .map(|j| (b[j], sd(base + nz + j).map(|s| s * b[j])))
        .collect();
    // ln K_c = ln K_c,unit(a, b) − ln k (k free) or imposed (σ = 0).
    let critical_gain_sd = match problem.target {
        Some(_) => cov.as_ref().map(|_| 0.0),
        None => cov.as_ref().and_then(|c| {
            let (kc_unit, g) = critical_gain_unit(a, b)?;
            let kc = kc_unit / k;
            let mut grad = vec![0.0; c.nrows()];
            grad[0] = -1.0;
            for i in 0..nz + nb {
                *grad.get_mut(base + i)? = *g.get(i)?;
            }
            let mut v = 0.0;
            for (i, gi) in grad.iter().enumerate() {
                for (j, gj) in grad.iter().enumerate() {
                    v += gi * c[(i, j)] * gj;
                }
            }
            (v >= 0.0 && kc.is_finite()).then(|| v.sqrt() * kc.abs())
        }),
    };
    za.sort_by(|x, y| x.0.total_cmp(&y.0));
    pb.sort_by(|x, y| x.0.total_cmp(&y.0));
    let std = PlantStdErrors {
        critical_gain: critical_gain_sd,
        gain: gain_sd,
        zeros: za.iter().map(|z| z.1).collect(),
        poles: std::iter::once(Some(0.0))
            .chain(pb.iter().map(|p| p.1))
            .collect(),
        offsets: (0..nrec).map(|r| sd(base + nz + nb + r)).collect(),
    };
    let model = PlantModel {
        k,
        a: za.iter().map(|z| z.0).collect(),
        b: pb.iter().map(|p| p.0).collect(),
    };
    (model, std)
}

/// The result of [`lsq`].
pub(crate) struct LsqOutcome {
    pub model: PlantModel,
    pub offsets: Vec<f64>,
    pub std: PlantStdErrors,
    pub solver: SolverInfo,
}

/// Levenberg–Marquardt from `start` (and `offsets`), optionally with the critical gain imposed.
pub(crate) fn lsq(
    stack: &Stack,
    start: &PlantModel,
    offsets: &[f64],
    patience: usize,
    target: Option<f64>,
) -> Result<LsqOutcome> {
    let (nz, nb, nrec) = (start.a.len(), start.b.len(), stack.nrec);
    let sign = start.k.signum();
    let mut x0 = Vec::with_capacity(1 + nz + nb + nrec);
    if target.is_none() {
        x0.push(start.k.abs().ln());
    }
    x0.extend(start.a.iter().map(|a| a.ln()));
    x0.extend(start.b.iter().map(|b| b.ln()));
    x0.extend((0..nrec).map(|r| offsets.get(r).copied().unwrap_or(0.0)));
    let problem = Problem::new(stack, nz, nb, sign, target, DVector::from_vec(x0));
    if !problem.valid {
        return Err(Error::Solver(match target {
            Some(_) => format!(
                "the starting model {start:?} cannot be evaluated with a critical gain imposed (relative degree below 3, or coincident poles)"
            ),
            None => format!(
                "the starting model {start:?} cannot be evaluated (coincident or too slow poles)"
            ),
        }));
    }
    let (problem, report) = LevenbergMarquardt::new()
        .with_ftol(1e-12)
        .with_xtol(1e-12)
        .with_gtol(1e-12)
        .with_patience(patience)
        .minimize(problem);
    if !problem.valid {
        return Err(Error::Solver(format!(
            "the solver ended on an invalid model ({})",
            crate::solver::termination_text(&report.termination)
        )));
    }
    use levenberg_marquardt::TerminationReason as T;
    let converged = report.termination.was_successful();
    if matches!(
        report.termination,
        T::User(_) | T::Numerical(_) | T::NoParameters | T::NoResiduals | T::WrongDimensions(_)
    ) {
        return Err(Error::Solver(crate::solver::termination_text(
            &report.termination,
        )));
    }
    let offsets: Vec<f64> = (0..nrec).map(|r| problem.offset(r)).collect();
    let jac = problem
        .jacobian()
        .ok_or_else(|| Error::Solver("no Jacobian at the optimum".into()))?;
    let ssr: f64 = problem
        .residuals()
        .map(|r| r.norm_squared())
        .unwrap_or(f64::NAN);
    let (model, std) = natural(&problem, covariance(&jac, ssr));
    let solver = SolverInfo {
        evaluations: report.number_of_evaluations,
        termination: crate::solver::termination_text(&report.termination),
        converged,
    };
    Ok(LsqOutcome {
        model,
        offsets,
        std,
        solver,
    })
}
