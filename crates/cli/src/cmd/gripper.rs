//! The gripper file on the command line: `--gripper FILE` (every command's defaults), `init`,
//! `linearize`, `firmware-config`, and `--write` (results written back into the file).

use crate::args::{Command, DeviceArgs, DeviceCommand, IdentifyCommand, OutputArgs, finite};
use crate::error::{Result, failure, usage, usage_msg};
use crate::output::{Format, Sink, json, write_atomic};
use clap::{Args, ValueEnum};
use piezogrip_gripper::Gripper;
use piezogrip_gripper::linearize::{Options, Parts};
use std::path::{Path, PathBuf};

/// `init`.
#[derive(Debug, Args)]
pub struct InitArgs {
    /// Where to write the gripper file (atomically).
    #[arg(long, value_name = "FILE", default_value = "gripper.toml")]
    pub out: PathBuf,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// What `linearize` runs its tests on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PartsFlag {
    /// The apparatus as it is (PWM, dead zone, friction, backlash, stiffening contact, noise).
    Full,
    /// Its linear parts only (what eq. (3) assumes).
    Linear,
}

/// `linearize`.
#[derive(Debug, Args)]
pub struct LinearizeArgs {
    /// Operating force (N).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 2.7,
        allow_hyphen_values = true
    )]
    pub at: f64,
    /// Drive step amplitude (V). Default: 1.5× the drive's dead zone (brush + switch drop).
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    pub amplitude: Option<f64>,
    /// Longest record after each step (s).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.3,
        allow_hyphen_values = true
    )]
    pub duration: f64,
    /// The full apparatus or its linear parts.
    #[arg(long, value_enum, default_value_t = PartsFlag::Full)]
    pub parts: PartsFlag,
    /// The noise seed.
    #[command(flatten)]
    pub noise: crate::args::SeedArgs,
    /// The apparatus.
    #[command(flatten)]
    pub apparatus: crate::args::ApparatusFileArgs,
    /// Write the result into a gripper file's [model].
    #[command(flatten)]
    pub write: WriteArgs,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `firmware-config --format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ConfigFormat {
    /// A Rust source file with `CONTROLLER: ControllerConfig` and `GRASP: GraspConfig` consts.
    Rust,
    /// The [controller] section as JSON (the file's keys, SI units).
    Json,
    /// The [controller] section as TOML.
    Toml,
}

/// `firmware-config`.
#[derive(Debug, Args)]
pub struct FirmwareConfigArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t = ConfigFormat::Rust)]
    pub format: ConfigFormat,
    /// Write to this file (atomically) instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// `--write [FILE]`, shared by the commands that write a result into a gripper file.
#[derive(Debug, Args, Clone, Default)]
pub struct WriteArgs {
    /// Write the result into this gripper file (atomically, keeping every other byte); without a
    /// value, into the --gripper file. Refuses a section edited by hand since the last write
    /// unless --force.
    #[arg(id = "write", long = "write", value_name = "GRIPPER.toml")]
    pub path: Option<Option<PathBuf>>,
    /// The --gripper file, set before the command runs.
    #[arg(skip)]
    pub gripper: Option<PathBuf>,
}

impl WriteArgs {
    /// The file to write into, if any.
    pub fn target(&self) -> Result<Option<PathBuf>> {
        match &self.path {
            None => Ok(None),
            Some(None) => match &self.gripper {
                Some(g) => Ok(Some(g.clone())),
                None => Err(usage_msg(
                    "--write without a file needs --gripper FILE (or give --write FILE)",
                )),
            },
            Some(Some(p)) => Ok(Some(p.clone())),
        }
    }
}

/// The gripper in use: the --gripper file, or the embedded Rhino XR-1.
pub struct Loaded {
    /// The file, when one was given.
    pub path: Option<PathBuf>,
    /// The checked gripper.
    pub gripper: Gripper,
}

/// Reads and checks a gripper file for `flag`; an error names the file, line and column.
pub fn read(flag: &str, path: &Path) -> Result<(String, Gripper)> {
    let text = crate::input::read_text(flag, path, piezogrip_gripper::MAX_FILE_BYTES as u64)?;
    let g = Gripper::parse(&text).map_err(usage(format!("{flag} {}", path.display())))?;
    Ok((text, g))
}

/// Loads `--gripper`, or the default.
pub fn load(path: Option<&Path>) -> Result<Loaded> {
    match path {
        None => Ok(Loaded {
            path: None,
            gripper: Gripper::rhino_xr1(),
        }),
        Some(p) => Ok(Loaded {
            path: Some(p.to_path_buf()),
            gripper: read("--gripper", p)?.1,
        }),
    }
}

/// Puts the gripper's defaults into the command's shared flag groups: G(s) and R(s) into
/// `ModelArgs`, (K, ℓ) into `LoopArgs`, the rig into `ApparatusFileArgs`, the file into
/// `WriteArgs`. Flags the user gave still win (each group resolves flag → gripper → thesis).
/// A command that cannot use a gripper file refuses one rather than ignore it.
pub fn apply(command: &mut Command, l: &Loaded) -> Result<()> {
    let g = &l.gripper;
    let models = Some((g.model.plant.clone(), g.model.rate_sensor.clone()));
    let gains = Some(g.gains());
    let law = Some(g.controller.law);
    let rig = Some(Box::new(g.apparatus.clone()));
    match command {
        Command::Reproduce(a) => a.models.gripper = models,
        Command::Step(a) => {
            a.system.models.gripper = models;
            a.system.loop_kind.default_gains = gains;
            a.system.loop_kind.default_kind = law;
        }
        Command::Margins(a) => {
            a.system.models.gripper = models;
            a.system.loop_kind.default_gains = gains;
            a.system.loop_kind.default_kind = law;
        }
        Command::Rlocus(a) => {
            a.models.gripper = models;
            a.loop_kind.default_gains = gains;
            a.loop_kind.default_kind = law;
        }
        Command::Tune(a) => {
            a.models.gripper = models;
            a.loop_kind.default_gains = gains;
            a.loop_kind.default_kind = law;
            a.rig.apparatus.gripper = rig;
            a.write.gripper = l.path.clone();
        }
        Command::Sweep(a) => {
            a.models.gripper = models;
            a.loop_kind.default_gains = gains;
            a.loop_kind.default_kind = law;
            a.rig.apparatus.gripper = rig;
        }
        Command::Simulate(a) => {
            a.loop_kind.default_gains = gains;
            a.loop_kind.default_kind = law;
            a.apparatus.gripper = rig;
            if l.path.is_some() {
                a.firmware = Some((g.controller.sample_rate, Box::new(g.firmware)));
            }
        }
        Command::Experiments(a) => a.apparatus.gripper = rig,
        Command::Digital(a) => {
            a.loop_kind.default_gains = gains;
            a.loop_kind.default_kind = law;
            a.apparatus.gripper = rig;
        }
        Command::Pil(a) => {
            a.loop_kind.default_gains = gains;
            a.loop_kind.default_kind = law;
            a.apparatus.gripper = rig;
        }
        Command::Identify(IdentifyCommand::Plant(a)) => a.write.gripper = l.path.clone(),
        Command::Linearize(a) => {
            a.apparatus.gripper = rig;
            a.write.gripper = l.path.clone();
        }
        Command::Figures(a) => {
            a.models.gripper = models;
            a.gripper = named_rig(l);
            a.gains = gains;
            if l.path.is_some() {
                a.firmware = Some((g.controller.sample_rate, Box::new(g.firmware)));
            }
        }
        Command::Report(a) => {
            a.models.gripper = models;
            a.gripper = named_rig(l);
            a.gains = gains;
            if l.path.is_some() {
                a.firmware = Some((g.controller.sample_rate, Box::new(g.firmware)));
            }
        }
        Command::Virtual(a) => {
            a.apparatus.gripper = rig;
            if l.path.is_some() {
                a.gripper_firmware = Some((g.controller.sample_rate, Box::new(g.firmware)));
            }
        }
        Command::Device(DeviceArgs {
            command: DeviceCommand::Accuracy(a),
            ..
        }) => {
            a.apparatus.gripper = rig;
            if l.path.is_some() {
                a.firmware = Some((g.controller.sample_rate, Box::new(g.firmware)));
            }
        }
        Command::Device(_) if l.path.is_some() => {
            return Err(usage_msg(
                "--gripper: this `device` command talks to a connected gripper, which carries \
                 its own configuration; the file is read by `device accuracy` and `virtual`"
                    .to_string(),
            ));
        }
        Command::Init(_) | Command::FirmwareConfig(_) => {}
        Command::Identify(IdentifyCommand::RateSensor(a)) => a.write.gripper = l.path.clone(),
        Command::Apparatus(a) => {
            a.gripper = l.path.clone().map(|p| (p, Box::new(g.apparatus.clone())));
        }
        Command::Dashboard(a) => {
            if l.path.is_some() {
                a.gripper = Some(Box::new(served(l)?));
            }
        }
        Command::Device(_) => {}
    }
    Ok(())
}

/// The file's [controller] law as the loop of the linear analyses.
/// The file's expression as the user wrote it, or the coefficients' (which parses back to them).
fn expression(text: &piezogrip_gripper::TfText, tf: &piezogrip_lti::TransferFunction) -> String {
    match text {
        piezogrip_gripper::TfText::Expr(e) => e.clone(),
        piezogrip_gripper::TfText::Coefficients { .. } => tf.to_string(),
    }
}

/// The dashboard's view of the gripper: its name, file, model and controller defaults; an error
/// names what the dashboard cannot serve.
fn served(l: &Loaded) -> Result<piezogrip_dashboard::Served> {
    let g = &l.gripper;
    let s = piezogrip_dashboard::Served {
        name: g.name().to_string(),
        file: l.path.as_ref().map(|p| p.display().to_string()),
        model_source: g.model.section.source.clone(),
        plant: expression(&g.model.section.plant, &g.model.plant),
        rate_sensor: expression(&g.model.section.rate_sensor, &g.model.rate_sensor),
        law: g.controller.law,
        gain: g.controller.gain,
        rate_gain: g.controller.rate_gain,
        sample_rate: g.controller.sample_rate,
        apparatus: g.apparatus.clone(),
    };
    s.validate().map_err(|e| {
        usage_msg(format!(
            "--gripper {}: the dashboard cannot serve it: {e}",
            l.path.as_deref().unwrap_or(Path::new("")).display()
        ))
    })?;
    Ok(s)
}

/// The file's gripper name and apparatus, for the commands that describe the gripper in words.
fn named_rig(l: &Loaded) -> Option<(String, Box<piezogrip_plant::Apparatus>)> {
    l.path.as_ref().map(|_| {
        (
            l.gripper.name().to_string(),
            Box::new(l.gripper.apparatus.clone()),
        )
    })
}

/// `init`: the template, stamped with the sections' hashes.
pub fn init(a: InitArgs, l: &Loaded) -> Result<()> {
    if l.path.is_some() {
        return Err(usage_msg(
            "init writes a new gripper file (the Rhino XR-1 template) to --out; --gripper names a \
             file to read and has no meaning here",
        ));
    }
    let text = piezogrip_gripper::write::stamp(piezogrip_gripper::TEMPLATE)
        .map_err(failure("the embedded template"))?;
    write_atomic(&a.out, text.as_bytes(), a.force)?;
    crate::output::note(format_args!(
        "wrote {} (the thesis's Rhino XR-1; edit it for your gripper, then pass --gripper {})",
        a.out.display(),
        a.out.display()
    ));
    Ok(())
}

/// `firmware-config`.
pub fn firmware_config(a: FirmwareConfigArgs, l: &Loaded) -> Result<()> {
    let g = &l.gripper;
    let text = match a.format {
        ConfigFormat::Rust => piezogrip_gripper::emit::rust(g),
        ConfigFormat::Json => piezogrip_gripper::emit::json(g),
        ConfigFormat::Toml => piezogrip_gripper::emit::toml(g),
    };
    Sink::new(a.out, a.force).emit(&text)
}

/// Writes `edit(text)` into the gripper file `path` atomically; the edit refuses hand-edited
/// sections unless `force`.
pub fn write_into(
    path: &Path,
    what: &str,
    edit: impl FnOnce(&str) -> piezogrip_gripper::Result<String>,
) -> Result<()> {
    let (text, _) = read("--write", path)?;
    let out = edit(&text).map_err(usage(format!("--write {}", path.display())))?;
    write_atomic(path, out.as_bytes(), true)?;
    crate::output::note(format_args!("wrote {what} into {}", path.display()));
    Ok(())
}

/// `x` to 4 significant digits (a fit's numbers carry no more).
fn sig(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() {
        format!("{x}")
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// `linearize`.
pub fn linearize(a: LinearizeArgs) -> Result<()> {
    let apparatus = a.apparatus.load()?;
    let target = a.write.target()?;
    let o = Options {
        force: finite("--at", a.at)?,
        amplitude: a.amplitude.map(|u| finite("--amplitude", u)).transpose()?,
        duration: finite("--duration", a.duration)?,
        parts: match a.parts {
            PartsFlag::Full => Parts::Full,
            PartsFlag::Linear => Parts::Linear,
        },
        seed: a.noise.seed,
    };
    let l = piezogrip_gripper::linearize::linearize(&apparatus, &o).map_err(|e| match e {
        piezogrip_gripper::linearize::Error::InvalidOption { .. } => {
            crate::error::CliError::Usage(anyhow::Error::new(e))
        }
        other => crate::error::CliError::Failure(anyhow::Error::new(other).context("linearize")),
    })?;
    let n = sig;
    let text = match a.output.format {
        Format::Json => json(&l)?,
        Format::Csv => {
            let mut s = String::from("parameter,value,std_error,unit\n");
            s.push_str(&format!(
                "plant_gain,{},{},V/V·s^-3\n",
                l.plant_gain[0], l.plant_gain[1]
            ));
            for (i, z) in l.plant_zeros.iter().enumerate() {
                s.push_str(&format!("plant_zero_{},{},{},rad/s\n", i + 1, z[0], z[1]));
            }
            for (i, p) in l.plant_poles.iter().enumerate() {
                s.push_str(&format!("plant_pole_{},{},{},rad/s\n", i + 1, p[0], p[1]));
            }
            s.push_str(&format!(
                "rate_slope,{},{},s\n",
                l.rate_slope[0], l.rate_slope[1]
            ));
            s
        }
        Format::Text => {
            let mut s = format!(
                "Linearised at {} N on {} (±{} V drive steps, {} s records)\n",
                n(l.force),
                match l.parts {
                    Parts::Full => "the full apparatus",
                    Parts::Linear => "the apparatus's linear parts",
                },
                n(l.amplitude),
                n(l.duration)
            );
            s.push_str(&format!("G(s) = {}\n", l.plant));
            s.push_str(&format!(
                "  gain k = {} ± {}\n",
                n(l.plant_gain[0]),
                n(l.plant_gain[1])
            ));
            for z in &l.plant_zeros {
                s.push_str(&format!("  zero at −{} ± {} rad/s\n", n(z[0]), n(z[1])));
            }
            s.push_str("  pole at 0 (integrator)\n");
            for p in &l.plant_poles {
                s.push_str(&format!("  pole at −{} ± {} rad/s\n", n(p[0]), n(p[1])));
            }
            s.push_str(&format!(
                "  fit NRMSE: closing {:.2} %, opening {:.2} %\n",
                100.0 * l.nrmse[0],
                100.0 * l.nrmse[1]
            ));
            s.push_str(&format!("R(s) = {}\n", l.rate_sensor));
            s.push_str(&format!(
                "  low-frequency slope {} ± {} s; film mode ω = {} rad/s, ζ = {} from [apparatus.pvdf]\n",
                n(l.rate_slope[0]),
                n(l.rate_slope[1]),
                n(l.film_mode[0]),
                n(l.film_mode[1])
            ));
            s.push_str(&format!(
                "valid from {} to {} rad/s\n",
                n(l.valid_from),
                n(l.valid_to)
            ));
            for w in &l.warnings {
                s.push_str(&format!("warning: {w}\n"));
            }
            s
        }
    };
    Sink::new(a.output.out, a.output.force).emit(&text)?;
    if let Some(path) = target {
        let section = l.model_section();
        write_into(&path, "[model]", |t| {
            piezogrip_gripper::write::set_model(t, &section, a.output.force)
        })?;
    }
    Ok(())
}
