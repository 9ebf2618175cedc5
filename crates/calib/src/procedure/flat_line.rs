//! The thesis' flat-line detector (2.3.4): the at-rest value of a channel
//! in a recording that also holds motion. Take the mean of everything, keep
//! only the samples within a band around it, take their mean, and repeat
//! with ever narrower bands, so that fast movements stop pulling the mean.
//!
//! Used for offset recalibration ([`super::offset`]) and for each static
//! pose of the accelerometer fit ([`super::acc_static`]).

use super::samples::mean_sigma;
use crate::error::FitError;

/// How the bands shrink.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatLineSettings {
    /// First band half-width, in standard deviations of all the data.
    pub initial_halfwidth_sigmas: f64,
    /// Each band is this fraction of the previous one (0 < shrink < 1).
    pub shrink: f64,
    /// Stop once the half-width is below this (in the data's unit; for
    /// counts, about one LSB: narrower bands only see quantisation).
    pub min_halfwidth: f64,
    /// Stop before a band would keep fewer than this fraction of all the
    /// samples; if even the first band does, there is no flat line.
    pub min_fraction: f64,
    /// Most iterations.
    pub max_iterations: usize,
}

impl Default for FlatLineSettings {
    fn default() -> Self {
        Self {
            initial_halfwidth_sigmas: 1.0,
            shrink: 0.6,
            min_halfwidth: 1.5,
            min_fraction: 0.05,
            max_iterations: 30,
        }
    }
}

/// One band the detector used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Band centre (the previous mean).
    pub centre: f64,
    /// Half-width.
    pub halfwidth: f64,
    /// Samples inside.
    pub inside: usize,
}

/// The at-rest value and how sure it is.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatLine {
    /// The at-rest value (mean within the last band).
    pub at_rest: f64,
    /// Standard deviation of the samples within the last band.
    pub sigma: f64,
    /// Samples within the last band.
    pub samples_in_band: usize,
    /// All samples.
    pub samples: usize,
    /// Every band, widest first (Figure 2.7's boundaries).
    pub bands: Vec<Band>,
}

/// Finds the flat line of `data` (counts or SI values).
pub fn find_flat_line(
    what: &str,
    data: &[f64],
    settings: &FlatLineSettings,
) -> Result<FlatLine, FitError> {
    if data.len() < 2 {
        return Err(FitError::TooFewPoints {
            what: what.to_owned(),
            count: data.len(),
            needed: 2,
        });
    }
    if data.iter().any(|v| !v.is_finite()) {
        return Err(FitError::NonFinite {
            what: what.to_owned(),
        });
    }
    let (mut centre, sigma_all) = mean_sigma(data);
    let mut result = FlatLine {
        at_rest: centre,
        sigma: sigma_all,
        samples_in_band: data.len(),
        samples: data.len(),
        bands: Vec::new(),
    };
    let mut halfwidth = settings.initial_halfwidth_sigmas * sigma_all;
    let min_inside = ((settings.min_fraction * data.len() as f64).ceil() as usize).max(2);
    let mut inside = Vec::with_capacity(data.len());
    for _ in 0..settings.max_iterations {
        if halfwidth < settings.min_halfwidth {
            // The first band may already be narrower than one LSB: a constant
            // channel; use it as it is.
            break;
        }
        inside.clear();
        inside.extend(
            data.iter()
                .copied()
                .filter(|v| (v - centre).abs() <= halfwidth),
        );
        if inside.len() < min_inside {
            if result.bands.is_empty() {
                return Err(FitError::NotStatic {
                    what: format!("{what} (no flat line)"),
                    spread: inside.len() as f64 / data.len() as f64,
                    limit: settings.min_fraction,
                    unit: "of samples at rest",
                });
            }
            break;
        }
        let (m, s) = mean_sigma(&inside);
        result.bands.push(Band {
            centre,
            halfwidth,
            inside: inside.len(),
        });
        result.at_rest = m;
        result.sigma = s;
        result.samples_in_band = inside.len();
        centre = m;
        halfwidth *= settings.shrink;
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_rest_under_motion() {
        // 70 % at rest at 508 with ±1 count noise, 30 % large swings upward.
        let mut d: Vec<f64> = (0..7000).map(|i| 508.0 + ((i % 3) as f64 - 1.0)).collect();
        d.extend((0..3000).map(|i| 508.0 + 200.0 * ((i as f64) * 0.01).sin().abs()));
        let (mean_all, _) = mean_sigma(&d);
        assert!(mean_all > 530.0);
        let f = find_flat_line("gyro x", &d, &FlatLineSettings::default()).unwrap();
        assert!((f.at_rest - 508.0).abs() < 0.5, "{}", f.at_rest);
        assert!(f.bands.len() >= 2);
        assert!(f.bands.windows(2).all(|w| w[1].halfwidth < w[0].halfwidth));
    }

    #[test]
    fn constant_data_is_its_own_rest() {
        let f = find_flat_line("c", &[512.0; 50], &FlatLineSettings::default()).unwrap();
        assert_eq!(f.at_rest, 512.0);
        assert_eq!(f.sigma, 0.0);
    }

    #[test]
    fn nan_is_refused() {
        assert!(matches!(
            find_flat_line("c", &[1.0, f64::NAN], &FlatLineSettings::default()),
            Err(FitError::NonFinite { .. })
        ));
    }
}
