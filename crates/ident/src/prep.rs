//! From a raw record to a step record: trimming, resampling, the trigger, the step amplitude,
//! the offset, and the saturation plateau of §3.1.
//!
//! A step test (§3.1, Fig. 18) records the drive voltage `u` and the force signal `y`. The step
//! may start at a trigger time `t₀` after a pre-trigger baseline; the force signal sits on the
//! offset circuit's bias (2.5 V, Fig. 13). [`StepRecord::from_record`]
//!
//! 1. trims the record to a time window, and resamples it onto a uniform grid (linear
//!    interpolation) when asked, or when the grid is irregular by more than 1 %;
//! 2. finds `t₀` and the amplitude `U` from the input column: `U` is the median of the last 10 %
//!    of the input minus the median before the edge, and `t₀` the first sample at which the input
//!    has crossed half-way — the sample from which the input is held at its new level, which is
//!    exact for a simulated zero-order-hold step. A record whose input never changes is taken to
//!    start at the step (`t₀` = first sample, the input's level being `U`). Either can be given
//!    instead;
//! 3. removes the offset: the mean output over the pre-trigger samples.
//!
//! The fit is then of `y(t) = U·s_G(t − t₀) + y₀`, with `s_G` the unit-step response.
//!
//! **Saturation (§3.1).** The 7 V step of Fig. 18a "saturates at 100 mV in less than 2 seconds",
//! the 2 V step of Fig. 18b at 30 mV; the thesis models only the rise. [`saturation_index`]
//! finds the plateau: the output's slope, by least squares over blocks of about 2 % of the
//! post-trigger record, falls below a fraction (default 10 %) of its largest value and stays
//! there to the end of the record; the plateau starts where the output first comes within three
//! noise standard deviations (from second differences) of the plateau's level, and the fit keeps
//! the samples before it.

use crate::data::Record;
use crate::error::{Error, Result, check_option};
use serde::{Deserialize, Serialize};

/// Resampling onto a uniform grid.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum Resample {
    /// Resample at the median period only when some interval differs from it by more than 1 %.
    #[default]
    Auto,
    /// Keep the samples as they are.
    Off,
    /// Resample at this period (s).
    Period(f64),
}

/// How to turn a [`Record`] into a [`StepRecord`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepOptions {
    /// Keep only samples with `from ≤ t ≤ to` (s).
    pub trim: Option<(f64, f64)>,
    /// Resampling.
    pub resample: Resample,
    /// The step time `t₀` (s); detected from the input column when `None`.
    pub trigger_time: Option<f64>,
    /// The step amplitude `U` (V); taken from the input column when `None` (required when the
    /// record has no input column).
    pub amplitude: Option<f64>,
    /// Subtract the mean output of the pre-trigger samples (the 2.5 V bias). Default true.
    pub remove_offset: bool,
}

impl Default for StepOptions {
    fn default() -> Self {
        Self {
            trim: None,
            resample: Resample::Auto,
            trigger_time: None,
            amplitude: None,
            remove_offset: true,
        }
    }
}

/// A step test ready to fit: `output(t) ≈ amplitude · s_G(t − trigger_time) + y₀`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Output samples (V), offset removed.
    pub output: Vec<f64>,
    /// The CSV line of each sample (nearest source line after resampling).
    pub lines: Vec<usize>,
    /// Step amplitude `U` (V).
    pub amplitude: f64,
    /// Step time `t₀` (s).
    pub trigger_time: f64,
    /// The offset removed from the output (V): the pre-trigger mean.
    pub offset: f64,
    /// Samples before `t₀`.
    pub pre_trigger_samples: usize,
}

impl StepRecord {
    /// A step record from samples that are already prepared (times increasing, offset removed).
    pub fn new(
        time: Vec<f64>,
        output: Vec<f64>,
        amplitude: f64,
        trigger_time: f64,
    ) -> Result<Self> {
        let rec = Record::from_samples(time, None, output)?;
        Self::from_record(
            &rec,
            &StepOptions {
                trigger_time: Some(trigger_time),
                amplitude: Some(amplitude),
                remove_offset: false,
                resample: Resample::Off,
                ..StepOptions::default()
            },
        )
    }

    /// Prepares a record (see the module documentation).
    pub fn from_record(rec: &Record, opts: &StepOptions) -> Result<Self> {
        let rec = prepare_grid(rec, opts.trim, opts.resample)?;
        let n = rec.len();
        let (trigger_time, amplitude) = match (&rec.input, opts.trigger_time, opts.amplitude) {
            (_, Some(t0), Some(u)) => (t0, u),
            (Some(input), t0, u) => {
                let (dt0, du) = detect_step(&rec.time, input).ok_or_else(|| {
                    Error::NoStep(format!(
                        "lines {}–{}: the input column {} stays at zero",
                        rec.line(0),
                        rec.line(n - 1),
                        rec.columns.input.clone().unwrap_or_default()
                    ))
                })?;
                (t0.unwrap_or(dt0), u.unwrap_or(du))
            }
            (None, _, None) => {
                return Err(Error::InvalidOption {
                    name: "amplitude",
                    value: "none".into(),
                    expected: "a step amplitude (V) when the record has no input column",
                });
            }
            (None, t0, Some(u)) => (t0.unwrap_or(rec.time[0]), u),
        };
        check_option("trigger time", trigger_time, true, "a finite time (s)")?;
        crate::error::check_within("trigger time", trigger_time, &rec.time)?;
        check_option(
            "amplitude",
            amplitude,
            amplitude != 0.0,
            "a non-zero step (V)",
        )?;
        let pre = rec.time.iter().take_while(|&&t| t < trigger_time).count();
        let offset = if opts.remove_offset && pre > 0 {
            rec.output[..pre].iter().sum::<f64>() / pre as f64
        } else {
            0.0
        };
        let post = n - pre;
        if post < 8 {
            return Err(Error::TooFewSamples {
                what: "the record after the step",
                got: post,
                needed: 8,
                first_line: rec.line(pre),
                last_line: rec.line(n - 1),
            });
        }
        Ok(Self {
            output: rec.output.iter().map(|y| y - offset).collect(),
            time: rec.time,
            lines: rec.lines,
            amplitude,
            trigger_time,
            offset,
            pre_trigger_samples: pre,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The line of sample `k` (clamped).
    pub(crate) fn line(&self, k: usize) -> usize {
        crate::data::line_of(&self.lines, k)
    }

    /// Time after the step, `t − t₀`, of every sample.
    pub fn tau(&self) -> Vec<f64> {
        self.time.iter().map(|t| t - self.trigger_time).collect()
    }
}

/// Trims and resamples (the first step of [`StepRecord::from_record`]; also used by the
/// rate-sensor fit).
pub fn prepare_grid(rec: &Record, trim: Option<(f64, f64)>, resample: Resample) -> Result<Record> {
    let mut rec = rec.clone();
    if let Some((from, to)) = trim {
        check_option("trim start", from, true, "a finite time (s)")?;
        check_option("trim end", to, to > from, "a time after the trim start (s)")?;
        let keep: Vec<usize> = (0..rec.len())
            .filter(|&k| rec.time[k] >= from && rec.time[k] <= to)
            .collect();
        let pick = |v: &[f64]| keep.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        let (first_line, last_line) = (rec.line(0), rec.line(rec.len().saturating_sub(1)));
        rec.time = pick(&rec.time);
        rec.output = pick(&rec.output);
        rec.input = rec.input.as_deref().map(pick);
        rec.lines = keep.iter().map(|&k| rec.lines[k]).collect();
        if rec.len() < 8 {
            return Err(Error::TooFewSamples {
                what: "the trimmed record",
                got: rec.len(),
                needed: 8,
                first_line,
                last_line,
            });
        }
    }
    if rec.len() < 2 {
        return Err(Error::TooFewSamples {
            what: "the record",
            got: rec.len(),
            needed: 2,
            first_line: rec.line(0),
            last_line: rec.line(0),
        });
    }
    let period = match resample {
        Resample::Off => None,
        Resample::Period(p) => Some(check_option(
            "resample period",
            p,
            p > 0.0,
            "a positive period (s)",
        )?),
        Resample::Auto => {
            let mut d: Vec<f64> = rec.time.windows(2).map(|w| w[1] - w[0]).collect();
            let med = median(&mut d);
            let irregular = rec
                .time
                .windows(2)
                .any(|w| ((w[1] - w[0]) - med).abs() > 0.01 * med);
            irregular.then_some(med)
        }
    };
    if let Some(p) = period {
        rec = resample_linear(&rec, p);
    }
    Ok(rec)
}

/// Linear interpolation onto `t₀ + k·period` within the record.
fn resample_linear(rec: &Record, period: f64) -> Record {
    let (t_first, t_last) = (rec.time[0], rec.time[rec.len() - 1]);
    let n = ((t_last - t_first) / period).floor() as usize + 1;
    let mut time = Vec::with_capacity(n);
    let mut output = Vec::with_capacity(n);
    let mut input = rec.input.as_ref().map(|_| Vec::with_capacity(n));
    let mut lines = Vec::with_capacity(n);
    let mut j = 0;
    for k in 0..n {
        let t = t_first + k as f64 * period;
        while j + 2 < rec.len() && rec.time[j + 1] < t {
            j += 1;
        }
        let (t0, t1) = (rec.time[j], rec.time[j + 1]);
        let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let lerp = |v: &[f64]| v[j] + w * (v[j + 1] - v[j]);
        time.push(t);
        output.push(lerp(&rec.output));
        if let (Some(out), Some(src)) = (input.as_mut(), rec.input.as_ref()) {
            out.push(lerp(src));
        }
        lines.push(if w < 0.5 {
            rec.lines[j]
        } else {
            rec.lines[j + 1]
        });
    }
    Record {
        time,
        input,
        output,
        lines,
        columns: rec.columns.clone(),
        scales: rec.scales,
    }
}

/// Median (reorders the slice); 0 for an empty one.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// `(t₀, U)` from the input column, or `None` when it stays at zero.
fn detect_step(time: &[f64], input: &[f64]) -> Option<(f64, f64)> {
    let n = input.len();
    let tail = (n / 10).max(1);
    let last = median(&mut input[n - tail..].to_vec());
    let first = input[0];
    let span = input.iter().fold(0.0_f64, |m, &u| m.max((u - first).abs()));
    if span > 0.5 * last.abs().max(first.abs()) && span > 0.0 {
        // An edge inside the record: first sample past half-way.
        let mid = 0.5 * (first + last);
        let up = last > first;
        let k = input
            .iter()
            .position(|&u| if up { u >= mid } else { u <= mid })?;
        let base = if k > 0 {
            median(&mut input[..k].to_vec())
        } else {
            first
        };
        let u = last - base;
        (u != 0.0).then_some((time[k], u))
    } else {
        // The record starts at the step.
        (last != 0.0).then_some((time[0], last))
    }
}

/// The index of the first sample of the saturation plateau (see the module documentation), or
/// `None` when the output is still rising at the end. `fraction` is the slope threshold as a
/// fraction of the largest slope.
pub fn saturation_index(rec: &StepRecord, fraction: f64) -> Option<usize> {
    let start = rec.pre_trigger_samples;
    let n = rec.len();
    let post = n - start;
    let w = (post / 50).max(5);
    let blocks = post / w;
    if blocks < 4 {
        return None;
    }
    let direction = if rec.output[start..].iter().sum::<f64>() >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let slopes: Vec<f64> = (0..blocks)
        .map(|b| {
            let s = start + b * w;
            direction * slope(&rec.time[s..s + w], &rec.output[s..s + w])
        })
        .collect();
    let (imax, smax) =
        slopes.iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |m, (i, &s)| if s > m.1 { (i, s) } else { m },
        );
    if smax <= 0.0 {
        return Some(start);
    }
    // The last block still above the threshold; the plateau must last two blocks.
    let last_above = slopes.iter().rposition(|&s| s >= fraction * smax)?;
    if last_above < imax || blocks - 1 - last_above < 2 {
        return None;
    }
    let cut = start + (last_above + 1) * w;
    // The block before the cut may straddle the knee: end where the output first comes within
    // three noise standard deviations of the plateau level.
    let level = median(&mut rec.output[cut..(cut + w).min(n)].to_vec());
    let noise = crate::report::noise_sd(&rec.output[start..]);
    let knee = (start..cut)
        .find(|&k| direction * (level - rec.output[k]) < 3.0 * noise)
        .unwrap_or(cut);
    Some(knee.max(start))
}

/// Least-squares slope of `y` against `t`.
fn slope(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len() as f64;
    let tm = t.iter().sum::<f64>() / n;
    let ym = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (a, b) in t.iter().zip(y) {
        sxy += (a - tm) * (b - ym);
        sxx += (a - tm) * (a - tm);
    }
    if sxx > 0.0 { sxy / sxx } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(n: usize, t0: usize) -> Record {
        let time: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let input: Vec<f64> = (0..n).map(|k| if k >= t0 { 7.0 } else { 0.0 }).collect();
        let output: Vec<f64> = (0..n)
            .map(|k| 2.5 + if k >= t0 { 0.1 * (k - t0) as f64 } else { 0.0 })
            .collect();
        Record::from_samples(time, Some(input), output).unwrap()
    }

    #[test]
    fn trigger_amplitude_offset() {
        let s = StepRecord::from_record(&record(100, 20), &StepOptions::default()).unwrap();
        assert_eq!(s.trigger_time, 0.2);
        assert_eq!(s.amplitude, 7.0);
        assert_eq!(s.pre_trigger_samples, 20);
        assert!((s.offset - 2.5).abs() < 1e-12);
        assert!(s.output[..20].iter().all(|y| y.abs() < 1e-12));
    }

    #[test]
    fn record_starting_at_the_step() {
        let s = StepRecord::from_record(&record(100, 0), &StepOptions::default()).unwrap();
        assert_eq!((s.trigger_time, s.amplitude, s.offset), (0.0, 7.0, 0.0));
    }

    #[test]
    fn no_step_is_an_error() {
        let mut r = record(100, 20);
        r.input = Some(vec![0.0; 100]);
        let e = StepRecord::from_record(&r, &StepOptions::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "no step: lines 2–101: the input column input stays at zero"
        );
    }

    #[test]
    fn resampling_irregular_grid() {
        let time = vec![0.0, 1.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let y: Vec<f64> = time.iter().map(|t| 2.0 * t).collect();
        let r = Record::from_samples(time, None, y).unwrap();
        let g = prepare_grid(&r, None, Resample::Auto).unwrap();
        assert_eq!(g.len(), 9);
        for (t, y) in g.time.iter().zip(&g.output) {
            assert!((y - 2.0 * t).abs() < 1e-12);
        }
        assert_eq!(g.lines[2], 4); // t = 2 is nearest the row of t = 2.5
    }

    #[test]
    fn plateau_detection() {
        // A ramp that clips at 1.0 at t = 0.6 s.
        let n = 1000;
        let time: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let y: Vec<f64> = time.iter().map(|t| (t / 0.6).min(1.0)).collect();
        let s = StepRecord::new(time, y, 1.0, 0.0).unwrap();
        let k = saturation_index(&s, 0.1).unwrap();
        assert!((560..=600).contains(&k), "{k}");
        // A ramp that never saturates has no plateau.
        let time: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let y: Vec<f64> = time.clone();
        let s = StepRecord::new(time, y, 1.0, 0.0).unwrap();
        assert_eq!(saturation_index(&s, 0.1), None);
    }
}
