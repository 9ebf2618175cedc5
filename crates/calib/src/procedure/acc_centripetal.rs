//! High-range accelerometer fit on the drill (thesis 2.3.3): the sensing
//! axis lies along the radius, so the node feels the centripetal
//! acceleration ω²·r, which at a few thousand RPM and a lever arm of some
//! centimetres reaches 100 g. Eq. 2.11 gives the speed for a target:
//! ω_RPM = (30/π)·√(g·G/r).
//!
//! The specific force the accelerometer reads is the acceleration towards
//! the centre, so an axis pointing at the centre reads +ω²r and one
//! pointing away reads −ω²r.

use super::line_fit::{LineCriteria, LineFit, fit_runs};
use super::samples::{RunAverage, SteadyLimits};
use crate::error::{FitError, Sign};
use crate::model::STANDARD_GRAVITY_M_S2;
use std::f64::consts::PI;

/// Drill speed in RPM for `g_count` g of centripetal acceleration at
/// `radius_m` (eq. 2.11).
pub fn rpm_for_g(g_count: f64, radius_m: f64, gravity_m_s2: f64) -> f64 {
    (30.0 / PI) * (gravity_m_s2 * g_count / radius_m).sqrt()
}

/// One constant-speed drill run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinRun<'a> {
    /// Drill speed from the tachometer, rev/min (magnitude).
    pub rpm: f64,
    /// Distance from the rotation axis to the sensor, m.
    pub radius_m: f64,
    /// `Positive` if the sensing axis points towards the rotation axis.
    pub axis_toward_centre: Sign,
    /// Any static component along the axis (gravity on a tilted drill),
    /// m/s²; 0 for a vertical drill.
    pub static_m_s2: f64,
    /// The axis channel's counts during the run.
    pub counts: &'a [u16],
}

impl SpinRun<'_> {
    /// The specific force along the sensing axis, m/s².
    pub fn reference_m_s2(&self) -> f64 {
        let omega = self.rpm * PI / 30.0;
        self.axis_toward_centre.factor() * omega * omega * self.radius_m + self.static_m_s2
    }
}

/// What a drill fit accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinFitSettings {
    /// Limits on each run.
    pub run: SteadyLimits,
    /// Fewest runs.
    pub min_runs: usize,
    /// Largest residual, m/s² (default 1 % of 120 g).
    pub max_residual_m_s2: f64,
    /// The slope sign this axis must show.
    pub expected_sign: Option<Sign>,
    /// Leave out runs with samples at the ADC limits (listed in
    /// [`LineFit::excluded`]) instead of refusing the fit.
    pub skip_saturated_runs: bool,
}

impl Default for SpinFitSettings {
    fn default() -> Self {
        Self {
            // Drill wobble modulates ω², so the spread is signal: plain mean.
            run: SteadyLimits {
                min_samples: 200,
                max_sigma_counts: 12.0,
                max_drift_counts: 2.0,
                average: RunAverage::Mean,
            },
            min_runs: 4,
            max_residual_m_s2: 0.01 * 120.0 * STANDARD_GRAVITY_M_S2,
            expected_sign: None,
            skip_saturated_runs: true,
        }
    }
}

impl SpinFitSettings {
    /// The same settings with an expected slope sign.
    pub fn expecting(mut self, sign: Sign) -> Self {
        self.expected_sign = Some(sign);
        self
    }
}

/// Fits one high-range accelerometer axis from drill runs.
pub fn fit_acc_centripetal(
    what: &str,
    runs: &[SpinRun<'_>],
    settings: &SpinFitSettings,
) -> Result<LineFit, FitError> {
    let runs_in = runs.iter().enumerate().map(|(i, r)| {
        let label = format!("{what}, run {i} ({:.0} RPM at {:.3} m)", r.rpm, r.radius_m);
        if r.rpm < 0.0 || r.radius_m < 0.0 {
            return Err(FitError::Degenerate {
                what: label,
                why: "speed and radius are magnitudes",
            });
        }
        Ok((label, r.reference_m_s2(), r.counts))
    });
    fit_runs(
        what,
        runs_in,
        &settings.run,
        settings.skip_saturated_runs,
        &LineCriteria {
            min_points: settings.min_runs,
            expected_sign: settings.expected_sign,
            max_residual_si: settings.max_residual_m_s2,
            unit: "m/s²",
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ChannelCal;

    #[test]
    fn eq_2_11_round_trips() {
        let rpm = rpm_for_g(100.0, 0.1, 9.81);
        let run = SpinRun {
            rpm,
            radius_m: 0.1,
            axis_toward_centre: Sign::Positive,
            static_m_s2: 0.0,
            counts: &[],
        };
        assert!((run.reference_m_s2() - 981.0).abs() < 1e-9);
        // The thesis' bracket: about 945 RPM for 100 g at 10 cm.
        assert!((rpm - 945.7).abs() < 0.5, "{rpm}");
    }

    #[test]
    fn recovers_a_drill_calibration() {
        let truth = ChannelCal::new(0.43, 509.0).unwrap();
        let gs = [0.0, 25.0, 50.0, 75.0, 100.0];
        let data: Vec<(f64, Vec<u16>)> = gs
            .iter()
            .map(|&g| {
                let rpm = if g == 0.0 {
                    0.0
                } else {
                    rpm_for_g(g, 0.12, STANDARD_GRAVITY_M_S2)
                };
                let a = -g * STANDARD_GRAVITY_M_S2; // axis points outward
                let c = (0..1000)
                    .map(|i| {
                        truth.to_adc(a + ((i % 7) as f64 - 3.0) * 0.6 / truth.slope_counts_per_si)
                    })
                    .collect();
                (rpm, c)
            })
            .collect();
        let runs: Vec<SpinRun> = data
            .iter()
            .map(|(rpm, c)| SpinRun {
                rpm: *rpm,
                radius_m: 0.12,
                axis_toward_centre: Sign::Negative,
                static_m_s2: 0.0,
                counts: c,
            })
            .collect();
        let fit = fit_acc_centripetal(
            "high acc x",
            &runs,
            &SpinFitSettings::default().expecting(Sign::Positive),
        )
        .unwrap();
        let rel = (fit.channel.slope_counts_per_si / truth.slope_counts_per_si - 1.0).abs();
        assert!(rel < 0.01, "{rel}");
        assert!((fit.channel.offset_counts - truth.offset_counts).abs() < 1.0);
    }
}
