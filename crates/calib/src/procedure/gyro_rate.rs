//! Gyroscope rate fits (thesis 2.3.2 and 2.3.6): spin the node about one
//! axis at several known rates, take the true rate from a tachometer over N
//! reflective stripes (ω = ω_tach / N, eq. 2.12), average each run, and fit
//! a least-squares line per axis.
//!
//! A turntable is steady and gives the low-range gyroscopes their 0.2 %
//! (thesis); the drill reaches ±10000 °/s for the high range but wobbles, so
//! its preset allows more spread and larger residuals.

use super::line_fit::{LineCriteria, LineFit, fit_runs};
use super::samples::{RunAverage, SteadyLimits};
use crate::error::{FitError, Sign};
use std::f64::consts::PI;

/// One constant-rate run about the axis being calibrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateRun<'a> {
    /// Tachometer reading, stripe passes per minute, signed: positive when
    /// the node turns right-handed about the +axis being calibrated.
    pub tach_per_min: f64,
    /// Reflective stripes on the platter or chuck (≥ 1).
    pub stripes: u32,
    /// The axis channel's counts during the run.
    pub counts: &'a [u16],
}

impl RateRun<'_> {
    /// The true rate, rad/s: tachometer over stripes, rev/min to rad/s.
    pub fn true_rate_rad_s(&self) -> f64 {
        self.tach_per_min / f64::from(self.stripes.max(1)) * 2.0 * PI / 60.0
    }
}

/// What a rate fit accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateFitSettings {
    /// Limits on each run.
    pub run: SteadyLimits,
    /// Fewest runs.
    pub min_runs: usize,
    /// Largest residual, rad/s.
    pub max_residual_rad_s: f64,
    /// The slope sign this axis must show (from the nominal calibration).
    pub expected_sign: Option<Sign>,
    /// Leave out runs with samples at the ADC limits (listed in
    /// [`LineFit::excluded`]) instead of refusing the fit: runs near full
    /// scale clip on channels whose slope or offset is off nominal.
    pub skip_saturated_runs: bool,
}

impl RateFitSettings {
    /// A turntable for the low-range gyroscopes: steady, so tight limits
    /// (residuals under 0.2 % of 300 °/s), and a band mean that drops LED
    /// spikes. Three runs suffice (0 and ±200 °/s when ±300 °/s clip).
    pub fn turntable() -> Self {
        Self {
            run: SteadyLimits {
                min_samples: 200,
                max_sigma_counts: 3.0,
                max_drift_counts: 0.5,
                average: RunAverage::BandMean {
                    halfwidth_counts: 2.5,
                },
            },
            min_runs: 3,
            max_residual_rad_s: 0.002 * 300f64.to_radians(),
            expected_sign: None,
            skip_saturated_runs: true,
        }
    }

    /// A drill for the high-range gyroscopes: wobble and speed variation,
    /// residuals under 1 % of 10000 °/s; the plain mean, since the spread
    /// is the wobble itself.
    pub fn drill() -> Self {
        Self {
            run: SteadyLimits {
                min_samples: 200,
                max_sigma_counts: 8.0,
                max_drift_counts: 1.5,
                average: RunAverage::Mean,
            },
            min_runs: 4,
            max_residual_rad_s: 0.01 * 10_000f64.to_radians(),
            expected_sign: None,
            skip_saturated_runs: true,
        }
    }

    /// The same settings with an expected slope sign.
    pub fn expecting(mut self, sign: Sign) -> Self {
        self.expected_sign = Some(sign);
        self
    }
}

/// Fits one gyroscope axis from its runs. `what` names the axis in errors
/// ("node 3 low gyro x").
pub fn fit_gyro_rate(
    what: &str,
    runs: &[RateRun<'_>],
    settings: &RateFitSettings,
) -> Result<LineFit, FitError> {
    let runs_in = runs.iter().enumerate().map(|(i, r)| {
        let label = format!(
            "{what}, run {i} ({:+.1} °/s)",
            r.true_rate_rad_s().to_degrees()
        );
        if r.stripes == 0 {
            return Err(FitError::Degenerate {
                what: label,
                why: "a tachometer over zero stripes",
            });
        }
        Ok((label, r.true_rate_rad_s(), r.counts))
    });
    fit_runs(
        what,
        runs_in,
        &settings.run,
        settings.skip_saturated_runs,
        &LineCriteria {
            min_points: settings.min_runs,
            expected_sign: settings.expected_sign,
            max_residual_si: settings.max_residual_rad_s,
            unit: "rad/s",
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ChannelCal;

    fn run_counts(cal: &ChannelCal, omega: f64, n: usize) -> Vec<u16> {
        // A dither of ±1 count makes the average resolve below one LSB.
        (0..n)
            .map(|i| cal.to_adc(omega + ((i % 5) as f64 - 2.0) * 0.4 / cal.slope_counts_per_si))
            .collect()
    }

    #[test]
    fn recovers_a_turntable_calibration() {
        let truth = ChannelCal::new(-92.0, 515.3).unwrap();
        let rates_dps = [-280.0, -200.0, 0.0, 200.0, 280.0];
        let data: Vec<(f64, Vec<u16>)> = rates_dps
            .iter()
            .map(|&d: &f64| {
                let tach = d / 360.0 * 60.0 * 4.0;
                (tach, run_counts(&truth, d.to_radians(), 2000))
            })
            .collect();
        let runs: Vec<RateRun> = data
            .iter()
            .map(|(t, c)| RateRun {
                tach_per_min: *t,
                stripes: 4,
                counts: c,
            })
            .collect();
        let fit = fit_gyro_rate(
            "low gyro x",
            &runs,
            &RateFitSettings::turntable().expecting(Sign::Negative),
        )
        .unwrap();
        let rel = (fit.channel.slope_counts_per_si / truth.slope_counts_per_si - 1.0).abs();
        assert!(rel < 0.002, "slope off by {rel}");
        assert!((fit.channel.offset_counts - truth.offset_counts).abs() < 1.0);
        assert!(fit.quality.precision_pct < 0.2);
    }

    #[test]
    fn expected_sign_catches_a_wrong_axis() {
        let truth = ChannelCal::new(98.0, 512.0).unwrap();
        let data: Vec<Vec<u16>> = [-3.0, -1.0, 1.0, 3.0]
            .iter()
            .map(|&w| run_counts(&truth, w, 500))
            .collect();
        let runs: Vec<RateRun> = [-3.0f64, -1.0, 1.0, 3.0]
            .iter()
            .zip(&data)
            .map(|(&w, c)| RateRun {
                tach_per_min: w * 60.0 / (2.0 * PI),
                stripes: 1,
                counts: c,
            })
            .collect();
        let e = fit_gyro_rate(
            "low gyro y",
            &runs,
            &RateFitSettings::turntable().expecting(Sign::Negative),
        )
        .unwrap_err();
        assert!(matches!(e, FitError::SignContradiction { .. }), "{e}");
    }

    #[test]
    fn clipped_runs_are_skipped_or_refused() {
        let truth = ChannelCal::new(100.0, 520.0).unwrap();
        let data: Vec<(f64, Vec<u16>)> = [-5.0, -3.5, 0.0, 3.5, 5.2]
            .iter()
            .map(|&w| (w * 60.0 / (2.0 * PI), run_counts(&truth, w, 500)))
            .collect();
        let runs: Vec<RateRun> = data
            .iter()
            .map(|(t, c)| RateRun {
                tach_per_min: *t,
                stripes: 1,
                counts: c,
            })
            .collect();
        let fit = fit_gyro_rate("g", &runs, &RateFitSettings::turntable()).unwrap();
        assert_eq!(fit.excluded.len(), 1, "{:?}", fit.excluded);
        assert_eq!(fit.points.len(), 4);
        let strict = RateFitSettings {
            skip_saturated_runs: false,
            ..RateFitSettings::turntable()
        };
        assert!(matches!(
            fit_gyro_rate("g", &runs, &strict),
            Err(FitError::Saturated { .. })
        ));
    }

    #[test]
    fn zero_stripes_is_refused() {
        let c = vec![512u16; 500];
        let runs = [RateRun {
            tach_per_min: 10.0,
            stripes: 0,
            counts: &c,
        }; 4];
        assert!(matches!(
            fit_gyro_rate("g", &runs, &RateFitSettings::turntable()),
            Err(FitError::Degenerate { .. })
        ));
    }
}
