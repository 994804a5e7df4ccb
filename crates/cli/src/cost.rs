//! Cost estimates in front of heavy commands.
//!
//! A command whose work or memory grows with its flags (`simulate --t-end`, `sweep --gain
//! FROM:TO:N`) first estimates what it would take — memory held and seconds of computing, from
//! the per-unit costs measured by the benchmarks named below — and refuses past a limit unless
//! `--allow-large` is given, naming the flags that set the cost. An estimate, not a measurement:
//! it errs high.

use crate::error::{Result, usage_msg};

/// Largest memory a command may plan to hold without `--allow-large`, bytes (2 GiB: a tenth of
/// this machine's memory).
pub const MAX_BYTES: f64 = 2.0 * 1024.0 * 1024.0 * 1024.0;

/// Longest estimated computation without `--allow-large`, s.
pub const MAX_SECONDS: f64 = 600.0;

/// Cost of one simulator integration step, s: 52 ns measured by `cargo bench -p piezogrip-sim
/// --bench impact` (2.6 ms per simulated second at dt = 20 µs), doubled for the slower
/// scenarios and a loaded machine.
pub const SIM_STEP_SECONDS: f64 = 1.0e-7;

/// Memory per recorded trace row, bytes: 14 `f64` signals in the trace, and about 200 bytes of
/// CSV text when the trace is printed.
pub const TRACE_ROW_BYTES: f64 = 14.0 * 8.0 + 200.0;

/// Cost of one linear (K, ℓ) point of a sweep, s: 8.7 µs measured by `cargo bench -p
/// piezogrip-tune --bench tune` (100 × 100 in 87 ms), doubled.
pub const LINEAR_POINT_SECONDS: f64 = 2.0e-5;

/// Memory per sweep row (the row and its CSV line), bytes.
pub const SWEEP_ROW_BYTES: f64 = 400.0;

/// What a command would take.
#[derive(Debug, Clone, Copy)]
pub struct Cost {
    /// Memory held at once, bytes.
    pub bytes: f64,
    /// Computing time, s.
    pub seconds: f64,
}

fn human_bytes(b: f64) -> String {
    if b >= 1024.0 * 1024.0 * 1024.0 {
        format!("{:.1} GiB", b / (1024.0 * 1024.0 * 1024.0))
    } else {
        format!("{:.0} MiB", b / (1024.0 * 1024.0))
    }
}

fn human_seconds(s: f64) -> String {
    if s >= 3600.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s >= 60.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{s:.0} s")
    }
}

/// Refuses `cost` past the limits unless `allow`; `what` names the work and the flags that set
/// it (`"--t-end 10000 (5e8 integration steps, 1e8 trace rows)"`).
pub fn check(what: &str, cost: Cost, allow: bool) -> Result<()> {
    if allow || (cost.bytes <= MAX_BYTES && cost.seconds <= MAX_SECONDS) {
        return Ok(());
    }
    Err(usage_msg(format!(
        "{what} would hold about {} and compute for about {} (limits {} and {}); \
         pass --allow-large to run it anyway",
        human_bytes(cost.bytes),
        human_seconds(cost.seconds),
        human_bytes(MAX_BYTES),
        human_seconds(MAX_SECONDS)
    )))
}

/// A simulation of `sim_seconds` of apparatus time at step `dt`, recording every
/// `record_interval`.
pub fn simulation(sim_seconds: f64, dt: f64, record_interval: f64) -> Cost {
    let steps = sim_seconds / dt;
    let rows = sim_seconds / record_interval.max(dt);
    Cost {
        bytes: rows * TRACE_ROW_BYTES,
        seconds: steps * SIM_STEP_SECONDS,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_runs_pass_and_ten_thousand_seconds_do_not() {
        // 2 s at 20 µs, recorded every 0.1 ms: 20,000 rows, 1e5 steps.
        assert!(check("x", simulation(2.0, 2e-5, 1e-4), false).is_ok());
        let big = simulation(1e4, 2e-5, 1e-4);
        assert!(big.bytes > MAX_BYTES);
        let e = check("--t-end 10000", big, false).unwrap_err().message();
        assert!(e.contains("--allow-large") && e.contains("GiB"), "{e}");
        assert!(check("x", big, true).is_ok());
    }
}
