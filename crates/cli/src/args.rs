//! Command-line flags, parsed into domain objects in one place.

use crate::error::{Result, usage, usage_msg};
use crate::output::Format;
use clap::{Args, Parser, Subcommand, ValueEnum};
use piezogrip_lti::TransferFunction;
use piezogrip_thesis::{ForceLoop, LoopKind};
use std::path::PathBuf;

/// Force control of a robot gripper with PVDF rate-of-force feedback: the thesis's models,
/// analysed, simulated, tuned and identified.
#[derive(Debug, Parser)]
#[command(name = "piezogrip", version, about, long_about = None)]
pub struct Cli {
    /// The gripper file (`piezogrip init` writes one): its [apparatus], [model] and [controller]
    /// are every command's defaults — K and ℓ from [controller], G(s) and R(s) from [model], the
    /// rig from [apparatus]; --gain, --rate-gain, --plant, --rate-sensor and --apparatus still
    /// override. Default: the embedded Rhino XR-1 of the thesis.
    #[arg(long, global = true, value_name = "FILE")]
    pub gripper: Option<PathBuf>,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Recompute every quantitative claim of the thesis's §4.1 (and §3.1, the abstract) from its
    /// printed models, beside the thesis's numbers.
    Reproduce(ReproduceArgs),
    /// Closed-loop step response of the force loop, with its step metrics.
    Step(StepArgs),
    /// Gain and phase margins, the critical gain and the Routh–Hurwitz table.
    Margins(MarginsArgs),
    /// Root locus of the force loop against the feedforward gain K.
    Rlocus(RlocusArgs),
    /// Find the gains (K, ℓ) with the fastest force step under constraints (default: no
    /// overshoot), and the best proportional-only gain beside them.
    Tune(TuneArgs),
    /// Step metrics at every point of a (K, ℓ) grid, as CSV.
    Sweep(SweepArgs),
    /// Run the simulated apparatus (Chapters II–III as physics) through one of the thesis's
    /// experiments.
    Simulate(SimulateArgs),
    /// The §4.2 table: each experimental claim of the thesis beside what the simulator gives.
    Experiments(ExperimentsArgs),
    /// The firmware's digital controller against the analog PD of Figure 1 over sample rates
    /// (software in the loop).
    Digital(DigitalArgs),
    /// Write the default apparatus (the Rhino XR-1) as TOML for editing, or check a file.
    Apparatus(ApparatusArgs),
    /// Write a gripper file — the thesis's Rhino XR-1, every field commented — to edit for yours.
    Init(crate::cmd::gripper::InitArgs),
    /// G(s) and R(s) of the simulated apparatus around an operating force, from small-signal
    /// tests on the simulator, with the fit's standard errors and its frequency range.
    Linearize(crate::cmd::gripper::LinearizeArgs),
    /// The gripper file's [controller] as the firmware's ControllerConfig (Rust const, JSON, TOML).
    FirmwareConfig(crate::cmd::gripper::FirmwareConfigArgs),
    /// Fit models to measured step responses, as Chapter III did by hand.
    #[command(subcommand)]
    Identify(IdentifyCommand),
    /// Write every figure of the thesis that carries data (SVG, and PNG with --png).
    Figures(FiguresArgs),
    /// Write one self-contained HTML report: tables, tuned gains and every figure.
    Report(ReportArgs),
    /// Serve the local interactive dashboard on 127.0.0.1 (Ctrl-C to stop).
    Dashboard(DashboardArgs),
    /// Processor in the loop: the firmware image on QEMU's Cortex-M4F (mps2-an386) in lock step
    /// with the simulated apparatus (build the image with `bash .ci/cross.sh`).
    Pil(PilArgs),
    /// A virtual gripper: the device link served over TCP by the host-built firmware (or, with
    /// --pil, the firmware image on QEMU's Cortex-M4F) driving the simulated apparatus (Ctrl-C
    /// to stop).
    Virtual(VirtualArgs),
    /// Command a gripper over its device link (TCP or serial): grasp, release, status, monitor,
    /// a JSON-lines GripperCommand interface, and the force-accuracy table.
    Device(DeviceArgs),
}

/// `pil`.
#[derive(Debug, Args)]
pub struct PilArgs {
    /// Scenario: force-step, impact or grasp.
    #[arg(long)]
    pub scenario: String,
    /// Controller sample rate (Hz).
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 1000.0,
        allow_hyphen_values = true
    )]
    pub sample_rate: f64,
    /// The apparatus.
    #[command(flatten)]
    pub apparatus: ApparatusFileArgs,
    /// The gains.
    #[command(flatten)]
    pub gains: GainArgs,
    /// Loop architecture.
    #[command(flatten)]
    pub loop_kind: LoopArgs,
    /// Duration (s).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Grasp: target force (N).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 2.7,
        allow_hyphen_values = true
    )]
    pub target: f64,
    /// The noise seed.
    #[command(flatten)]
    pub noise: SeedArgs,
    /// The firmware image (ELF); default the one `bash .ci/cross.sh` builds.
    #[arg(long, value_name = "ELF")]
    pub image: Option<PathBuf>,
    /// The emulator.
    #[arg(long, value_name = "PROGRAM", default_value = "qemu-system-arm")]
    pub qemu: PathBuf,
    /// Count instructions (QEMU -icount shift=0) and report instructions per update.
    #[arg(long)]
    pub icount: bool,
    /// Seconds to wait for any answer from the emulated processor before reporting it hung.
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub timeout: f64,
    /// Also run the same scenario in software (SIL) and report whether the traces are identical.
    #[arg(long)]
    pub compare: bool,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `dashboard`.
#[derive(Debug, Args)]
pub struct DashboardArgs {
    /// Port on 127.0.0.1 (0 picks a free one).
    #[arg(long, default_value_t = 8470)]
    pub port: u16,
    /// The --gripper file's gripper, set before the command runs (default the thesis's).
    #[arg(skip)]
    pub gripper: Option<Box<piezogrip_dashboard::Served>>,
}

/// The controller of a simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerFlag {
    /// The analog PD of Figure 1 or Figure 23, continuous.
    Analog,
    /// The firmware's digital controller at `--sample-rate` (software in the loop).
    Digital,
}

/// The power stage of a simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PowerStageFlag {
    /// The PWM stage of §2.4 (200 Hz, dispatcher, H-bridge).
    Pwm,
    /// The continuous amplifier of Fig. 15.
    Linear,
}

/// The `--scenario` of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScenarioFlag {
    /// Figs. 16–17: the motor's speed against a DC drive voltage, in free air.
    DcResponse,
    /// Fig. 18: an open-loop voltage step onto the object.
    OpenLoopStep,
    /// Figs. 27–28: the 0.45 → 2.7 N force step in contact.
    ForceStep,
    /// Fig. 29: closing from wide open onto the object.
    Impact,
    /// The firmware's grasp sequencer from wide open to release.
    Grasp,
    /// Beyond the thesis (§5.2.2): grasp an object, lift it, hold it, put it down, with the
    /// film's shear channel and the firmware's slip detector and reflex.
    Lift,
    /// Beyond the thesis: lifted, then a tangential pull rising until the object slips.
    Pull,
}

impl ScenarioFlag {
    /// The simulator's scenario; `None` for the grasp, which the firmware's sequencer runs.
    pub fn scenario(self) -> Option<piezogrip_sim::Scenario> {
        use piezogrip_sim::Scenario;
        match self {
            ScenarioFlag::DcResponse => Some(Scenario::DcResponse),
            ScenarioFlag::OpenLoopStep => Some(Scenario::OpenLoopStep),
            ScenarioFlag::ForceStep => Some(Scenario::ForceStep),
            ScenarioFlag::Impact => Some(Scenario::Impact),
            ScenarioFlag::Grasp | ScenarioFlag::Lift | ScenarioFlag::Pull => None,
        }
    }

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioFlag::Grasp => "grasp",
            ScenarioFlag::Lift => "lift",
            ScenarioFlag::Pull => "pull",
            other => other.scenario().map_or("?", |s| s.name()),
        }
    }
}

/// `simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario.
    #[arg(long, value_enum)]
    pub scenario: ScenarioFlag,
    /// Grasp only: target force (N). Default 2.7.
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub target: Option<f64>,
    /// The gains.
    #[command(flatten)]
    pub gains: GainArgs,
    /// Loop architecture.
    #[command(flatten)]
    pub loop_kind: LoopArgs,
    /// Power stage (default: the apparatus file's).
    #[arg(long, value_enum)]
    pub power_stage: Option<PowerStageFlag>,
    /// Controller (default analog; the grasp always runs the firmware).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerFlag>,
    /// Sample rate of the digital controller (Hz). Default: the gripper's [controller]
    /// sample_rate (1000 for the thesis's).
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    pub sample_rate: Option<f64>,
    /// The --gripper file's firmware configuration ([controller]: sample rate, filters,
    /// grasp settings), set before the command runs.
    #[arg(skip)]
    pub firmware: Option<(f64, Box<piezogrip_firmware::GraspConfig>)>,
    /// The apparatus.
    #[command(flatten)]
    pub apparatus: ApparatusFileArgs,
    /// Duration (s); for dc-response the dwell per level.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Open-loop step voltage (V), open-loop-step only. Default 7.
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    pub volts: Option<f64>,
    /// Initial gap (m), impact only. Default 0.008.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub gap: Option<f64>,
    /// Force setpoint (N), impact only. Default 2.727 (Test 1's 60 mV at the adder).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub setpoint: Option<f64>,
    /// Force-step only: follow this setpoint profile instead of the thesis's step — a CSV of
    /// `time,force` rows (s, N; a header line and `#` comments allowed), piecewise linear.
    #[arg(long, value_name = "FILE.csv", conflicts_with = "ramp")]
    pub reference: Option<PathBuf>,
    /// Force-step only: ramp the setpoint from 0.45 N to 2.7 N at this rate (N/s) from 0.1 s,
    /// instead of stepping it.
    #[arg(long, value_name = "N_PER_S", allow_hyphen_values = true)]
    pub ramp: Option<f64>,
    /// The noise seed.
    #[command(flatten)]
    pub noise: SeedArgs,
    /// Run even when the estimated memory or time passes the limits (2 GiB, 10 min).
    #[arg(long)]
    pub allow_large: bool,
    /// Lift and pull only: the object's mass (kg). Default 0.2.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub mass: Option<f64>,
    /// Lift and pull only: the pads' static friction coefficient μ_s (μ_k = 0.75 μ_s). Default 0.8.
    #[arg(long, value_name = "MU", allow_hyphen_values = true)]
    pub friction: Option<f64>,
    /// Lift and pull only: the firmware's slip detector and reflex.
    #[arg(long, value_enum, value_name = "on|off")]
    pub slip_detection: Option<OnOff>,
    /// Pull only: the tangential pull's rate (N/s), from 0.8 s up to its peak. Default 2.
    #[arg(long, value_name = "N_PER_S", allow_hyphen_values = true)]
    pub pull_rate: Option<f64>,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
    /// Plot output.
    #[command(flatten)]
    pub plot: PlotArgs,
}

/// `on` or `off`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    /// Enabled.
    On,
    /// Disabled.
    Off,
}

/// The `--apparatus FILE` flag, shared by every command that runs the simulated apparatus.
#[derive(Debug, Args, Clone, Default)]
pub struct ApparatusFileArgs {
    /// Apparatus file (TOML, as `piezogrip apparatus` writes it); default the gripper's
    /// [apparatus].
    #[arg(long = "apparatus", value_name = "FILE")]
    pub path: Option<PathBuf>,
    /// The gripper file's apparatus, set from --gripper before the command runs.
    #[arg(skip)]
    pub gripper: Option<Box<piezogrip_plant::Apparatus>>,
}

impl ApparatusFileArgs {
    /// The apparatus: --apparatus FILE, else the gripper's, else the Rhino XR-1.
    pub fn load(&self) -> Result<piezogrip_plant::Apparatus> {
        match (&self.path, &self.gripper) {
            (None, Some(a)) => Ok((**a).clone()),
            (path, _) => crate::cmd::simulate::load_apparatus(path.as_deref()),
        }
    }
}

/// `digital`.
#[derive(Debug, Args)]
pub struct DigitalArgs {
    /// Sample rates (Hz), comma-separated.
    #[arg(
        long,
        value_name = "HZ,HZ,...",
        default_value = "250,500,1000,2000,5000,10000"
    )]
    pub rates: String,
    /// The gains.
    #[command(flatten)]
    pub gains: GainArgs,
    /// Loop architecture.
    #[command(flatten)]
    pub loop_kind: LoopArgs,
    /// The apparatus.
    #[command(flatten)]
    pub apparatus: ApparatusFileArgs,
    /// The noise seed.
    #[command(flatten)]
    pub noise: SeedArgs,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
    /// Plot output.
    #[command(flatten)]
    pub plot: PlotArgs,
}

/// `experiments`.
#[derive(Debug, Args)]
pub struct ExperimentsArgs {
    /// The apparatus.
    #[command(flatten)]
    pub apparatus: ApparatusFileArgs,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `apparatus`.
#[derive(Debug, Args)]
pub struct ApparatusArgs {
    /// Check this apparatus file instead of writing the apparatus; without a value, the
    /// --gripper file's [apparatus].
    #[arg(long, value_name = "FILE")]
    pub check: Option<Option<PathBuf>>,
    /// Write the apparatus (the --gripper file's [apparatus], else the Rhino XR-1) here
    /// (atomically) instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Replace `--out` if it exists.
    #[arg(long)]
    pub force: bool,
    /// The --gripper file and its apparatus, set before the command runs.
    #[arg(skip)]
    pub gripper: Option<(PathBuf, Box<piezogrip_plant::Apparatus>)>,
}

/// `identify` subcommands.
#[derive(Debug, Subcommand)]
pub enum IdentifyCommand {
    /// Fit the plant G(s) of eq. (1) — type 1, relative degree 3 — to drive-voltage step
    /// responses of the force signal (§3.1, §5.1).
    Plant(IdentifyPlantArgs),
    /// Fit the PVDF sensor's band-pass R(s) to a pencil-point-break record (§3.2).
    RateSensor(IdentifySensorArgs),
}

/// Columns and units of the data file.
#[derive(Debug, Args, Clone)]
pub struct DataArgs {
    /// Time column: 1-based index or header name.
    #[arg(long, value_name = "C", default_value = "1")]
    pub time_col: String,
    /// Output column (force signal, or rate signal for the sensor).
    #[arg(long, value_name = "C", default_value = "2")]
    pub output_col: String,
    /// Unit of the time column as written (s, ms, us), overriding the file.
    #[arg(long, value_name = "UNIT")]
    pub time_unit: Option<String>,
    /// Unit of the output column as written (V, mV), overriding the file.
    #[arg(long, value_name = "UNIT")]
    pub output_unit: Option<String>,
}

/// `identify plant`.
#[derive(Debug, Args)]
pub struct IdentifyPlantArgs {
    /// Step-response records (CSV); several are fitted with one model.
    #[arg(long = "data", value_name = "FILE", required = true)]
    pub data: Vec<PathBuf>,
    /// Columns and units.
    #[command(flatten)]
    pub columns: DataArgs,
    /// Input (drive voltage) column; the step time and amplitude are read from it.
    #[arg(long, value_name = "C")]
    pub input_col: Option<String>,
    /// Unit of the input column as written.
    #[arg(long, value_name = "UNIT")]
    pub input_unit: Option<String>,
    /// Step amplitude (V) when there is no input column.
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    pub amplitude: Option<f64>,
    /// Step time (s) when there is no input column.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub trigger_time: Option<f64>,
    /// Number of zeros.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub zeros: usize,
    /// Number of poles, counting the integrator.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub poles: usize,
    /// Method: the thesis's procedure of §3.1, or least squares with the sensitivity functions
    /// of §5.1 (started from the thesis's procedure).
    #[arg(long, value_enum, default_value_t = MethodFlag::Lsq)]
    pub method: MethodFlag,
    /// The measured critical gain of the proportional loop (needed by --method thesis; with lsq
    /// the fit holds the model's critical gain at it).
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    pub critical_gain: Option<f64>,
    /// With --critical-gain and lsq: use it only to start the fit, not as a constraint.
    #[arg(long)]
    pub free_critical_gain: bool,
    /// Fit only the samples before the saturation plateau.
    #[arg(long)]
    pub until_saturation: bool,
    /// Include the data/model/residual series in the JSON.
    #[arg(long)]
    pub series: bool,
    /// Write the fitted G(s), its standard errors and provenance into a gripper file's [model].
    #[command(flatten)]
    pub write: crate::cmd::gripper::WriteArgs,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
    /// Plot output.
    #[command(flatten)]
    pub plot: PlotArgs,
}

/// `identify plant --method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodFlag {
    /// The thesis's graphical procedure of §3.1 (needs --critical-gain).
    Thesis,
    /// Least squares with the sensitivity functions of §5.1, started from the thesis's procedure.
    Lsq,
}

impl MethodFlag {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            MethodFlag::Thesis => "thesis",
            MethodFlag::Lsq => "lsq",
        }
    }
}

impl From<MethodFlag> for piezogrip_ident::Method {
    fn from(m: MethodFlag) -> Self {
        match m {
            MethodFlag::Thesis => piezogrip_ident::Method::Thesis,
            MethodFlag::Lsq => piezogrip_ident::Method::Lsq,
        }
    }
}

/// `identify rate-sensor`.
#[derive(Debug, Args)]
pub struct IdentifySensorArgs {
    /// The pencil-break record (CSV).
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Columns and units.
    #[command(flatten)]
    pub columns: DataArgs,
    /// Fit the second (surface) mode too.
    #[arg(long)]
    pub second_mode: bool,
    /// Fit at most this long after the break (s).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub window: Option<f64>,
    /// Include the data/model/residual series in the JSON.
    #[arg(long)]
    pub series: bool,
    /// Write the fitted R(s), its standard errors and provenance into a gripper file's [model]
    /// (the plant there is kept).
    #[command(flatten)]
    pub write: crate::cmd::gripper::WriteArgs,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
    /// Plot output.
    #[command(flatten)]
    pub plot: PlotArgs,
}

/// `figures`.
#[derive(Debug, Args)]
pub struct FiguresArgs {
    /// The models.
    #[command(flatten)]
    pub models: ModelArgs,
    /// Folder to write into (created if missing; its parent must exist).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Also write PNGs beside the SVGs.
    #[arg(long)]
    pub png: bool,
    /// Replace existing files.
    #[arg(long)]
    pub force: bool,
    /// The --gripper file's name and apparatus, set before the command runs.
    #[arg(skip)]
    pub gripper: Option<(String, Box<piezogrip_plant::Apparatus>)>,
    /// The gripper's [controller] K and ℓ (the embedded Rhino XR-1's without a file), set
    /// before the command runs.
    #[arg(skip)]
    pub gains: Option<(f64, f64)>,
    /// The --gripper file's firmware configuration (sample rate, controller, grasp settings)
    /// for the accuracy section's virtual device, set before the command runs.
    #[arg(skip)]
    pub firmware: Option<(f64, Box<piezogrip_firmware::GraspConfig>)>,
}

/// `report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The models.
    #[command(flatten)]
    pub models: ModelArgs,
    /// Folder to write `report.html` into (created if missing; its parent must exist).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace an existing report.
    #[arg(long)]
    pub force: bool,
    /// The --gripper file's name and apparatus, set before the command runs.
    #[arg(skip)]
    pub gripper: Option<(String, Box<piezogrip_plant::Apparatus>)>,
    /// The gripper's [controller] K and ℓ (the embedded Rhino XR-1's without a file), set
    /// before the command runs.
    #[arg(skip)]
    pub gains: Option<(f64, f64)>,
    /// The --gripper file's firmware configuration (sample rate, controller, grasp settings)
    /// for the accuracy section's virtual device, set before the command runs.
    #[arg(skip)]
    pub firmware: Option<(f64, Box<piezogrip_firmware::GraspConfig>)>,
}

/// The `--plot FILE.svg|FILE.png` flag.
#[derive(Debug, Args, Clone)]
pub struct PlotArgs {
    /// Also draw the result into this file (.svg or .png, written atomically).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Output flags shared by every command.
#[derive(Debug, Args)]
pub struct OutputArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Write to this file (atomically) instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Replace `--out` if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The `--loop` flag, shared by every command that closes the loop.
#[derive(Debug, Args, Clone, Copy)]
pub struct LoopArgs {
    /// Loop architecture: fig1 (u = K·(r − F − ℓ·Ḟ)) or fig23 (u = K·(r − F) − ℓ·Ḟ). Default: the
    /// gripper's [controller] law (fig1 on the Rhino XR-1).
    #[arg(
        long = "loop",
        value_name = "fig1|fig23",
        value_parser = loop_kind_parser()
    )]
    pub flag: Option<LoopKind>,
    /// The gripper file's [controller] law, set from --gripper before the command runs.
    #[arg(skip)]
    pub default_kind: Option<LoopKind>,
    /// The gripper file's [controller] gains (K, ℓ), V/V, set from --gripper before the command
    /// runs: the default gains of every command that closes the loop.
    #[arg(skip)]
    pub default_gains: Option<(f64, f64)>,
}

/// `fig1|fig23` → the thesis's [`LoopKind`] (the one loop enum of the host crates).
fn loop_kind_parser() -> impl clap::builder::TypedValueParser<Value = LoopKind> {
    use clap::builder::TypedValueParser;
    // The possible values are the enum's names, so `FromStr` cannot fail here; it reports a
    // clap value error if it ever did.
    clap::builder::PossibleValuesParser::new(LoopKind::NAMES).try_map(|s| s.parse::<LoopKind>())
}

impl LoopArgs {
    /// The loop: --loop, else the gripper's [controller] law, else Figure 1.
    pub fn kind(self) -> LoopKind {
        self.flag.or(self.default_kind).unwrap_or(LoopKind::Fig1)
    }

    /// `fig1` or `fig23`.
    pub fn name(self) -> &'static str {
        self.kind().name()
    }

    /// The gains (K, ℓ), V/V: each flag given, else the gripper's [controller] value (the
    /// embedded Rhino XR-1's is the thesis's Test 1, K = 300, ℓ = 25).
    pub fn gains(self, gain: Option<f64>, rate_gain: Option<f64>) -> (f64, f64) {
        let (k, l) = self.default_gains.unwrap_or((
            piezogrip_thesis::TEST1.gain,
            piezogrip_thesis::TEST1.rate_gain,
        ));
        (gain.unwrap_or(k), rate_gain.unwrap_or(l))
    }
}

impl From<LoopArgs> for LoopKind {
    fn from(l: LoopArgs) -> Self {
        l.kind()
    }
}

/// The `--gain` and `--rate-gain` flags, shared by every command that closes the loop at one
/// gain pair.
#[derive(Debug, Args, Clone, Copy, Default)]
pub struct GainArgs {
    /// Feedforward gain K (V/V). Default: the gripper's [controller] gain.
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    pub gain: Option<f64>,
    /// Rate gain ℓ (V/V). Default: the gripper's [controller] rate_gain.
    #[arg(long, value_name = "L", allow_hyphen_values = true)]
    pub rate_gain: Option<f64>,
}

impl GainArgs {
    /// The gains (K, ℓ), V/V: each flag given, else the gripper's, else Test 1's.
    pub fn resolve(self, l: LoopArgs) -> (f64, f64) {
        l.gains(self.gain, self.rate_gain)
    }

    /// Each flag given, else the gripper's [controller] value, else `None` (the scenario's
    /// default).
    pub fn or_gripper(self, l: LoopArgs) -> (Option<f64>, Option<f64>) {
        (
            self.gain.or(l.default_gains.map(|g| g.0)),
            self.rate_gain.or(l.default_gains.map(|g| g.1)),
        )
    }
}

/// The `--seed` flag of the simulated apparatus's noise.
#[derive(Debug, Args, Clone, Copy, Default)]
pub struct SeedArgs {
    /// Noise seed.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u64,
}

/// The models: plant and rate sensor.
#[derive(Debug, Args, Clone)]
pub struct ModelArgs {
    /// Plant G(s), force signal (V) per drive voltage (V): an expression in s, or @FILE.json
    /// with "num" and "den" (descending coefficients). Default: the gripper's [model] (the
    /// embedded Rhino XR-1's is eq. (3)).
    #[arg(long, value_name = "EXPR")]
    pub plant: Option<String>,
    /// Rate sensor R(s), rate signal (V) per force signal (V). Default: the gripper's [model]
    /// (eq. (4) for the Rhino XR-1).
    #[arg(long, value_name = "EXPR")]
    pub rate_sensor: Option<String>,
    /// The gripper file's G(s) and R(s), set from --gripper before the command runs.
    #[arg(skip)]
    pub gripper: Option<(TransferFunction, TransferFunction)>,
}

impl ModelArgs {
    /// Parses both models.
    pub fn models(&self) -> Result<(TransferFunction, TransferFunction)> {
        Ok((
            match (&self.plant, &self.gripper) {
                (Some(p), _) => system("--plant", p)?,
                (None, Some((g, _))) => g.clone(),
                (None, None) => piezogrip_thesis::plant(),
            },
            match (&self.rate_sensor, &self.gripper) {
                (Some(r), _) => system("--rate-sensor", r)?,
                (None, Some((_, r))) => r.clone(),
                (None, None) => piezogrip_thesis::rate_sensor(),
            },
        ))
    }
}

/// The system flags: models, architecture and gains.
#[derive(Debug, Args, Clone)]
pub struct SystemArgs {
    /// The models.
    #[command(flatten)]
    pub models: ModelArgs,
    /// The gains.
    #[command(flatten)]
    pub gains: GainArgs,
    /// Loop architecture.
    #[command(flatten)]
    pub loop_kind: LoopArgs,
}

impl SystemArgs {
    /// The force loop the flags describe.
    pub fn force_loop(&self) -> Result<ForceLoop> {
        let (plant, rate_sensor) = self.models.models()?;
        let (gain, rate_gain) = self.gains.resolve(self.loop_kind);
        finite("--gain", gain)?;
        finite("--rate-gain", rate_gain)?;
        if gain == 0.0 {
            return Err(usage_msg("--gain 0: with K = 0 there is no loop"));
        }
        plant
            .ensure_proper()
            .map_err(usage("--plant must be proper"))?;
        rate_sensor
            .ensure_proper()
            .map_err(usage("--rate-sensor must be proper"))?;
        Ok(ForceLoop {
            plant,
            rate_sensor,
            kind: self.loop_kind.into(),
            gain,
            rate_gain,
        })
    }
}

/// `reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// The models.
    #[command(flatten)]
    pub models: ModelArgs,
    /// Scale the plant gain so that the proportional loop's critical gain is the thesis's 500.
    #[arg(long)]
    pub calibrate: bool,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `step`.
#[derive(Debug, Args)]
pub struct StepArgs {
    /// The system.
    #[command(flatten)]
    pub system: SystemArgs,
    /// End of the time grid (s). Default: chosen from the poles.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Grid step (s). Default: chosen from the poles.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
    /// Plot output.
    #[command(flatten)]
    pub plot: PlotArgs,
}

/// `margins`.
#[derive(Debug, Args)]
pub struct MarginsArgs {
    /// The system.
    #[command(flatten)]
    pub system: SystemArgs,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `rlocus`.
#[derive(Debug, Args)]
pub struct RlocusArgs {
    /// The models.
    #[command(flatten)]
    pub models: ModelArgs,
    /// Rate gain ℓ held fixed along the locus (V/V). Default: the gripper's [controller]
    /// rate_gain.
    #[arg(long, value_name = "L", allow_hyphen_values = true)]
    pub rate_gain: Option<f64>,
    /// Loop architecture.
    #[command(flatten)]
    pub loop_kind: LoopArgs,
    /// Gains K at which to compute the poles: FROM:TO:N.
    #[arg(
        long,
        value_name = "FROM:TO:N",
        default_value = "0:2000:401",
        allow_hyphen_values = true
    )]
    pub gains: String,
    /// Real-axis range of the plot, FROM:TO (1/s). Default: framed on the plant's own poles and
    /// zeros and the dominant closed-loop pair.
    #[arg(long, value_name = "FROM:TO", allow_hyphen_values = true)]
    pub xlim: Option<String>,
    /// Imaginary-axis range of the plot, FROM:TO (rad/s). Default as --xlim.
    #[arg(long, value_name = "FROM:TO", allow_hyphen_values = true)]
    pub ylim: Option<String>,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
    /// Plot output.
    #[command(flatten)]
    pub plot: PlotArgs,
}

/// Which model a tune or sweep evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelFlag {
    /// The linear closed loop of the printed (or given) transfer functions.
    Linear,
    /// The simulated apparatus (PWM, backlash, friction, contact), one run per point.
    Apparatus,
}

/// Which experiment scores a point on the apparatus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TestFlag {
    /// The 0.45 → 2.7 N step in contact.
    ForceStep,
    /// Closing from wide open onto the object.
    Impact,
}

/// Flags of an apparatus evaluation.
#[derive(Debug, Args, Clone)]
pub struct ApparatusModelArgs {
    /// The apparatus.
    #[command(flatten)]
    pub apparatus: ApparatusFileArgs,
    /// Experiment of each apparatus evaluation.
    #[arg(long, value_enum, default_value_t = TestFlag::ForceStep)]
    pub test: TestFlag,
    /// Duration of each apparatus run (s); default 2 for the force step, 1 for the impact.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub run_time: Option<f64>,
}

/// What `tune` minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObjectiveFlag {
    /// Rise time, 10–90 %.
    Rise,
    /// Settling time, 2 %.
    Settling,
    /// Integral of absolute error of the normalised step.
    Iae,
}

/// `tune`.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// The models.
    #[command(flatten)]
    pub models: ModelArgs,
    /// Model evaluated by the search.
    #[arg(long, value_enum, default_value_t = ModelFlag::Linear)]
    pub model: ModelFlag,
    /// Loop architecture.
    #[command(flatten)]
    pub loop_kind: LoopArgs,
    /// What to minimise.
    #[arg(long, value_enum, default_value_t = ObjectiveFlag::Rise)]
    pub objective: ObjectiveFlag,
    /// Largest overshoot allowed (%). Default 0 on the linear model; 1 on the apparatus, whose
    /// gauge noise (0.3 mV RMS, 3σ ≈ 0.9 % of the 2.25 N step) hides anything smaller.
    #[arg(long, value_name = "PCT", allow_hyphen_values = true)]
    pub max_overshoot: Option<f64>,
    /// Require dy/dt ≥ 0 throughout (the thesis's "monotonically increasing").
    #[arg(long)]
    pub monotonic: bool,
    /// Smallest gain margin allowed (dB).
    #[arg(long, value_name = "DB", allow_hyphen_values = true)]
    pub min_gain_margin: Option<f64>,
    /// Smallest phase margin allowed (degrees).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub min_phase_margin: Option<f64>,
    /// Largest drive voltage |u| allowed for the thesis's 0.45 → 2.7 N step (V).
    #[arg(long, value_name = "VOLTS", allow_hyphen_values = true)]
    pub max_effort: Option<f64>,
    /// Largest peak force allowed (N), for --model apparatus (the impact test's limit).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub max_peak_force: Option<f64>,
    /// The apparatus evaluation.
    #[command(flatten)]
    pub rig: ApparatusModelArgs,
    /// Range of K searched, FROM:TO. Default: the gripper's box (its [controller] K scaled by
    /// 1/6..4, as the thesis's 50:1200 is of its K = 300; the dashboard's tuner starts there too).
    #[arg(long, value_name = "FROM:TO", allow_hyphen_values = true)]
    pub gain: Option<String>,
    /// Range of ℓ searched, FROM:TO. Default: the gripper's box (0 to 3.2 × its [controller]
    /// ℓ, at least 3.2 × K/12: the thesis's 0:80 for ℓ = 25).
    #[arg(long, value_name = "FROM:TO", allow_hyphen_values = true)]
    pub rate_gain: Option<String>,
    /// Robust tuning: draw this many plants around the model (Monte Carlo).
    #[arg(long, value_name = "SAMPLES")]
    pub robust: Option<usize>,
    /// Spread of each pole, zero and the gain of G in the Monte Carlo (± %).
    #[arg(
        long,
        value_name = "PCT",
        default_value_t = 10.0,
        allow_hyphen_values = true
    )]
    pub spread: f64,
    /// Share of the drawn plants that must meet the constraints (%).
    #[arg(
        long,
        value_name = "PCT",
        default_value_t = 95.0,
        allow_hyphen_values = true
    )]
    pub confidence: f64,
    /// Seed of the Monte Carlo.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Write the tuned gains into a gripper file's [controller].
    #[command(flatten)]
    pub write: crate::cmd::gripper::WriteArgs,
    /// Output.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The models.
    #[command(flatten)]
    pub models: ModelArgs,
    /// Model evaluated.
    #[arg(long, value_enum, default_value_t = ModelFlag::Linear)]
    pub model: ModelFlag,
    /// Loop architecture.
    #[command(flatten)]
    pub loop_kind: LoopArgs,
    /// Gains K: FROM:TO:N.
    #[arg(long, value_name = "FROM:TO:N", allow_hyphen_values = true)]
    pub gain: String,
    /// Rate gains ℓ: FROM:TO:N.
    #[arg(long, value_name = "FROM:TO:N", allow_hyphen_values = true)]
    pub rate_gain: String,
    /// The apparatus evaluation.
    #[command(flatten)]
    pub rig: ApparatusModelArgs,
    /// Run even when the estimated memory or time passes the limits (2 GiB, 10 min).
    #[arg(long)]
    pub allow_large: bool,
    /// The CSV file to write (atomically).
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Replace `--out` if it exists.
    #[arg(long)]
    pub force: bool,
    /// Plot output.
    #[command(flatten)]
    pub plot: PlotArgs,
}

/// A transfer function from a flag: an expression, or `@file.json` with `num`/`den`.
pub fn system(flag: &str, value: &str) -> Result<TransferFunction> {
    if let Some(path) = value.strip_prefix('@') {
        let path = std::path::Path::new(path);
        let text = crate::input::read_text(flag, path, crate::input::MAX_SMALL_FILE)?;
        #[derive(serde::Deserialize)]
        struct NumDen {
            num: Vec<f64>,
            den: Vec<f64>,
        }
        let nd: NumDen = serde_json::from_str(&text).map_err(usage(format!(
            "{flag} {value}: expected JSON with \"num\" and \"den\" arrays of descending coefficients"
        )))?;
        return TransferFunction::from_descending(&nd.num, &nd.den)
            .map_err(usage(format!("{flag} {value}")));
    }
    piezogrip_lti::parse(value).map_err(usage(format!("{flag} '{}'", shorten(value))))
}

/// `text` cut to a length an error line can carry (the first 60 characters, then how many more).
pub fn shorten(text: &str) -> String {
    const KEEP: usize = 60;
    let n = text.chars().count();
    if n <= KEEP {
        text.to_string()
    } else {
        let head: String = text.chars().take(KEEP).collect();
        format!("{head}… ({} more characters)", n - KEEP)
    }
}

/// A number as an error message shows it: short, whatever its magnitude (`1e-320`, not 320
/// digits).
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-4..1e7).contains(&a) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:e}")
    }
}

/// Rejects NaN and infinities in a flag.
pub fn finite(flag: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(usage_msg(format!(
            "{flag} {}: expected a finite number",
            num(v)
        )))
    }
}

/// `FROM:TO:N` → the samples.
pub fn range3(flag: &str, s: &str) -> Result<piezogrip_tune::Range> {
    let parts: Vec<&str> = s.split(':').collect();
    let bad = || usage_msg(format!("{flag} '{s}': expected FROM:TO:N, e.g. 0:2000:401"));
    if parts.len() != 3 {
        return Err(bad());
    }
    let from: f64 = parts[0].trim().parse().map_err(|_| bad())?;
    let to: f64 = parts[1].trim().parse().map_err(|_| bad())?;
    let n: usize = parts[2].trim().parse().map_err(|_| bad())?;
    let r = piezogrip_tune::Range { from, to, n };
    r.values("range").map_err(usage(format!("{flag} '{s}'")))?;
    Ok(r)
}

/// `FROM:TO` → the pair.
pub fn range2(flag: &str, s: &str) -> Result<(f64, f64)> {
    let bad = || usage_msg(format!("{flag} '{s}': expected FROM:TO, e.g. 50:1200"));
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    finite(flag, a)?;
    finite(flag, b)?;
    if b < a {
        return Err(usage_msg(format!(
            "{flag} '{s}': the range is inverted (TO < FROM)"
        )));
    }
    Ok((a, b))
}

impl Command {
    /// Every file the command will write, with the flag that names it and whether `--force`
    /// allows replacing it — checked before anything is computed or written.
    pub fn outputs(&self) -> Vec<(&'static str, PathBuf, bool)> {
        let mut v = Vec::new();
        let mut both = |o: &OutputArgs, p: Option<&PlotArgs>| {
            if let Some(path) = &o.out {
                v.push(("--out", path.clone(), o.force));
            }
            if let Some(path) = p.and_then(|p| p.plot.as_ref()) {
                v.push(("--plot", path.clone(), o.force));
            }
        };
        match self {
            Command::Reproduce(a) => both(&a.output, None),
            Command::Step(a) => both(&a.output, Some(&a.plot)),
            Command::Margins(a) => both(&a.output, None),
            Command::Rlocus(a) => both(&a.output, Some(&a.plot)),
            Command::Tune(a) => both(&a.output, None),
            Command::Simulate(a) => both(&a.output, Some(&a.plot)),
            Command::Experiments(a) => both(&a.output, None),
            Command::Digital(a) => both(&a.output, Some(&a.plot)),
            Command::Identify(IdentifyCommand::Plant(a)) => both(&a.output, Some(&a.plot)),
            Command::Identify(IdentifyCommand::RateSensor(a)) => both(&a.output, Some(&a.plot)),
            Command::Sweep(a) => {
                v.push(("--out", a.out.clone(), a.force));
                if let Some(p) = &a.plot.plot {
                    v.push(("--plot", p.clone(), a.force));
                }
            }
            Command::Apparatus(a) => {
                if let Some(p) = &a.out {
                    v.push(("--out", p.clone(), a.force));
                }
            }
            Command::Init(a) => v.push(("--out", a.out.clone(), a.force)),
            Command::Linearize(a) => both(&a.output, None),
            Command::FirmwareConfig(a) => {
                if let Some(p) = &a.out {
                    v.push(("--out", p.clone(), a.force));
                }
            }
            Command::Pil(a) => both(&a.output, None),
            Command::Device(DeviceArgs {
                command: DeviceCommand::Accuracy(a),
                ..
            }) => {
                if let Some(p) = &a.csv {
                    v.push(("--csv", p.clone(), a.force));
                }
                if let Some(p) = &a.plot {
                    v.push(("--plot", p.clone(), a.force));
                }
            }
            Command::Virtual(_) | Command::Device(_) => {}
            Command::Figures(_) | Command::Report(_) | Command::Dashboard(_) => {}
        }
        v
    }
}

/// Checks every output of `command` before it runs: each target writable and replaceable (see
/// [`crate::output::check_target`]), `--plot` with a known extension, and no two outputs on one
/// path.
pub fn preflight(command: &Command) -> Result<()> {
    let outs = command.outputs();
    for (flag, path, force) in &outs {
        crate::output::check_target(flag, path, *force)?;
        if *flag == "--plot" {
            piezogrip_plot::Format::from_path(path)
                .map_err(usage(format!("--plot {}", path.display())))?;
        }
    }
    for (i, (fa, pa, _)) in outs.iter().enumerate() {
        for (fb, pb, _) in &outs[i + 1..] {
            if pa == pb {
                return Err(usage_msg(format!(
                    "{fa} and {fb} name the same file {}; give two paths",
                    pa.display()
                )));
            }
        }
    }
    Ok(())
}

/// `virtual`.
#[derive(Debug, Args)]
pub struct VirtualArgs {
    /// Address to listen on, e.g. 127.0.0.1:7400 (port 0 picks a free one, printed on stderr).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:7400")]
    pub listen: String,
    /// Serve on a non-loopback address (reachable from other machines).
    #[arg(long)]
    pub allow_remote: bool,
    /// The apparatus (its object is the object grasped).
    #[command(flatten)]
    pub apparatus: ApparatusFileArgs,
    /// realtime (one simulated second per second) or fast (no waiting while the motor runs).
    #[arg(long, value_name = "PACE", default_value = "realtime")]
    pub pace: String,
    /// Initial jaw-to-object gap (m).
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.008,
        allow_hyphen_values = true
    )]
    pub gap: f64,
    /// A goal owner silent this long loses the link (motor stopped), s.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.25,
        allow_hyphen_values = true
    )]
    pub client_timeout: f64,
    /// The noise seed.
    #[command(flatten)]
    pub noise: SeedArgs,
    /// Stop after this many seconds (default: run until interrupted).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Processor in the loop: the device behind the link is the firmware image on QEMU's
    /// Cortex-M4F (mps2-an386), every command and sample through its UART (build the image
    /// with `bash .ci/cross.sh`).
    #[arg(long)]
    pub pil: bool,
    /// With --pil: the firmware image (ELF); default the one `bash .ci/cross.sh` builds.
    #[arg(long, value_name = "FILE", requires = "pil")]
    pub image: Option<PathBuf>,
    /// With --pil: the emulator.
    #[arg(long, value_name = "PROGRAM", default_value = "qemu-system-arm")]
    pub qemu: PathBuf,
    /// With --pil: longest wait for any answer from the emulated firmware (boot included), s;
    /// an emulator silent this long is reported as hung.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 5.0,
        allow_hyphen_values = true
    )]
    pub pil_timeout: f64,
    /// The --gripper file's firmware configuration (sample rate, controller, grasp settings),
    /// set before the command runs.
    #[arg(skip)]
    pub gripper_firmware: Option<(f64, Box<piezogrip_firmware::GraspConfig>)>,
}

/// `device`.
#[derive(Debug, Args)]
pub struct DeviceArgs {
    /// tcp:HOST:PORT or serial:PATH[@BAUD] (accuracy without it runs in-process virtual grippers).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// Longest wait for any answer from the device, s.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1.0,
        allow_hyphen_values = true
    )]
    pub timeout: f64,
    /// Arm the device's link-loss watchdog with this timeout, s (heartbeats sent meanwhile).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub watchdog: Option<f64>,
    /// What to do.
    #[command(subcommand)]
    pub command: DeviceCommand,
}

/// `device` subcommands.
#[derive(Debug, Subcommand)]
pub enum DeviceCommand {
    /// Close until contact, then regulate the measured force; prints the result.
    Grasp(DeviceGraspArgs),
    /// Open the jaws.
    Release(DeviceWaitArgs),
    /// The device's status.
    Status,
    /// Stream telemetry (force, rate, duty, phase) to standard output.
    Monitor(DeviceMonitorArgs),
    /// GripperCommand goals, feedback and results as JSON lines on stdin/stdout
    /// (docs/gripper-command.md).
    ServeJson,
    /// Requested against achieved force over forces (and, in-process, object stiffnesses).
    Accuracy(DeviceAccuracyArgs),
}

/// `device grasp`.
#[derive(Debug, Args)]
pub struct DeviceGraspArgs {
    /// Force to hold (N), in (0, 25].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub force: f64,
    /// The goal's width (m): kept in the result (the device cannot servo to a width).
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub width: f64,
    /// Approach speed as a duty in (0, 1].
    #[arg(
        long,
        value_name = "DUTY",
        default_value_t = 0.3,
        allow_hyphen_values = true
    )]
    pub speed: f64,
    /// Clear a latched fault first.
    #[arg(long)]
    pub reset: bool,
    /// Result wait.
    #[command(flatten)]
    pub wait: DeviceWaitArgs,
}

/// How long to wait for a goal's result.
#[derive(Debug, Args)]
pub struct DeviceWaitArgs {
    /// Longest wait for the result, s.
    #[arg(
        long = "result-timeout",
        value_name = "S",
        default_value_t = 30.0,
        allow_hyphen_values = true
    )]
    pub result_timeout: f64,
}

/// `device monitor`.
#[derive(Debug, Args)]
pub struct DeviceMonitorArgs {
    /// CSV rows instead of a line per sample.
    #[arg(long)]
    pub csv: bool,
    /// Telemetry after every N-th sample.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub every: u16,
    /// Stop after this many seconds (default: until interrupted).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub duration: Option<f64>,
}

/// `device accuracy`.
#[derive(Debug, Args)]
pub struct DeviceAccuracyArgs {
    /// Forces to request (N), comma-separated.
    #[arg(long, value_name = "N,N,...", default_value = "0.5,1,2,2.7,5,10,15,20")]
    pub forces: String,
    /// Object stiffness factors against the apparatus's object, comma-separated (in-process
    /// virtual grippers only).
    #[arg(long, value_name = "X,X,...", default_value = "0.5,1,2")]
    pub stiffness: String,
    /// The apparatus of the in-process virtual grippers.
    #[command(flatten)]
    pub apparatus: ApparatusFileArgs,
    /// Also write the table as CSV to this file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Draw requested against achieved force with the ±2 % band (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Monte Carlo (in-process, simulated time): draw this many apparatus around --gripper's
    /// (backlash, gear friction, the object's stiffnesses and damping), grasp every force on
    /// each, and report per force the median and worst steady error, overshoot, time to contact
    /// and to force. Replaces --stiffness.
    #[arg(long, value_name = "N")]
    pub monte_carlo: Option<usize>,
    /// Spread of each drawn parameter in the Monte Carlo (± %), in [0, 90].
    #[arg(
        long,
        value_name = "PCT",
        default_value_t = 20.0,
        allow_hyphen_values = true
    )]
    pub spread: f64,
    /// Seed of the Monte Carlo's draws and plant noise.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Run even when the estimated time passes the limit (10 min).
    #[arg(long)]
    pub allow_large: bool,
    /// Overwrite --csv and --plot if they exist.
    #[arg(long)]
    pub force: bool,
    /// The --gripper file's firmware configuration (sample rate, controller, grasp settings)
    /// for the in-process virtual devices, set before the command runs.
    #[arg(skip)]
    pub firmware: Option<(f64, Box<piezogrip_firmware::GraspConfig>)>,
}
