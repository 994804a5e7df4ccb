//! The thesis's figures, computed, and one document that shows everything.
//!
//! [`figures`] returns every figure of the thesis that carries data — the ones of Chapters III
//! and IV computed from the printed models here ([`linear`]) — plus the tuner's maps, each as a
//! [`NamedFigure`] named after the thesis's figure number and ready for `piezogrip-plot`.
//! [`html::report`] assembles the `reproduce` table, the figures (inline SVG) and a short text per
//! section into one self-contained HTML file. Rendering and file writing are the caller's. A
//! figure that cannot be computed for the models given (see [`figure_set`]) is reported as not
//! available, with the reason, while the others are produced.
#![forbid(unsafe_code)]

pub mod accuracy;
pub mod apparatus;
pub mod document;
pub mod error;
pub mod html;
pub mod linear;
pub mod slip;

pub use document::document;
pub use error::{Error, Result};
use piezogrip_lti::TransferFunction;
use piezogrip_plot::Figure;

/// A figure with its file name, the thesis section it belongs to and a caption.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedFigure {
    /// File stem, after the thesis's figure number (`"fig24"`) or the subject (`"sweep"`).
    pub name: String,
    /// The thesis section it illustrates or checks.
    pub section: &'static str,
    /// One or two sentences saying what to see.
    pub caption: String,
    /// The figure.
    pub figure: Figure,
}

impl NamedFigure {
    /// A named figure.
    pub fn new(name: &str, section: &'static str, caption: &str, figure: Figure) -> Self {
        Self {
            name: name.into(),
            section,
            caption: caption.into(),
            figure,
        }
    }
}

/// What to compute the figures from, and how much work to spend.
#[derive(Debug, Clone)]
pub struct FigureOptions {
    /// The plant, eq. (3) by default.
    pub plant: TransferFunction,
    /// The rate sensor, eq. (4) by default.
    pub rate_sensor: TransferFunction,
    /// Points per axis of the sweep heat map.
    pub sweep_points: usize,
    /// Plants drawn for the robust-tuning histograms.
    pub robust_samples: usize,
    /// The simulated apparatus; `None` leaves out the experiments (§3.1, §4.2), the digital
    /// controller and the fits.
    pub apparatus: Option<piezogrip_plant::Apparatus>,
    /// The gripper's name when it is not the thesis's (a gripper file's): the report's title,
    /// introduction and section texts are then about it, and the thesis appears only where a
    /// section compares with it. `None`: the thesis's Rhino XR-1.
    pub gripper: Option<String>,
    /// The gripper's `[controller]` K and ℓ: the digital sweep, the grasp and the impact test run
    /// at them. Default: the Rhino XR-1's (the thesis's Test 1, K = 300, ℓ = 25).
    pub gains: piezogrip_thesis::Gains,
    /// The accuracy section's virtual device: a gripper file's firmware configuration.
    /// Default: the firmware's defaults at 1 kHz.
    pub device: piezogrip_virtual::accuracy::DeviceConfig,
}

impl Default for FigureOptions {
    fn default() -> Self {
        Self {
            plant: piezogrip_thesis::plant(),
            rate_sensor: piezogrip_thesis::rate_sensor(),
            sweep_points: 60,
            robust_samples: 400,
            apparatus: Some(piezogrip_plant::Apparatus::rhino_xr1()),
            gripper: None,
            gains: piezogrip_thesis::TEST1,
            device: piezogrip_virtual::accuracy::DeviceConfig::default(),
        }
    }
}

/// A figure that could not be computed for the models given, and why (e.g. eq. (2)'s
/// decomposition for a plant without an integrator).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unavailable {
    /// The figure's file stem, as [`NamedFigure::name`].
    pub name: String,
    /// The thesis section it belongs to.
    pub section: &'static str,
    /// Why it is not available.
    pub reason: String,
}

impl std::fmt::Display for Unavailable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}): not available: {}",
            self.name, self.section, self.reason
        )
    }
}

/// Every figure that could be computed, the ones that could not with their reasons, and, with
/// an apparatus, the simulator's tables behind its figures.
pub struct FigureSet {
    /// The figures, in the thesis's order.
    pub figures: Vec<NamedFigure>,
    /// The figures that cannot be computed for these models, in the same order.
    pub unavailable: Vec<Unavailable>,
    /// The simulator's tables, when an apparatus was given and its figures were computed.
    pub apparatus: Option<apparatus::ApparatusData>,
}

/// Every figure that can be computed, in the thesis's order; `progress` is called after each
/// job with (done, total). Figures that cannot be computed for these models are left out: see
/// [`figure_set`] for them and their reasons.
pub fn figures(
    opts: &FigureOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<NamedFigure>> {
    Ok(figure_set(opts, progress)?.figures)
}

/// The figures and, with an apparatus, the simulator's tables behind them (the figures that
/// cannot be computed left out, as [`figures`]).
pub fn all(
    opts: &FigureOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Vec<NamedFigure>, Option<apparatus::ApparatusData>)> {
    let set = figure_set(opts, progress)?;
    Ok((set.figures, set.apparatus))
}

/// Every figure, each computed on its own: one that cannot be computed for these models (a
/// plant without the integrator eq. (2) needs, a loop the tuner finds no feasible gains for)
/// comes back in [`FigureSet::unavailable`] with the reason while the others are produced.
pub fn figure_set(
    opts: &FigureOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<FigureSet> {
    type Job<'a> = Box<dyn Fn() -> Result<Vec<NamedFigure>> + Sync + 'a>;
    let (g, r) = (&opts.plant, &opts.rate_sensor);
    let sim_data = std::sync::Mutex::new(None);
    // (figures it makes, their section, the job)
    let mut jobs: Vec<(&[&str], &'static str, Job<'_>)> = vec![
        (&["fig19"], "§3.1", Box::new(|| Ok(vec![linear::fig19(g)?]))),
        (&["fig20"], "§3.1", Box::new(|| Ok(vec![linear::fig20(g)?]))),
        (
            &["fig22"],
            "§3.2",
            Box::new(|| Ok(vec![linear::sensor(r)?])),
        ),
        (
            &["fig24"],
            "§4.1 Test 1",
            Box::new(|| Ok(vec![linear::fig24(g, r)?])),
        ),
        (
            &["fig25"],
            "§4.1 Test 2",
            Box::new(|| Ok(vec![linear::fig25(g, r)?])),
        ),
        (
            &["fig26"],
            "§4.1, Fig. 26",
            Box::new(|| Ok(vec![linear::root_loci(g, r)?])),
        ),
        (
            &["bode"],
            "§4.1",
            Box::new(|| Ok(vec![linear::bode_figure(g, r)?])),
        ),
        (
            &["sweep"],
            "§4.1 Test 2",
            Box::new(|| Ok(vec![linear::sweep_map(g, r, opts.sweep_points)?])),
        ),
        (
            &["robust_rise", "robust_overshoot"],
            "§5.1",
            Box::new(|| linear::robust_figures(g, r, opts.robust_samples)),
        ),
    ];
    if let Some(app) = &opts.apparatus {
        jobs.push((
            &["apparatus"],
            "§3.1, §3.2, §4.2",
            Box::new(|| {
                let data = apparatus::data(app, opts.gains)?;
                let figs = apparatus::figures(app, &data)?;
                *sim_data.lock().map_err(|_| Error::Other("lock".into()))? = Some(data);
                Ok(figs)
            }),
        ));
    }
    let total = jobs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    use rayon::prelude::*;
    let parts: Vec<Result<Vec<NamedFigure>>> = jobs
        .par_iter()
        .map(|(_, _, job)| {
            let r = job();
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(d, total);
            r
        })
        .collect();
    let mut figures = Vec::new();
    let mut unavailable = Vec::new();
    for ((names, section, _), part) in jobs.iter().zip(parts) {
        match part {
            Ok(figs) => figures.extend(figs),
            // The simulated apparatus does not depend on the models given: its failure is the
            // command's.
            Err(e) if names == &["apparatus"] => return Err(e),
            Err(e) => unavailable.extend(names.iter().map(|n| Unavailable {
                name: n.to_string(),
                section,
                reason: e.to_string(),
            })),
        }
    }
    drop(jobs);
    let apparatus = sim_data
        .into_inner()
        .map_err(|_| Error::Other("lock".into()))?;
    Ok(FigureSet {
        figures,
        unavailable,
        apparatus,
    })
}
