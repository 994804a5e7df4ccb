//! `piezogrip identify plant` and `identify rate-sensor`.

use crate::args::{DataArgs, IdentifyCommand, IdentifyPlantArgs, IdentifySensorArgs, finite};
use crate::error::{CliError, Result, usage, usage_msg};
use crate::output::{Format, Sink, json};
use piezogrip_ident::{
    Column, CsvOptions, Method, PlantFitOptions, SensorFitOptions, Series, StepOptions, StepRecord,
    fit_plant, fit_rate_sensor, read_csv,
};
use piezogrip_plot::{LinePlot, LineStyle, Panel, Trace};
use std::path::Path;

pub fn run(c: IdentifyCommand) -> Result<()> {
    match c {
        IdentifyCommand::Plant(a) => plant(a),
        IdentifyCommand::RateSensor(a) => sensor(a),
    }
}

fn column(flag: &str, v: &str) -> Result<Column> {
    Column::parse(v).map_err(usage(format!("{flag} '{v}'")))
}

fn csv_options(
    d: &DataArgs,
    input: Option<&str>,
    input_unit: Option<String>,
) -> Result<CsvOptions> {
    Ok(CsvOptions {
        time: column("--time-col", &d.time_col)?,
        input: input.map(|c| column("--input-col", c)).transpose()?,
        output: column("--output-col", &d.output_col)?,
        time_unit: d.time_unit.clone(),
        input_unit,
        output_unit: d.output_unit.clone(),
        ..CsvOptions::default()
    })
}

/// Reads and parses a data file; every problem is a usage error naming the file and the line.
fn read(path: &Path, opts: &CsvOptions) -> Result<piezogrip_ident::Record> {
    let f = crate::input::reader("--data", path, crate::input::MAX_RECORD_FILE)?;
    read_csv(std::io::BufReader::new(f), opts).map_err(usage(format!("{}", path.display())))
}

/// Fit errors about the data are usage errors; a solver that fails is a failure.
fn fit_error(e: piezogrip_ident::Error) -> CliError {
    let msg = e.to_string();
    if msg.contains("did not converge") || msg.contains("solver") {
        CliError::Failure(anyhow::Error::new(e))
    } else {
        CliError::Usage(anyhow::Error::new(e))
    }
}

/// Writes a fit report: the summary as text or JSON, or the whole report (with its series) as
/// JSON when `series` is asked for.
fn emit<R: serde::Serialize, S: serde::Serialize + std::fmt::Display>(
    out: &crate::args::OutputArgs,
    series: bool,
    report: &R,
    summary: &S,
) -> Result<()> {
    let text = match out.format {
        Format::Json | Format::Csv => {
            if series {
                json(report)?
            } else {
                json(summary)?
            }
        }
        Format::Text => format!("{summary}\n"),
    };
    Sink::new(out.out.clone(), out.force).emit(&text)
}

fn fit_figure(title: &str, series: &[Series]) -> piezogrip_plot::Figure {
    let mut data = Panel::new("Signal (V)");
    let mut resid = Panel::new("Residual (V)");
    for (i, s) in series.iter().enumerate() {
        let tag = if series.len() > 1 {
            format!(" {}", i + 1)
        } else {
            String::new()
        };
        data = data
            .trace(
                Trace::new(format!("data{tag}"), s.time.clone(), s.data.clone())
                    .style(LineStyle::Points),
            )
            .trace(Trace::new(
                format!("model{tag}"),
                s.time.clone(),
                s.model.clone(),
            ));
        resid = resid.trace(Trace::new(
            format!("residual{tag}"),
            s.time.clone(),
            s.residual.clone(),
        ));
    }
    LinePlot::new(title, "Time (s)")
        .panel(data)
        .panel(resid.h_line(piezogrip_plot::RefLine::new(0.0, "")))
        .into()
}

fn plant(a: IdentifyPlantArgs) -> Result<()> {
    let method: Method = a.method.into();
    if a.input_col.is_none() && a.amplitude.is_none() {
        return Err(usage_msg(
            "give --input-col (the drive-voltage column) or --amplitude",
        ));
    }
    let csv = csv_options(&a.columns, a.input_col.as_deref(), a.input_unit.clone())?;
    let step = StepOptions {
        amplitude: a.amplitude.map(|v| finite("--amplitude", v)).transpose()?,
        trigger_time: a
            .trigger_time
            .map(|v| finite("--trigger-time", v))
            .transpose()?,
        ..StepOptions::default()
    };
    let mut records = Vec::new();
    for path in &a.data {
        let rec = read(path, &csv)?;
        records.push(
            StepRecord::from_record(&rec, &step).map_err(usage(format!("{}", path.display())))?,
        );
    }
    let opts = PlantFitOptions {
        zeros: a.zeros,
        poles: a.poles,
        method,
        critical_gain: a
            .critical_gain
            .map(|v| finite("--critical-gain", v))
            .transpose()?,
        until_saturation: a.until_saturation,
        impose_critical_gain: !a.free_critical_gain,
        ..PlantFitOptions::default()
    };
    let report = fit_plant(&records, &opts).map_err(fit_error)?;
    if let Some(path) = &a.plot.plot {
        let fig = fit_figure(
            &format!("Plant fit ({method}): data, model and residuals"),
            &report.series,
        );
        crate::cmd::show::plot_to(path, &fig, a.output.force)?;
    }
    emit(&a.output, a.series, &report, report.summary())
}

fn sensor(a: IdentifySensorArgs) -> Result<()> {
    let csv = csv_options(&a.columns, None, None)?;
    let rec = read(&a.data, &csv)?;
    let opts = SensorFitOptions {
        second_mode: a.second_mode,
        window: a.window.map(|v| finite("--window", v)).transpose()?,
        ..SensorFitOptions::default()
    };
    let report = fit_rate_sensor(&rec, &opts).map_err(fit_error)?;
    if let Some(path) = &a.plot.plot {
        let fig = fit_figure(
            "Rate-sensor fit: pencil-break record and model",
            std::slice::from_ref(&report.series),
        );
        crate::cmd::show::plot_to(path, &fig, a.output.force)?;
    }
    emit(&a.output, a.series, &report, report.summary())
}
