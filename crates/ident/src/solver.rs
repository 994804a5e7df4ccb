//! The Levenberg–Marquardt solver's stopping reasons in words (for reports and errors; its own
//! `Debug` text, `Converged { ftol: true, xtol: false }`, is not for users).

use levenberg_marquardt::TerminationReason;

/// Why the solver stopped, as a sentence fragment.
pub(crate) fn termination_text(t: &TerminationReason) -> String {
    match t {
        TerminationReason::Converged { ftol, xtol } => match (ftol, xtol) {
            (true, true) => "converged: the cost and the parameters stopped changing".into(),
            (true, false) => "converged: the cost stopped changing".into(),
            (false, _) => "converged: the parameters stopped changing".into(),
        },
        TerminationReason::ResidualsZero => "converged: the residuals are zero".into(),
        TerminationReason::Orthogonal => {
            "converged: the residuals are orthogonal to every parameter's direction".into()
        }
        TerminationReason::LostPatience => "stopped at its evaluation budget".into(),
        TerminationReason::NoImprovementPossible(what) => {
            format!("no improvement possible within machine precision ({what})")
        }
        TerminationReason::Numerical(what) => format!("a non-finite {what}"),
        TerminationReason::User(what) => format!("the model could not be evaluated ({what})"),
        TerminationReason::NoParameters => "no parameters to fit".into(),
        TerminationReason::NoResiduals => "no samples to fit".into(),
        TerminationReason::WrongDimensions(what) => format!("inconsistent dimensions ({what})"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_debug_text() {
        for t in [
            TerminationReason::Converged {
                ftol: true,
                xtol: true,
            },
            TerminationReason::LostPatience,
            TerminationReason::Numerical("jacobian"),
        ] {
            let s = termination_text(&t);
            assert!(!s.contains('{') && !s.contains("ftol"), "{s}");
        }
    }
}
