//! `piezogrip identify plant` and `identify rate-sensor`.

use crate::args::{DataArgs, IdentifyCommand, IdentifyPlantArgs, IdentifySensorArgs, finite};
use crate::error::{CliError, Result, usage, usage_msg};
use crate::output::{Format, Sink, json};
use piezogrip_ident::{
    Column, CsvOptions, Method, PlantFitOptions, SensorFitOptions, Series, StepOptions, StepRecord,
    fit_plant, fit_rate_sensor_with_progress, read_csv,
};
use piezogrip_plot::{Curve, LinePlot, LineStyle, Panel};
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
                Curve::new(format!("data{tag}"), s.time.clone(), s.data.clone())
                    .style(LineStyle::Points),
            )
            .trace(Curve::new(
                format!("model{tag}"),
                s.time.clone(),
                s.model.clone(),
            ));
        resid = resid.trace(Curve::new(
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
    emit(&a.output, a.series, &report, report.summary())?;
    if let Some(target) = a.write.target()? {
        let section = |rate_sensor| model_section(&a, report.summary(), rate_sensor);
        let section = section_with_file_sensor(&target, section)?;
        crate::cmd::gripper::write_into(&target, "the fitted G(s) into [model]", |t| {
            piezogrip_gripper::write::set_model(t, &section, a.output.force)
        })?;
    }
    Ok(())
}

/// The `[model]` a plant fit gives: G(s) with its standard errors and provenance; R(s) is the
/// target file's (a plant fit says nothing about it).
fn model_section(
    a: &IdentifyPlantArgs,
    s: &piezogrip_ident::PlantSummary,
    rate_sensor: piezogrip_gripper::TfText,
) -> Result<piezogrip_gripper::ModelSection> {
    use piezogrip_gripper::StdError;
    let g = s
        .transfer_function()
        .map_err(crate::error::failure("the fitted model"))?;
    let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let se = &s.std_errors;
    let skip = se.poles.len().saturating_sub(s.model.b.len());
    let errors = [
        ("plant_gain".to_string(), StdError::One(nan(se.gain))),
        (
            "plant_zeros".to_string(),
            StdError::Many(se.zeros.iter().map(|x| nan(*x)).collect()),
        ),
        (
            "plant_poles".to_string(),
            StdError::Many(se.poles.iter().skip(skip).map(|x| nan(*x)).collect()),
        ),
    ];
    let files: Vec<String> = a.data.iter().map(|p| p.display().to_string()).collect();
    // Valid from 2π over the longest fitted stretch to the fastest fitted pole or zero.
    let longest = s
        .records
        .iter()
        .map(|r| r.fit_end_time - r.trigger_time)
        .fold(0.0f64, f64::max);
    let fastest = s
        .model
        .a
        .iter()
        .chain(&s.model.b)
        .copied()
        .fold(0.0f64, f64::max);
    let band = (longest > 0.0)
        .then(|| (std::f64::consts::TAU / longest, fastest))
        .filter(|(from, to)| to > from);
    Ok(piezogrip_gripper::ModelSection {
        source: format!(
            "identified from {} ({} fit, {} zero(s), {} pole(s); NRMSE {:.2} %)",
            files.join(", "),
            a.method.name(),
            s.model.a.len(),
            s.model.b.len() + 1,
            100.0 * s.fit.nrmse
        ),
        plant: piezogrip_gripper::model::expr(&g),
        rate_sensor,
        standard_errors: Some(errors.into_iter().collect()),
        // No band when the fit's fastest pole is below what the record's length resolves (the
        // model then claims nothing over any range).
        valid_from: band.map(|b| b.0),
        valid_to: band.map(|b| b.1),
        written_hash: None,
    })
}

/// Builds the section with the rate sensor now in the target gripper file.
fn section_with_file_sensor(
    target: &std::path::Path,
    build: impl FnOnce(piezogrip_gripper::TfText) -> Result<piezogrip_gripper::ModelSection>,
) -> Result<piezogrip_gripper::ModelSection> {
    let (_, g) = crate::cmd::gripper::read("--write", target)?;
    build(g.model.section.rate_sensor.clone())
}

fn sensor(a: IdentifySensorArgs) -> Result<()> {
    let csv = csv_options(&a.columns, None, None)?;
    let rec = read(&a.data, &csv)?;
    let opts = SensorFitOptions {
        second_mode: a.second_mode,
        window: a.window.map(|v| finite("--window", v)).transpose()?,
        ..SensorFitOptions::default()
    };
    // A long record (millions of samples) takes minutes: say how far the fit is.
    let pb = crate::cmd::show::progress(0, "fitting the rate sensor");
    let report = fit_rate_sensor_with_progress(&rec, &opts, &|d, n| {
        pb.set_length(n);
        pb.set_position(d);
    });
    pb.finish_and_clear();
    let report = report.map_err(fit_error)?;
    if let Some(path) = &a.plot.plot {
        let fig = fit_figure(
            "Rate-sensor fit: pencil-break record and model",
            std::slice::from_ref(&report.series),
        );
        crate::cmd::show::plot_to(path, &fig, a.output.force)?;
    }
    emit(&a.output, a.series, &report, report.summary())?;
    if let Some(target) = a.write.target()? {
        let (_, g) = crate::cmd::gripper::read("--write", &target)?;
        let section = sensor_section(&a, report.summary(), g.model.section)?;
        crate::cmd::gripper::write_into(&target, "the fitted R(s) into [model]", |t| {
            piezogrip_gripper::write::set_model(t, &section, a.output.force)
        })?;
    }
    Ok(())
}

/// The `[model]` a rate-sensor fit gives: the file's section with R(s) (the main mode) replaced,
/// its standard errors added beside the plant's, and the provenance of both parts; the plant,
/// its standard errors and its validity band are kept (a sensor fit says nothing about them).
fn sensor_section(
    a: &IdentifySensorArgs,
    s: &piezogrip_ident::SensorSummary,
    mut section: piezogrip_gripper::ModelSection,
) -> Result<piezogrip_gripper::ModelSection> {
    use piezogrip_gripper::StdError;
    let r = piezogrip_lti::TransferFunction::from_descending(&s.num, &s.den)
        .map_err(crate::error::failure("the fitted rate sensor"))?;
    let nan = |x: Option<f64>| StdError::One(x.unwrap_or(f64::NAN));
    let mut errors = section.standard_errors.take().unwrap_or_default();
    errors.retain(|k, _| !k.starts_with("rate_sensor_"));
    errors.insert(
        "rate_sensor_natural_frequency".into(),
        nan(s.std_errors.natural_frequency),
    );
    errors.insert(
        "rate_sensor_damping_ratio".into(),
        nan(s.std_errors.damping_ratio),
    );
    errors.insert("rate_sensor_gain".into(), nan(s.std_errors.gain));
    // The plant's provenance is what the source said before any earlier sensor fit.
    let plant_source = section
        .source
        .split_once("; R(s) ")
        .map_or(section.source.as_str(), |(p, _)| p)
        .to_string();
    section.source = format!(
        "{plant_source}; R(s) identified from {} (pencil-break fit{}, ωn = {:.4e} rad/s, ζ = {:.4}; NRMSE {:.2} %)",
        a.data.display(),
        if a.second_mode {
            ", two modes; the main one written"
        } else {
            ""
        },
        s.natural_frequency,
        s.damping_ratio,
        100.0 * s.fit.nrmse
    );
    section.rate_sensor = piezogrip_gripper::model::expr(&r);
    section.standard_errors = Some(errors);
    section.written_hash = None;
    Ok(section)
}
