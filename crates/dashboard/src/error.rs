//! The crate's one error type, and how each variant becomes an HTTP response.
//!
//! Every error a request can cause is either the request's fault — a parameter that is missing,
//! malformed or out of range: **400** — or a valid request whose answer does not exist — an
//! unstable loop has no step response, a box of gains may hold no feasible point, a simulation
//! may diverge, or the work it asks for is above the request budget: **422**. A request that
//! found no free worker before its deadline is **503**, one whose work ran past it **504**. All
//! carry a JSON body `{"error": "...", "kind": "...", ...}`; a 400 also names the `field`, the
//! `value` given and what was `expected`. A 500 is reserved for this crate's own bugs (a
//! worker thread that panicked), never for user input.

use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde_json::json;
use std::net::SocketAddr;

/// Everything that can go wrong serving the dashboard or answering one of its requests.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Error {
    /// A query parameter is missing, malformed, out of range or unknown (HTTP 400).
    #[error("{field} = {value:?}: {problem}; expected {expected}")]
    BadParameter {
        /// The parameter's name, as in the query string.
        field: String,
        /// The value given (empty when missing).
        value: String,
        /// What is wrong with it.
        problem: String,
        /// What would be accepted.
        expected: String,
    },
    /// The closed loop has a pole in the closed right half-plane, so there is no step response
    /// (HTTP 422).
    #[error(
        "the closed loop is unstable (K = {gain}, ℓ = {rate_gain}): pole at {re:.6} {sign} {im_abs:.6}j",
        sign = if *im < 0.0 { '-' } else { '+' },
        im_abs = im.abs()
    )]
    Unstable {
        /// K of the loop (V/V).
        gain: f64,
        /// ℓ of the loop (V/V).
        rate_gain: f64,
        /// Real part of the offending pole (1/s).
        re: f64,
        /// Imaginary part of the offending pole (rad/s).
        im: f64,
    },
    /// The step response has not settled by the end of the time grid (HTTP 422).
    #[error("the step response has not settled by t_end = {t_end} s; ask for a longer t_end")]
    NotSettled {
        /// End of the grid (s).
        t_end: f64,
    },
    /// No gains in the tuner's box meet the constraints (HTTP 422).
    #[error("{message}")]
    Infeasible {
        /// K of the closest (least-violating) point.
        gain: f64,
        /// ℓ of the closest point.
        rate_gain: f64,
        /// The constraints it violates, comma-separated.
        violated: String,
        /// The constraints that bind (no searched point meets them on their own first).
        binding: Vec<serde_json::Value>,
        /// The edges of the box the closest point lies on (`gain_max`, …).
        closest_edges: Vec<&'static str>,
        /// The tuner's message: what binds, and where the closest point is.
        message: String,
    },
    /// The simulated apparatus left the physically possible region (HTTP 422).
    #[error("the simulation diverged at t = {time} s: {state}")]
    Diverged {
        /// Time of the first bad step (s).
        time: f64,
        /// The plant state then.
        state: String,
    },
    /// Another computation on valid input had no answer, e.g. a root finder that did not
    /// converge on a pathological model (HTTP 422).
    #[error("{what}: {reason}")]
    Computation {
        /// What was being computed.
        what: &'static str,
        /// The library's explanation.
        reason: String,
    },
    /// The work a valid request asks for is estimated above the request budget (HTTP 422): the
    /// body names the estimate, the limit and the parameter that sets the cost.
    #[error(
        "{what} would take about {estimate:.3e} s of computing ({detail}), above the request budget of {limit:.3e} s; lower {field}"
    )]
    OverBudget {
        /// What was estimated.
        what: &'static str,
        /// The estimate, s of one core.
        estimate: f64,
        /// The budget, s.
        limit: f64,
        /// The parameter to change.
        field: &'static str,
        /// How the estimate was made.
        detail: String,
    },
    /// No worker became free before the request's deadline (HTTP 503; retry later).
    #[error(
        "the dashboard is busy: no worker was free within the request deadline of {deadline} s; retry"
    )]
    Busy {
        /// The deadline, s.
        deadline: f64,
    },
    /// The work ran past the request's deadline and was cancelled (HTTP 504).
    #[error("{what} ran past the request deadline of {deadline} s and was stopped")]
    DeadlineExceeded {
        /// What was being computed.
        what: &'static str,
        /// The deadline, s.
        deadline: f64,
    },
    /// The listening socket could not be bound.
    #[error("cannot listen on {addr}: {reason}")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// The operating system's reason.
        reason: String,
    },
    /// The server failed while running.
    #[error("the server stopped: {0}")]
    Serve(String),
    /// A bug in this crate: a worker that panicked (HTTP 500).
    #[error("internal error: {0}")]
    Internal(String),
}

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A [`Error::BadParameter`].
    pub fn bad(
        field: impl Into<String>,
        value: impl Into<String>,
        problem: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        Error::BadParameter {
            field: field.into(),
            value: value.into(),
            problem: problem.into(),
            expected: expected.into(),
        }
    }

    /// A short machine-readable name of the condition: the `kind` of the JSON body.
    pub fn kind(&self) -> &'static str {
        match self {
            Error::BadParameter { .. } => "bad_parameter",
            Error::Unstable { .. } => "unstable",
            Error::NotSettled { .. } => "not_settled",
            Error::Infeasible { .. } => "infeasible",
            Error::Diverged { .. } => "diverged",
            Error::Computation { .. } => "computation",
            Error::OverBudget { .. } => "over_budget",
            Error::Busy { .. } => "busy",
            Error::DeadlineExceeded { .. } => "deadline",
            Error::Bind { .. } => "bind",
            Error::Serve(_) => "serve",
            Error::Internal(_) => "internal",
        }
    }

    /// The HTTP status this error is answered with.
    pub fn status(&self) -> StatusCode {
        match self {
            Error::BadParameter { .. } => StatusCode::BAD_REQUEST,
            Error::Unstable { .. }
            | Error::NotSettled { .. }
            | Error::Infeasible { .. }
            | Error::Diverged { .. }
            | Error::Computation { .. }
            | Error::OverBudget { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            Error::Busy { .. } => StatusCode::SERVICE_UNAVAILABLE,
            Error::DeadlineExceeded { .. } => StatusCode::GATEWAY_TIMEOUT,
            Error::Bind { .. } | Error::Serve(_) | Error::Internal(_) => {
                StatusCode::INTERNAL_SERVER_ERROR
            }
        }
    }

    /// The JSON body.
    pub fn body(&self) -> serde_json::Value {
        let mut body = json!({"error": self.to_string(), "kind": self.kind()});
        let extra = match self {
            Error::BadParameter {
                field,
                value,
                expected,
                ..
            } => json!({"field": field, "value": value, "expected": expected}),
            Error::Unstable {
                gain,
                rate_gain,
                re,
                im,
            } => json!({"gain": gain, "rate_gain": rate_gain, "pole": [re, im]}),
            Error::NotSettled { t_end } => json!({"field": "t_end", "t_end": t_end}),
            Error::Infeasible {
                gain,
                rate_gain,
                violated,
                binding,
                closest_edges,
                ..
            } => json!({
                "closest": {"gain": gain, "rate_gain": rate_gain, "edges": closest_edges},
                "violated": violated,
                "binding": binding,
            }),
            Error::Diverged { time, .. } => json!({"time": time}),
            Error::OverBudget {
                estimate,
                limit,
                field,
                ..
            } => {
                json!({"estimate": {"seconds": estimate}, "limit": {"seconds": limit}, "field": field})
            }
            Error::Busy { deadline } | Error::DeadlineExceeded { deadline, .. } => {
                json!({"deadline": deadline})
            }
            _ => json!({}),
        };
        if let (Some(b), serde_json::Value::Object(e)) = (body.as_object_mut(), extra) {
            b.extend(e);
        }
        body
    }

    /// Maps a failure of the linear analysis of a loop at (K, ℓ) that the request validated:
    /// instability and an unsettled grid are named; anything else is a [`Error::Computation`].
    pub(crate) fn from_lti(
        what: &'static str,
        gain: f64,
        rate_gain: f64,
    ) -> impl Fn(piezogrip_lti::Error) -> Error {
        move |e| match e {
            piezogrip_lti::Error::Unstable { re, im } => Error::Unstable {
                gain,
                rate_gain,
                re,
                im,
            },
            piezogrip_lti::Error::NotSettled { t_end } => Error::NotSettled { t_end },
            other => Error::Computation {
                what,
                reason: other.to_string(),
            },
        }
    }

    /// A drawing failure: the data handed to `piezogrip-plot` could not be drawn.
    pub(crate) fn from_plot(e: piezogrip_plot::Error) -> Error {
        Error::Computation {
            what: "cannot draw the figure",
            reason: e.to_string(),
        }
    }
}

impl IntoResponse for Error {
    fn into_response(self) -> Response {
        (self.status(), Json(self.body())).into_response()
    }
}
