//! The thesis's figures, computed, and one document that shows everything.
//!
//! [`figures`] returns every figure of the thesis that carries data — the ones of Chapters III
//! and IV computed from the printed models here ([`linear`]) — plus the tuner's maps, each as a
//! [`NamedFigure`] named after the thesis's figure number and ready for `piezogrip-plot`.
//! [`html::report`] assembles the `reproduce` table, the figures (inline SVG) and a short text per
//! section into one self-contained HTML file. Rendering and file writing are the caller's.
#![forbid(unsafe_code)]

pub mod apparatus;
pub mod document;
pub mod error;
pub mod html;
pub mod linear;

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
}

impl Default for FigureOptions {
    fn default() -> Self {
        Self {
            plant: piezogrip_thesis::plant(),
            rate_sensor: piezogrip_thesis::rate_sensor(),
            sweep_points: 60,
            robust_samples: 400,
            apparatus: Some(piezogrip_plant::Apparatus::rhino_xr1()),
        }
    }
}

/// Every figure, in the thesis's order; `progress` is called after each with (done, total).
pub fn figures(
    opts: &FigureOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<NamedFigure>> {
    Ok(all(opts, progress)?.0)
}

/// The figures and, with an apparatus, the simulator's tables behind them.
pub fn all(
    opts: &FigureOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Vec<NamedFigure>, Option<apparatus::ApparatusData>)> {
    type Job<'a> = Box<dyn Fn() -> Result<Vec<NamedFigure>> + Sync + 'a>;
    let (g, r) = (&opts.plant, &opts.rate_sensor);
    let jobs: Vec<Job<'_>> = vec![
        Box::new(|| linear::open_loop(g)),
        Box::new(|| Ok(vec![linear::sensor(r)?])),
        Box::new(|| linear::tests(g, r)),
        Box::new(|| Ok(vec![linear::root_loci(g, r)?])),
        Box::new(|| Ok(vec![linear::bode_figure(g, r)?])),
        Box::new(|| Ok(vec![linear::sweep_map(g, r, opts.sweep_points)?])),
        Box::new(|| linear::robust_figures(g, r, opts.robust_samples)),
    ];
    let sim_data = std::sync::Mutex::new(None);
    let jobs: Vec<Job<'_>> = match &opts.apparatus {
        None => jobs,
        Some(app) => {
            let mut jobs = jobs;
            jobs.push(Box::new(|| {
                let data = apparatus::data(app)?;
                let figs = apparatus::figures(app, &data)?;
                *sim_data.lock().map_err(|_| Error::Other("lock".into()))? = Some(data);
                Ok(figs)
            }));
            jobs
        }
    };
    let total = jobs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    use rayon::prelude::*;
    let parts: Vec<Result<Vec<NamedFigure>>> = jobs
        .par_iter()
        .map(|job| {
            let r = job();
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(d, total);
            r
        })
        .collect();
    let mut out = Vec::new();
    for p in parts {
        out.extend(p?);
    }
    drop(jobs);
    let data = sim_data
        .into_inner()
        .map_err(|_| Error::Other("lock".into()))?;
    Ok((out, data))
}
