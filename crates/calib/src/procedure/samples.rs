//! The checks every procedure runs on a run or pose before trusting its
//! average: enough samples, none saturated, none non-finite, steady.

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
}

/// What [`check_steady`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunStats {
    /// Mean of all samples, counts.
    pub mean_counts: f64,
    /// Standard deviation, counts.
    pub sigma_counts: f64,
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
    if sigma > limits.max_sigma_counts {
        return Err(FitError::NotStatic {
            what: format!("{what} (sample spread)"),
            spread: sigma,
            limit: limits.max_sigma_counts,
            unit: "counts",
        });
    }
    let half = v.len() / 2;
    let (m1, _) = mean_sigma(&v[..half]);
    let (m2, _) = mean_sigma(&v[half..]);
    let drift = m2 - m1;
    if drift.abs() > limits.max_drift_counts {
        return Err(FitError::NotStatic {
            what: format!("{what} (drift between halves)"),
            spread: drift.abs(),
            limit: limits.max_drift_counts,
            unit: "counts",
        });
    }
    Ok(RunStats {
        mean_counts: mean,
        sigma_counts: sigma,
        drift_counts: drift,
        samples: counts.len(),
    })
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
    };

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
