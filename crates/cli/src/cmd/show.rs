//! `piezogrip figures`, `piezogrip report`, and the `--plot` flag of the other commands.

use crate::args::{FiguresArgs, ReportArgs};
use crate::error::{CliError, Result, failure, usage, usage_msg};
use crate::output::write_atomic;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use piezogrip_plot::{Figure, Format, Size, render};
use piezogrip_report::{FigureOptions, figure_set};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// A progress bar on standard error when it is a terminal; otherwise (a log, CI) a line on
/// standard error every [`LOG_EVERY`] while the work lasts, so a long run is never silent.
pub fn progress(len: u64, what: &str) -> ProgressBar {
    let pb = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr())
    } else {
        let pb = ProgressBar::hidden();
        pb.set_length(len);
        let watch = pb.downgrade();
        let what = what.to_string();
        let every = log_every();
        std::thread::spawn(move || {
            let start = std::time::Instant::now();
            loop {
                std::thread::sleep(every);
                let Some(pb) = watch.upgrade() else { break };
                if pb.is_finished() {
                    break;
                }
                crate::output::note(format_args!(
                    "{what}: {}/{} after {:.0} s",
                    pb.position(),
                    pb.length().unwrap_or(0),
                    start.elapsed().as_secs_f64()
                ));
            }
        });
        pb
    };
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message(what.to_string());
    pb
}

/// How often progress is logged when standard error is not a terminal.
pub const LOG_EVERY: std::time::Duration = std::time::Duration::from_secs(5);

/// [`LOG_EVERY`], or `PIEZOGRIP_PROGRESS_EVERY` seconds when that is set to a number in
/// [0.05, 3600] (tests, or a log that wants more or fewer lines).
fn log_every() -> std::time::Duration {
    std::env::var("PIEZOGRIP_PROGRESS_EVERY")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|s| (0.05..=3600.0).contains(s))
        .map_or(LOG_EVERY, std::time::Duration::from_secs_f64)
}

/// Draws `figure` into `path` (format from the extension), atomically.
pub fn plot_to(path: &Path, figure: &Figure, overwrite: bool) -> Result<()> {
    let format = Format::from_path(path).map_err(usage(format!("--plot {}", path.display())))?;
    let bytes =
        render(figure, format, Size::default()).map_err(failure("cannot draw the figure"))?;
    write_atomic(path, &bytes, overwrite)
}

/// Checks that `dir` (given with `--out`) is a folder, or can be made one: it exists and is a
/// folder, or it is missing and its parent is a folder. Nothing is created yet.
fn check_dir(dir: &Path) -> Result<()> {
    let shown = dir.display();
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(usage_msg(format!(
            "--out {shown} exists and is not a folder"
        ))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let parent = match dir.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            match std::fs::metadata(&parent) {
                Ok(m) if m.is_dir() => Ok(()),
                Ok(_) => Err(usage_msg(format!(
                    "--out {shown}: {} is not a folder",
                    parent.display()
                ))),
                Err(_) => Err(usage_msg(format!(
                    "--out {shown}: the folder {} does not exist (only one level is created)",
                    parent.display()
                ))),
            }
        }
        Err(e) => Err(usage_msg(format!("--out {shown}: cannot inspect it: {e}"))),
    }
}

/// Makes `dir` (one level) once everything is computed and checked.
fn make_dir(dir: &Path) -> Result<()> {
    if !dir.is_dir() {
        std::fs::create_dir(dir).map_err(failure(format!(
            "cannot create the folder {}",
            dir.display()
        )))?;
    }
    Ok(())
}

/// Refuses to start when any target exists (unless `force`) or is not a regular file, so nothing
/// is half-written.
fn check_targets(paths: &[PathBuf], force: bool) -> Result<()> {
    let existing: Vec<String> = paths
        .iter()
        .filter(|p| std::fs::symlink_metadata(p).is_ok_and(|m| m.is_file()))
        .map(|p| p.display().to_string())
        .collect();
    if !force && !existing.is_empty() {
        return Err(usage_msg(format!(
            "{} already exist{} (pass --force to replace): {}",
            existing.len(),
            if existing.len() == 1 { "s" } else { "" },
            existing.join(", ")
        )));
    }
    for p in paths
        .iter()
        .filter(|p| std::fs::symlink_metadata(p).is_ok())
    {
        crate::output::check_target("--out", p, true)?;
    }
    Ok(())
}

fn options(
    models: &crate::args::ModelArgs,
    gripper: &Option<(String, Box<piezogrip_plant::Apparatus>)>,
    gains: Option<(f64, f64)>,
    firmware: &Option<(f64, Box<piezogrip_firmware::GraspConfig>)>,
) -> Result<FigureOptions> {
    let (plant, rate_sensor) = models.models()?;
    let mut o = FigureOptions {
        plant,
        rate_sensor,
        ..FigureOptions::default()
    };
    // A gripper file's apparatus and name; without one, the thesis's.
    if let Some((name, apparatus)) = gripper {
        o.apparatus = Some((**apparatus).clone());
        o.gripper = Some(name.clone());
    }
    if let Some((gain, rate_gain)) = gains {
        o.gains = piezogrip_thesis::Gains { gain, rate_gain };
    }
    if let Some((hz, config)) = firmware {
        o.device = piezogrip_virtual::accuracy::DeviceConfig::from_firmware_config(*hz, config);
    }
    Ok(o)
}

pub fn figures_cmd(a: FiguresArgs) -> Result<()> {
    let opts = options(&a.models, &a.gripper, a.gains, &a.firmware)?;
    check_dir(&a.out)?;
    let pb = progress(8, "computing figures");
    let set =
        figure_set(&opts, &|done, _| pb.set_position(done as u64)).map_err(failure("figures"))?;
    pb.finish_and_clear();
    let figs = set.figures;
    // A figure that cannot be computed or drawn for these models is named with its reason; the
    // rest are written.
    let mut unavailable: Vec<String> = set.unavailable.iter().map(|u| u.to_string()).collect();
    let mut formats = vec![Format::Svg];
    if a.png {
        formats.push(Format::Png);
    }
    // Render everything before writing anything.
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    let pb = progress(figs.len() as u64, "drawing");
    for f in &figs {
        let rendered: std::result::Result<Vec<_>, String> = formats
            .iter()
            .map(|&fmt| {
                render(&f.figure, fmt, Size::default())
                    .map(|bytes| (a.out.join(format!("{}.{}", f.name, fmt.extension())), bytes))
                    .map_err(|e| format!("{}: not available: cannot draw it: {e}", f.name))
            })
            .collect();
        match rendered {
            Ok(r) => files.extend(r),
            Err(why) => unavailable.push(why),
        }
        pb.inc(1);
    }
    pb.finish_and_clear();
    if files.is_empty() {
        return Err(CliError::Failure(anyhow::anyhow!(
            "no figure can be computed for these models: {}",
            unavailable.join("; ")
        )));
    }
    let targets: Vec<PathBuf> = files.iter().map(|(p, _)| p.clone()).collect();
    check_targets(&targets, a.force)?;
    make_dir(&a.out)?;
    for (path, bytes) in &files {
        write_atomic(path, bytes, true)?;
    }
    for u in &unavailable {
        crate::output::note(u);
    }
    crate::output::note(format_args!(
        "{} files written to {}{}",
        files.len(),
        a.out.display(),
        if unavailable.is_empty() {
            String::new()
        } else {
            format!("; {} figure(s) not available (above)", unavailable.len())
        }
    ));
    Ok(())
}

pub fn report_cmd(a: ReportArgs) -> Result<()> {
    let opts = options(&a.models, &a.gripper, a.gains, &a.firmware)?;
    check_dir(&a.out)?;
    let target = a.out.join("report.html");
    check_targets(std::slice::from_ref(&target), a.force)?;
    let pb = progress(8, "computing the report");
    let html = piezogrip_report::document(&opts, &|done, _| pb.set_position(done as u64))
        .map_err(failure("report"))?;
    pb.finish_and_clear();
    make_dir(&a.out)?;
    write_atomic(&target, html.as_bytes(), true)?;
    crate::output::note(format_args!("report written to {}", target.display()));
    Ok(())
}
