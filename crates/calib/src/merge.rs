//! The high/low range hand-over (thesis 4.4). Below 90 % of the low range
//! the precise low-range value is used; from there to the range limit the
//! value blends linearly into the high-range one; beyond it, or when the
//! low channel clipped, the high range alone. Unlike the thesis listing,
//! which only handled positive saturation, the blend is symmetric in
//! |value|, and the band is a setting.
//!
//! The limit of each axis is the smaller of the nominal range and what
//! that channel can really report before its ADC clamps (an offset off
//! mid-scale moves one side's clamp inward), less one LSB, so the blend is
//! finished before clipped values could enter it.

use crate::model::{NodeCalibration, Sensor, SensorCal};
use serde::{Deserialize, Serialize};

/// Where a delivered value came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum RangeSource {
    /// The low-range sensor alone.
    #[default]
    Low,
    /// A blend of both, inside the hand-over band.
    Blend,
    /// The high-range sensor, because the low one was beyond its range or
    /// clipped.
    High,
    /// The high-range sensor, because the low range had no sample here
    /// (the edges of a recording, or a gap of lost records).
    HighOnly,
}

/// Settings of the hand-over.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MergeSettings {
    /// Width of the blend band as a fraction of the low range, at its top
    /// (0.10: 5.4–6 g and 270–300 °/s, as the thesis).
    pub band_fraction: f64,
    /// Low-range accelerometer limit, m/s² (nominal 6 g).
    pub low_acc_limit_m_s2: f64,
    /// Low-range gyroscope limit, rad/s (nominal 300 °/s).
    pub low_gyro_limit_rad_s: f64,
}

impl Default for MergeSettings {
    fn default() -> Self {
        Self {
            band_fraction: 0.10,
            low_acc_limit_m_s2: Sensor::LowAcc.range_si(),
            low_gyro_limit_rad_s: Sensor::LowGyro.range_si(),
        }
    }
}

/// The weight of the low-range value for a low reading of magnitude
/// `|low|`: 1 below the band, 0 at and beyond the limit, linear between.
#[inline]
pub fn low_weight(low: f64, limit: f64, band_fraction: f64) -> f64 {
    let a = low.abs();
    let start = limit * (1.0 - band_fraction);
    if a <= start {
        1.0
    } else if a >= limit || limit <= start || limit.is_nan() {
        0.0
    } else {
        (limit - a) / (limit - start)
    }
}

/// One merged value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Merged {
    /// The value, SI.
    pub value: f64,
    /// Where it came from.
    pub source: RangeSource,
}

/// A low-range value at one instant, if the low range had one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowReading {
    /// Value, SI.
    pub value: f64,
    /// Whether it was computed from clipped counts.
    pub clipped: bool,
}

/// Merges one axis.
#[inline]
pub fn merge_axis(low: Option<LowReading>, high: f64, limit: f64, band_fraction: f64) -> Merged {
    let Some(low) = low else {
        return Merged {
            value: high,
            source: RangeSource::HighOnly,
        };
    };
    if low.clipped {
        return Merged {
            value: high,
            source: RangeSource::High,
        };
    }
    let w = low_weight(low.value, limit, band_fraction);
    if w >= 1.0 {
        Merged {
            value: low.value,
            source: RangeSource::Low,
        }
    } else if w <= 0.0 {
        Merged {
            value: high,
            source: RangeSource::High,
        }
    } else {
        Merged {
            value: w * low.value + (1.0 - w) * high,
            source: RangeSource::Blend,
        }
    }
}

/// The per-axis limits of one node, ready to merge its samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeMerger {
    acc_limit_m_s2: [f64; 3],
    gyro_limit_rad_s: [f64; 3],
    band_fraction: f64,
}

fn limits(cal: &SensorCal, nominal: f64) -> [f64; 3] {
    cal.axes
        .map(|a| nominal.min(a.symmetric_limit_si() - a.lsb_si()).max(0.0))
}

impl RangeMerger {
    /// Limits for a node's low-range sensors.
    pub fn new(cal: &NodeCalibration, settings: &MergeSettings) -> Self {
        Self {
            acc_limit_m_s2: limits(&cal.low_acc, settings.low_acc_limit_m_s2),
            gyro_limit_rad_s: limits(&cal.low_gyro, settings.low_gyro_limit_rad_s),
            band_fraction: settings.band_fraction.clamp(0.0, 1.0),
        }
    }

    /// The accelerometer limit of each axis, m/s².
    pub fn acc_limit_m_s2(&self) -> [f64; 3] {
        self.acc_limit_m_s2
    }

    /// The gyroscope limit of each axis, rad/s.
    pub fn gyro_limit_rad_s(&self) -> [f64; 3] {
        self.gyro_limit_rad_s
    }

    /// Merges accelerometer axis `axis` (0..3).
    #[inline]
    pub fn acc(&self, axis: usize, low: Option<LowReading>, high_m_s2: f64) -> Merged {
        merge_axis(
            low,
            high_m_s2,
            self.acc_limit_m_s2[axis],
            self.band_fraction,
        )
    }

    /// Merges gyroscope axis `axis` (0..3).
    #[inline]
    pub fn gyro(&self, axis: usize, low: Option<LowReading>, high_rad_s: f64) -> Merged {
        merge_axis(
            low,
            high_rad_s,
            self.gyro_limit_rad_s[axis],
            self.band_fraction,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const L: f64 = 58.8;

    fn low(v: f64) -> Option<LowReading> {
        Some(LowReading {
            value: v,
            clipped: false,
        })
    }

    #[test]
    fn thesis_band() {
        assert_eq!(merge_axis(low(50.0), 51.0, L, 0.1).value, 50.0);
        let m = merge_axis(low(0.95 * L), 0.95 * L + 1.0, L, 0.1);
        assert_eq!(m.source, RangeSource::Blend);
        assert!((m.value - (0.95 * L + 0.5)).abs() < 1e-9);
        assert_eq!(merge_axis(low(L), 70.0, L, 0.1).value, 70.0);
    }

    #[test]
    fn symmetric_and_clip_aware() {
        let pos = merge_axis(low(0.97 * L), 0.97 * L + 2.0, L, 0.1);
        let neg = merge_axis(low(-0.97 * L), -0.97 * L - 2.0, L, 0.1);
        assert!((pos.value + neg.value).abs() < 1e-12);
        let clipped = merge_axis(
            Some(LowReading {
                value: 10.0,
                clipped: true,
            }),
            12.0,
            L,
            0.1,
        );
        assert_eq!((clipped.value, clipped.source), (12.0, RangeSource::High));
        assert_eq!(merge_axis(None, 3.0, L, 0.1).source, RangeSource::HighOnly);
    }

    #[test]
    fn limits_follow_the_real_clamp() {
        let mut cal = NodeCalibration::nominal(1, 1);
        // Offset 40 counts above mid-scale: the positive side clamps early.
        cal.low_acc.axes[0].offset_counts = 551.5;
        let m = RangeMerger::new(&cal, &MergeSettings::default());
        let a = cal.low_acc.axes[0];
        assert!((m.acc_limit_m_s2()[0] - (a.to_si(1023.0) - a.lsb_si())).abs() < 1e-9);
        // A centred channel reaches the nominal range, less the one-LSB margin.
        let b = cal.low_acc.axes[1];
        assert!((m.acc_limit_m_s2()[1] - (Sensor::LowAcc.range_si() - b.lsb_si())).abs() < 1e-9);
    }

    proptest! {
        /// With both ranges telling the truth up to their noise, the merged
        /// value is within the larger error of the two everywhere,
        /// including across the band: the hand-over adds no jump.
        #[test]
        fn merge_stays_between_the_ranges(v in -80.0f64..80.0, el in -0.1f64..0.1, eh in -1.0f64..1.0) {
            let m = merge_axis(low((v + el).clamp(-L, L)), v + eh, L, 0.1);
            if v.abs() < 0.9 * L - 0.1 {
                prop_assert_eq!(m.source, RangeSource::Low);
            }
            let lo = (v + el).clamp(-L, L).min(v + eh);
            let hi = (v + el).clamp(-L, L).max(v + eh);
            prop_assert!(m.value >= lo - 1e-12 && m.value <= hi + 1e-12);
        }

        /// The low weight is continuous: a small step in the low value moves
        /// it by at most step / band width.
        #[test]
        fn weight_is_lipschitz(v in -70.0f64..70.0, d in 0.0f64..0.01) {
            let w1 = low_weight(v, L, 0.1);
            let w2 = low_weight(v + d, L, 0.1);
            prop_assert!((w1 - w2).abs() <= d / (0.1 * L) + 1e-12);
        }
    }
}
