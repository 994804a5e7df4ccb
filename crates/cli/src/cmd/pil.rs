//! `piezogrip pil`: processor in the loop — the firmware image on QEMU's Cortex-M4F in lock step
//! with the simulated apparatus, summarised as `simulate --controller digital` is.

use crate::args::{PilArgs, finite};
use crate::error::{CliError, Result, usage_msg};
use crate::output::{Format, Sink, json};
use piezogrip_pil::{
    PilOptions, PilScenario, QemuOptions, default_image, first_difference, run_pil, run_sil,
};
use std::time::Duration;

fn pil_error(e: piezogrip_pil::Error) -> CliError {
    match e {
        piezogrip_pil::Error::InvalidOption { .. } => CliError::Usage(anyhow::Error::new(e)),
        piezogrip_pil::Error::Sim(piezogrip_sim::Error::InvalidOption { .. }) => {
            CliError::Usage(anyhow::Error::new(e))
        }
        other => CliError::Failure(anyhow::Error::new(other).context("processor in the loop")),
    }
}

pub fn run(a: PilArgs) -> Result<()> {
    let apparatus = a.apparatus.load()?;
    let scenario = PilScenario::parse(&a.scenario).ok_or_else(|| {
        usage_msg(format!(
            "--scenario {}: expected force-step, impact or grasp",
            a.scenario
        ))
    })?;
    let rate = finite("--sample-rate", a.sample_rate)?;
    let timeout = finite("--timeout", a.timeout)?;
    if !(timeout > 0.0 && timeout <= 3600.0) {
        return Err(usage_msg(format!(
            "--timeout {timeout}: expected a time in (0, 3600] s"
        )));
    }
    let opt = |flag: &str, v: Option<f64>| -> Result<Option<f64>> {
        v.map(|x| finite(flag, x)).transpose()
    };
    let o = PilOptions {
        scenario,
        sample_rate: rate,
        law: a.loop_kind.into(),
        gain: opt("--gain", a.gains.or_gripper(a.loop_kind).0)?,
        rate_gain: opt("--rate-gain", a.gains.or_gripper(a.loop_kind).1)?,
        t_end: opt("--t-end", a.t_end)?,
        target: finite("--target", a.target)?,
        seed: a.noise.seed,
    };
    let q = QemuOptions {
        image: a.image.clone().unwrap_or_else(default_image),
        qemu: a.qemu.clone(),
        icount: a.icount,
        timeout: Duration::from_secs_f64(timeout),
    };
    let pil = run_pil(&apparatus, &o, &q).map_err(pil_error)?;
    let identical = if a.compare {
        let (sil, _) = run_sil(&apparatus, &o).map_err(pil_error)?;
        Some(first_difference(&pil.run.trace, &sil.trace))
    } else {
        None
    };
    let text = match a.output.format {
        Format::Json => json(&pil.run)?,
        Format::Csv => {
            let mut buf = Vec::new();
            pil.run
                .trace
                .write_csv(&mut buf)
                .map_err(crate::error::failure("cannot format the trace"))?;
            String::from_utf8(buf).map_err(crate::error::failure("trace is not UTF-8"))?
        }
        Format::Text => {
            let mut t = crate::cmd::simulate::summary_text(
                &format!(
                    "Scenario {} — power stage {}, controller {}\n",
                    scenario.name(),
                    apparatus.power.kind.name(),
                    pil.run.controller
                ),
                &pil.run.summary,
                None,
                pil.run.trace.len(),
            );
            for tr in &pil.transitions {
                t.push_str(&format!("  {:>8.4} s  {}\n", tr.time, tr.state));
            }
            t.push_str(&format!(
                "processor in the loop: {} samples in {:.2} s wall; controller state {} B\n",
                pil.samples,
                pil.wall.as_secs_f64(),
                pil.state_bytes
            ));
            if let Some(n) = pil.budget.instructions_per_update() {
                t.push_str(&format!(
                    "update: {n:.1} instructions on average (QEMU -icount, SysTick-bracketed; {} updates, {}–{} ticks of 40)\n",
                    pil.budget.updates, pil.budget.min, pil.budget.max
                ));
            }
            match identical {
                Some(None) => t.push_str("trace bit-identical to software in the loop\n"),
                Some(Some((row, col))) => t.push_str(&format!(
                    "trace differs from software in the loop: first at row {row}, column {col}\n"
                )),
                None => {}
            }
            t
        }
    };
    Sink::new(a.output.out, a.output.force).emit(&text)
}
