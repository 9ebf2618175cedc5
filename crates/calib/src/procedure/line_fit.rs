//! The least-squares line `counts = offset + slope × reference_si` through
//! per-run averages, its residuals, and the quality verdict every
//! one-axis procedure reports.

use super::samples::{SteadyLimits, check_finite, check_steady};
use crate::error::{FitError, Sign};
use crate::model::ChannelCal;

/// One averaged run or pose and how far the fitted line misses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitPoint {
    /// The true physical value, SI.
    pub reference_si: f64,
    /// Mean of the run, counts.
    pub mean_counts: f64,
    /// Standard deviation of the run's samples, counts.
    pub sigma_counts: f64,
    /// Samples averaged.
    pub samples: usize,
    /// Mean minus fitted line, counts.
    pub residual_counts: f64,
    /// The residual as a physical error, SI.
    pub residual_si: f64,
}

/// How good a fit is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Worst residual at most half the threshold.
    Good,
    /// Worst residual between half the threshold and the threshold.
    Marginal,
}

/// The quality of a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// Largest absolute residual, SI.
    pub worst_residual_si: f64,
    /// RMS residual, SI.
    pub rms_residual_si: f64,
    /// Standard error of the slope relative to the slope.
    pub slope_rel_std_error: f64,
    /// Worst residual relative to the largest reference magnitude, percent:
    /// the "precision" of thesis 2.3.6 (it claims 0.2 %).
    pub precision_pct: f64,
    /// The verdict against the procedure's threshold.
    pub verdict: Verdict,
}

/// A fitted line through averaged runs.
#[derive(Debug, Clone, PartialEq)]
pub struct LineFit {
    /// The fitted channel (slope, offset; no sigma).
    pub channel: ChannelCal,
    /// Standard error of the offset, counts.
    pub offset_std_error_counts: f64,
    /// Every point with its residual.
    pub points: Vec<FitPoint>,
    /// Residual summary and verdict.
    pub quality: Quality,
    /// Runs left out of the fit and why (saturated runs, when the
    /// procedure's settings skip them rather than refuse).
    pub excluded: Vec<FitError>,
}

/// What a line fit must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineCriteria {
    /// Fewest points (runs or poses).
    pub min_points: usize,
    /// The slope sign the axis must show, if known.
    pub expected_sign: Option<Sign>,
    /// Largest absolute residual accepted, SI.
    pub max_residual_si: f64,
    /// SI unit, for messages.
    pub unit: &'static str,
}

/// An averaged run before fitting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Averaged {
    /// True value, SI.
    pub reference_si: f64,
    /// Mean, counts.
    pub mean_counts: f64,
    /// Standard deviation, counts.
    pub sigma_counts: f64,
    /// Samples.
    pub samples: usize,
}

/// The runs of a rate or drill calibration, averaged one by one; saturated
/// runs are listed instead when the settings allow skipping them.
#[derive(Debug, Default)]
pub struct RunCollector {
    /// Runs averaged so far.
    pub averaged: Vec<Averaged>,
    /// Saturated runs left out, with why.
    pub excluded: Vec<FitError>,
}

impl RunCollector {
    /// Averages one steady run against its true value, or lists it as
    /// excluded if it is saturated and `skip_saturated` is set.
    pub fn push(
        &mut self,
        label: &str,
        reference_si: f64,
        counts: &[u16],
        limits: &SteadyLimits,
        skip_saturated: bool,
    ) -> Result<(), FitError> {
        match check_steady(label, counts, limits) {
            Err(e @ FitError::Saturated { .. }) if skip_saturated => {
                self.excluded.push(e);
                Ok(())
            }
            Err(e) => Err(e),
            Ok(stats) => {
                self.averaged.push(Averaged {
                    reference_si,
                    mean_counts: stats.mean_counts,
                    sigma_counts: stats.sigma_counts,
                    samples: stats.samples_used,
                });
                Ok(())
            }
        }
    }
}

/// Fits a rate or drill calibration: each run (its label, true value in SI and
/// counts, or the error that refuses it) checked finite and averaged under `limits`
/// in order, saturated ones listed instead when `skip_saturated` is set, then the
/// line against `criteria` with the runs left out in [`LineFit::excluded`].
pub fn fit_runs<'a>(
    what: &str,
    runs: impl IntoIterator<Item = Result<(String, f64, &'a [u16]), FitError>>,
    limits: &SteadyLimits,
    skip_saturated: bool,
    criteria: &LineCriteria,
) -> Result<LineFit, FitError> {
    let mut runs_in = RunCollector::default();
    for run in runs {
        let (label, reference, counts) = run?;
        let reference_si = check_finite(&label, reference)?;
        runs_in.push(&label, reference_si, counts, limits, skip_saturated)?;
    }
    let mut fit = fit_line(what, &runs_in.averaged, criteria)?;
    fit.excluded = runs_in.excluded;
    Ok(fit)
}

/// Fits the line, checks it against the criteria.
pub fn fit_line(
    what: &str,
    runs: &[Averaged],
    criteria: &LineCriteria,
) -> Result<LineFit, FitError> {
    let needed = criteria.min_points.max(2);
    if runs.len() < needed {
        return Err(FitError::TooFewPoints {
            what: what.to_owned(),
            count: runs.len(),
            needed,
        });
    }
    if runs
        .iter()
        .any(|r| !r.reference_si.is_finite() || !r.mean_counts.is_finite())
    {
        return Err(FitError::NonFinite {
            what: what.to_owned(),
        });
    }
    let n = runs.len() as f64;
    let mx = runs.iter().map(|r| r.reference_si).sum::<f64>() / n;
    let my = runs.iter().map(|r| r.mean_counts).sum::<f64>() / n;
    let sxx: f64 = runs.iter().map(|r| (r.reference_si - mx).powi(2)).sum();
    let sxy: f64 = runs
        .iter()
        .map(|r| (r.reference_si - mx) * (r.mean_counts - my))
        .sum();
    let span = runs
        .iter()
        .map(|r| r.reference_si.abs())
        .fold(0.0_f64, f64::max);
    if sxx <= 1e-18 * span.max(1.0).powi(2) * n {
        return Err(FitError::Degenerate {
            what: what.to_owned(),
            why: "every run has the same reference value",
        });
    }
    let slope = sxy / sxx;
    let offset = my - slope * mx;
    if slope == 0.0 || !slope.is_finite() {
        return Err(FitError::Degenerate {
            what: what.to_owned(),
            why: "the counts do not change with the reference",
        });
    }
    if let Some(expected) = criteria.expected_sign
        && Sign::of(slope) != expected
    {
        return Err(FitError::SignContradiction {
            what: what.to_owned(),
            slope,
            expected,
        });
    }
    let points: Vec<FitPoint> = runs
        .iter()
        .map(|r| {
            let residual_counts = r.mean_counts - (offset + slope * r.reference_si);
            FitPoint {
                reference_si: r.reference_si,
                mean_counts: r.mean_counts,
                sigma_counts: r.sigma_counts,
                samples: r.samples,
                residual_counts,
                residual_si: residual_counts / slope,
            }
        })
        .collect();
    let ss_res: f64 = points.iter().map(|p| p.residual_counts.powi(2)).sum();
    let dof = (runs.len() as f64 - 2.0).max(1.0);
    let s2 = ss_res / dof;
    let slope_se = (s2 / sxx).sqrt();
    let offset_se = (s2 * (1.0 / n + mx * mx / sxx)).sqrt();
    let worst = points
        .iter()
        .map(|p| p.residual_si.abs())
        .fold(0.0_f64, f64::max);
    let rms = (points.iter().map(|p| p.residual_si.powi(2)).sum::<f64>() / n).sqrt();
    if worst > criteria.max_residual_si {
        return Err(FitError::ResidualsTooLarge {
            what: what.to_owned(),
            worst,
            limit: criteria.max_residual_si,
            unit: criteria.unit,
        });
    }
    let verdict = if worst <= 0.5 * criteria.max_residual_si {
        Verdict::Good
    } else {
        Verdict::Marginal
    };
    Ok(LineFit {
        channel: ChannelCal {
            slope_counts_per_si: slope,
            offset_counts: offset,
            offset_sigma_counts: None,
        },
        offset_std_error_counts: offset_se,
        points,
        quality: Quality {
            worst_residual_si: worst,
            rms_residual_si: rms,
            slope_rel_std_error: (slope_se / slope).abs(),
            precision_pct: if span > 0.0 {
                100.0 * worst / span
            } else {
                0.0
            },
            verdict,
        },
        excluded: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(x: f64, y: f64) -> Averaged {
        Averaged {
            reference_si: x,
            mean_counts: y,
            sigma_counts: 0.0,
            samples: 100,
        }
    }

    const CRIT: LineCriteria = LineCriteria {
        min_points: 3,
        expected_sign: Some(Sign::Negative),
        max_residual_si: 0.1,
        unit: "m/s²",
    };

    #[test]
    fn exact_line_is_recovered() {
        let runs: Vec<_> = [-9.8, 0.0, 9.8]
            .iter()
            .map(|&x| run(x, 510.0 - 6.5 * x))
            .collect();
        let f = fit_line("acc x", &runs, &CRIT).unwrap();
        assert!((f.channel.slope_counts_per_si + 6.5).abs() < 1e-12);
        assert!((f.channel.offset_counts - 510.0).abs() < 1e-12);
        assert_eq!(f.quality.verdict, Verdict::Good);
    }

    #[test]
    fn wrong_sign_is_refused() {
        let runs: Vec<_> = [-9.8, 0.0, 9.8]
            .iter()
            .map(|&x| run(x, 510.0 + 6.5 * x))
            .collect();
        assert!(matches!(
            fit_line("acc x", &runs, &CRIT),
            Err(FitError::SignContradiction { .. })
        ));
    }

    #[test]
    fn bad_point_is_refused() {
        let mut runs: Vec<_> = [-9.8, 0.0, 9.8, 4.9]
            .iter()
            .map(|&x| run(x, 510.0 - 6.5 * x))
            .collect();
        runs[1].mean_counts += 5.0;
        assert!(matches!(
            fit_line("acc x", &runs, &CRIT),
            Err(FitError::ResidualsTooLarge { .. })
        ));
    }

    #[test]
    fn one_reference_is_degenerate() {
        let runs = vec![run(1.0, 500.0); 3];
        assert!(matches!(
            fit_line("acc x", &runs, &CRIT),
            Err(FitError::Degenerate { .. })
        ));
        assert!(matches!(
            fit_line("acc x", &runs[..1], &CRIT),
            Err(FitError::TooFewPoints { .. })
        ));
    }
}
