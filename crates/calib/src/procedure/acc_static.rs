//! Low-range accelerometer fit from static poses (thesis 2.3.5): gravity
//! is the reference. With the axis up the sensor reads +1 g of specific
//! force, down −1 g, horizontal 0 g, and with a precise fixture ±45° gives
//! ±0.707 g; a least-squares line through the pose averages gives slope and
//! offset.
//!
//! Each pose is averaged by a band mean by default (see
//! [`RunAverage::BandMean`]): it drops LED spikes but not noise, so on a
//! static pose it is unbiased; the thesis averaged each pose with its
//! flat-line detector ([`RunAverage::FlatLine`]), whose last band is about
//! one LSB wide and can shift quantised values by tenths of a count.
//! Either way the pose must be steady.

use super::line_fit::{Averaged, LineCriteria, LineFit, fit_line};
use super::samples::{RunAverage, SteadyLimits, check_finite, check_steady};
use crate::error::{FitError, Sign};
use crate::model::STANDARD_GRAVITY_M_S2;

/// One static pose of the axis being calibrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticPose<'a> {
    /// Specific force along the axis, in g: +1 axis up, −1 axis down,
    /// 0 horizontal, ±sin 45° on a 45° fixture.
    pub reference_g: f64,
    /// The axis channel's counts while the node rests in the pose.
    pub counts: &'a [u16],
}

/// What a static fit accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticFitSettings {
    /// Limits on each pose.
    pub pose: SteadyLimits,
    /// Fewest poses (3: +1, 0, −1 g).
    pub min_poses: usize,
    /// Local gravity, m/s².
    pub gravity_m_s2: f64,
    /// Largest residual, m/s².
    pub max_residual_m_s2: f64,
    /// The slope sign this axis must show.
    pub expected_sign: Option<Sign>,
}

impl Default for StaticFitSettings {
    fn default() -> Self {
        Self {
            pose: SteadyLimits {
                min_samples: 100,
                max_sigma_counts: 3.0,
                max_drift_counts: 0.5,
                average: RunAverage::BandMean {
                    halfwidth_counts: 2.5,
                },
            },
            min_poses: 3,
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
            // 0.2 % of full scale (6 g).
            max_residual_m_s2: 0.002 * 6.0 * STANDARD_GRAVITY_M_S2,
            expected_sign: None,
        }
    }
}

impl StaticFitSettings {
    /// The same settings with an expected slope sign.
    pub fn expecting(mut self, sign: Sign) -> Self {
        self.expected_sign = Some(sign);
        self
    }
}

/// Fits one accelerometer axis from its static poses.
pub fn fit_acc_static(
    what: &str,
    poses: &[StaticPose<'_>],
    settings: &StaticFitSettings,
) -> Result<LineFit, FitError> {
    let mut averaged = Vec::with_capacity(poses.len());
    for (i, p) in poses.iter().enumerate() {
        let label = format!("{what}, pose {i} ({:+.3} g)", p.reference_g);
        let reference_si = check_finite(&label, p.reference_g * settings.gravity_m_s2)?;
        if p.reference_g.abs() > 1.0 + 1e-9 {
            return Err(FitError::Degenerate {
                what: label,
                why: "a static pose cannot exceed 1 g along one axis",
            });
        }
        let stats = check_steady(&label, p.counts, &settings.pose)?;
        averaged.push(Averaged {
            reference_si,
            mean_counts: stats.mean_counts,
            sigma_counts: stats.sigma_counts,
            samples: stats.samples_used,
        });
    }
    fit_line(
        what,
        &averaged,
        &LineCriteria {
            min_points: settings.min_poses,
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

    fn pose_counts(cal: &ChannelCal, g: f64) -> Vec<u16> {
        (0..1000)
            .map(|i| {
                let dither = ((i * 7) % 11) as f64 / 11.0 * 2.0 - 1.0;
                cal.to_adc(g * STANDARD_GRAVITY_M_S2 + dither * 1.2 / cal.slope_counts_per_si.abs())
            })
            .collect()
    }

    #[test]
    fn three_and_five_point_fits_recover_the_line() {
        // Thesis Table 2.2, y axis: +1 g 575, 0 g 508, −1 g 440.
        let truth = ChannelCal::new(67.5 / STANDARD_GRAVITY_M_S2, 507.6).unwrap();
        let s = 45f64.to_radians().sin();
        for gs in [vec![1.0, 0.0, -1.0], vec![1.0, s, 0.0, -s, -1.0]] {
            let data: Vec<Vec<u16>> = gs.iter().map(|&g| pose_counts(&truth, g)).collect();
            let poses: Vec<StaticPose> = gs
                .iter()
                .zip(&data)
                .map(|(&g, c)| StaticPose {
                    reference_g: g,
                    counts: c,
                })
                .collect();
            let fit = fit_acc_static(
                "low acc y",
                &poses,
                &StaticFitSettings::default().expecting(Sign::Positive),
            )
            .unwrap();
            let rel = (fit.channel.slope_counts_per_si / truth.slope_counts_per_si - 1.0).abs();
            assert!(rel < 0.002, "slope {rel}");
            assert!((fit.channel.offset_counts - truth.offset_counts).abs() < 0.5);
        }
    }

    #[test]
    fn a_moving_pose_is_refused() {
        let truth = ChannelCal::new(6.9, 512.0).unwrap();
        let still = pose_counts(&truth, 1.0);
        let moving: Vec<u16> = (0..1000).map(|i| 512 + (i / 100) as u16 * 3).collect();
        let poses = [
            StaticPose {
                reference_g: 1.0,
                counts: &still,
            },
            StaticPose {
                reference_g: 0.0,
                counts: &moving,
            },
            StaticPose {
                reference_g: -1.0,
                counts: &still,
            },
        ];
        let e = fit_acc_static("low acc x", &poses, &StaticFitSettings::default()).unwrap_err();
        assert!(matches!(e, FitError::NotStatic { .. }), "{e}");
        assert!(e.to_string().contains("pose 1"));
    }

    #[test]
    fn more_than_one_g_is_refused() {
        let c = vec![600u16; 200];
        let poses = [StaticPose {
            reference_g: 1.5,
            counts: &c,
        }; 3];
        assert!(matches!(
            fit_acc_static("a", &poses, &StaticFitSettings::default()),
            Err(FitError::Degenerate { .. })
        ));
    }
}
