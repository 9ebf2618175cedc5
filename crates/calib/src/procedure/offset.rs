//! Offset recalibration (thesis 2.3.4): the drill or turntable fit leaves
//! offsets that can be far off (the thesis saw 20 g), so the at-rest value
//! is found again in a real recording with the flat-line detector, and the
//! channel's offset moved to it. Its sigma is the NODE_OFFSET_DATA entry.

use super::flat_line::{FlatLine, FlatLineSettings, find_flat_line};
use super::samples::{check_spread, to_f64};
use crate::error::FitError;
use crate::model::{ChannelCal, at_adc_limit};

/// A recalibrated offset.
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetRecalibration {
    /// The channel with its new offset and offset sigma.
    pub channel: ChannelCal,
    /// New offset minus old, counts.
    pub shift_counts: f64,
    /// The detector's result (bands, samples at rest).
    pub flat_line: FlatLine,
}

/// Settings for [`recalibrate_offset`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetSettings {
    /// The flat-line detector.
    pub flat_line: FlatLineSettings,
    /// Largest sigma of the at-rest samples accepted, counts.
    pub max_sigma_counts: f64,
    /// Largest fraction of samples at the ADC limits accepted (motion may
    /// saturate; the at-rest value must not).
    pub max_saturated_fraction: f64,
}

impl Default for OffsetSettings {
    fn default() -> Self {
        Self {
            flat_line: FlatLineSettings::default(),
            max_sigma_counts: 3.0,
            max_saturated_fraction: 0.2,
        }
    }
}

/// Moves `channel`'s offset to the at-rest value of `counts`, where the
/// physical value at rest is `at_rest_si` (0 for a gyroscope; the gravity
/// component for an accelerometer axis).
pub fn recalibrate_offset(
    what: &str,
    channel: &ChannelCal,
    counts: &[u16],
    at_rest_si: f64,
    settings: &OffsetSettings,
) -> Result<OffsetRecalibration, FitError> {
    let saturated = counts.iter().filter(|&&c| at_adc_limit(c)).count();
    if saturated as f64 > settings.max_saturated_fraction * counts.len() as f64 {
        return Err(FitError::Saturated {
            what: what.to_owned(),
            count: saturated,
            total: counts.len(),
        });
    }
    let flat_line = find_flat_line(what, &to_f64(counts), &settings.flat_line)?;
    if at_adc_limit(flat_line.at_rest.round().clamp(0.0, 1023.0) as u16) {
        return Err(FitError::Saturated {
            what: format!("{what} (at-rest value)"),
            count: flat_line.samples_in_band,
            total: counts.len(),
        });
    }
    check_spread(
        what,
        "at-rest samples",
        flat_line.sigma,
        settings.max_sigma_counts,
        "counts",
    )?;
    let offset = flat_line.at_rest - channel.slope_counts_per_si * at_rest_si;
    Ok(OffsetRecalibration {
        channel: ChannelCal {
            slope_counts_per_si: channel.slope_counts_per_si,
            offset_counts: offset,
            offset_sigma_counts: Some(flat_line.sigma),
        },
        shift_counts: offset - channel.offset_counts,
        flat_line,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_the_offset_to_rest() {
        let old = ChannelCal::new(97.0, 540.0).unwrap();
        let mut c: Vec<u16> = (0..5000).map(|i| 511 + (i % 3) as u16).collect();
        c.extend((0..1500).map(|i| (512.0 + 400.0 * (i as f64 * 0.02).sin()) as u16));
        let r = recalibrate_offset("gyro x", &old, &c, 0.0, &OffsetSettings::default()).unwrap();
        assert!((r.channel.offset_counts - 512.0).abs() < 0.3);
        assert!((r.shift_counts + 28.0).abs() < 0.3);
        assert!(r.channel.offset_sigma_counts.unwrap() < 1.0);
    }

    #[test]
    fn saturated_rest_is_refused() {
        let old = ChannelCal::new(97.0, 512.0).unwrap();
        let c = vec![1023u16; 100];
        assert!(matches!(
            recalibrate_offset("gyro x", &old, &c, 0.0, &OffsetSettings::default()),
            Err(FitError::Saturated { .. })
        ));
    }
}
