//! The checks every procedure runs on a run or pose before trusting its
//! average: enough samples, none saturated, none non-finite, steady.

use super::flat_line::{FlatLineSettings, find_flat_line};
use crate::error::FitError;
use crate::model::at_adc_limit;

/// Mean and (population) standard deviation.
pub fn mean_sigma(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Counts as `f64`.
pub fn to_f64(counts: &[u16]) -> Vec<f64> {
    counts.iter().map(|&c| f64::from(c)).collect()
}

/// How a run or pose is reduced to one value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunAverage {
    /// The mean of every sample: right for runs whose spread is the signal
    /// itself (a wobbling drill).
    Mean,
    /// The mean within a fixed band around the centre, iterated from the
    /// plain mean: drops outliers such as the 33 Hz LED spikes (2–6
    /// counts) while a band several noise sigmas wide leaves the noise
    /// itself untruncated, so the estimate stays unbiased.
    BandMean {
        /// Half-width of the band, counts.
        halfwidth_counts: f64,
    },
    /// The thesis' shrinking-band flat-line detector (2.3.4). Its final
    /// band is about one LSB wide, so on quantised noise around a
    /// non-integer centre it can shift the value by tenths of a count.
    FlatLine(FlatLineSettings),
}

/// The mean of `values` within `halfwidth` of a centre that is iterated
/// from the plain mean until it settles.
pub fn band_mean(values: &[f64], halfwidth: f64) -> (f64, f64, usize) {
    let (mut centre, mut sigma) = mean_sigma(values);
    let mut kept = values.len();
    for _ in 0..20 {
        let inside: Vec<f64> = values
            .iter()
            .copied()
            .filter(|v| (v - centre).abs() <= halfwidth)
            .collect();
        if inside.is_empty() {
            break;
        }
        let (m, s) = mean_sigma(&inside);
        kept = inside.len();
        sigma = s;
        let done = (m - centre).abs() < 1e-9;
        centre = m;
        if done {
            break;
        }
    }
    (centre, sigma, kept)
}

/// Limits on one steady run or pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyLimits {
    /// Fewest samples accepted.
    pub min_samples: usize,
    /// Largest standard deviation of the samples, counts.
    pub max_sigma_counts: f64,
    /// Largest difference between the means of the first and second half,
    /// counts (a drifting drill, a node still settling).
    pub max_drift_counts: f64,
    /// How the run's value is taken.
    pub average: RunAverage,
}

/// What [`check_steady`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunStats {
    /// The run's value by its [`RunAverage`], counts.
    pub mean_counts: f64,
    /// Standard deviation of the samples the value was taken from, counts.
    pub sigma_counts: f64,
    /// Samples the value was taken from (all, or those within the band).
    pub samples_used: usize,
    /// Second-half mean minus first-half mean, counts.
    pub drift_counts: f64,
    /// Samples.
    pub samples: usize,
}

/// Refuses a run that is too short, saturated or not steady; returns its
/// statistics otherwise.
pub fn check_steady(
    what: &str,
    counts: &[u16],
    limits: &SteadyLimits,
) -> Result<RunStats, FitError> {
    if counts.len() < limits.min_samples.max(2) {
        return Err(FitError::TooFewPoints {
            what: what.to_owned(),
            count: counts.len(),
            needed: limits.min_samples.max(2),
        });
    }
    let saturated = counts.iter().filter(|&&c| at_adc_limit(c)).count();
    if saturated > 0 {
        return Err(FitError::Saturated {
            what: what.to_owned(),
            count: saturated,
            total: counts.len(),
        });
    }
    let v = to_f64(counts);
    let (mean, sigma) = mean_sigma(&v);
    check_spread(
        what,
        "sample spread",
        sigma,
        limits.max_sigma_counts,
        "counts",
    )?;
    let half = v.len() / 2;
    let (m1, _) = mean_sigma(&v[..half]);
    let (m2, _) = mean_sigma(&v[half..]);
    let drift = m2 - m1;
    check_spread(
        what,
        "drift between halves",
        drift.abs(),
        limits.max_drift_counts,
        "counts",
    )?;
    let (value, spread, used) = match &limits.average {
        RunAverage::Mean => (mean, sigma, v.len()),
        RunAverage::BandMean { halfwidth_counts } => band_mean(&v, *halfwidth_counts),
        RunAverage::FlatLine(fl) => {
            let f = find_flat_line(what, &v, fl)?;
            (f.at_rest, f.sigma, f.samples_in_band)
        }
    };
    Ok(RunStats {
        mean_counts: value,
        sigma_counts: spread,
        samples_used: used,
        drift_counts: drift,
        samples: counts.len(),
    })
}

/// Refuses a recording whose `spread` exceeds `limit`: the
/// [`FitError::NotStatic`] names it "`what` (`why`)".
pub fn check_spread(
    what: &str,
    why: &str,
    spread: f64,
    limit: f64,
    unit: &'static str,
) -> Result<(), FitError> {
    if spread > limit {
        return Err(FitError::NotStatic {
            what: format!("{what} ({why})"),
            spread,
            limit,
            unit,
        });
    }
    Ok(())
}

/// Refuses a non-finite reference value.
pub fn check_finite(what: &str, v: f64) -> Result<f64, FitError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(FitError::NonFinite {
            what: what.to_owned(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: SteadyLimits = SteadyLimits {
        min_samples: 10,
        max_sigma_counts: 2.0,
        max_drift_counts: 0.5,
        average: RunAverage::Mean,
    };

    #[test]
    fn band_mean_drops_spikes_only() {
        // Noise between 511 and 513 (mean 511.9), every 30th sample a +5 spike.
        let v: Vec<f64> = (0..3000)
            .map(|i| {
                let base = [
                    511.0, 512.0, 512.0, 513.0, 511.0, 512.0, 512.0, 512.0, 511.0, 513.0,
                ][i % 10];
                if i % 30 == 7 { base + 5.0 } else { base }
            })
            .collect();
        let (plain, _) = mean_sigma(&v);
        let (m, _, kept) = band_mean(&v, 2.5);
        assert!(plain > 512.05);
        assert!((m - 511.9).abs() < 0.02, "{m}");
        assert_eq!(kept, 2900);
    }

    #[test]
    fn steady_run_passes() {
        let c: Vec<u16> = (0..100).map(|i| 500 + (i % 2)).collect();
        let s = check_steady("run", &c, &LIMITS).unwrap();
        assert!((s.mean_counts - 500.5).abs() < 1e-12);
    }

    #[test]
    fn refusals_say_why() {
        let sat: Vec<u16> = (0..100).map(|i| if i == 7 { 1023 } else { 500 }).collect();
        assert!(matches!(
            check_steady("run", &sat, &LIMITS),
            Err(FitError::Saturated { count: 1, .. })
        ));
        let ramp: Vec<u16> = (0..100).map(|i| 500 + i / 20).collect();
        let e = check_steady("run", &ramp, &LIMITS).unwrap_err();
        assert!(matches!(e, FitError::NotStatic { .. }), "{e}");
        assert!(e.to_string().contains("drift"));
        assert!(matches!(
            check_steady("run", &[500; 3], &LIMITS),
            Err(FitError::TooFewPoints { needed: 10, .. })
        ));
        let noisy: Vec<u16> = (0..100)
            .map(|i| if i % 2 == 0 { 490 } else { 510 })
            .collect();
        assert!(matches!(
            check_steady("run", &noisy, &LIMITS),
            Err(FitError::NotStatic { .. })
        ));
    }
}
