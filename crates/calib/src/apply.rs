//! Applying a calibration to single records: counts to SI units (node
//! frame), a compass reading to the node's orientation in the project's
//! world frame (through `inkine-frames`, the one place that defines the
//! convention), and the raw magnetometer to µT.

use crate::model::{NodeCalibration, SensorCal, at_adc_limit};
use inkine_frames::{CompassFrame, HeadingPitchRoll, Orientation};
use inkine_protocol::{CompassRecord, ImuRecord};
use nalgebra::Vector3;

/// One six-channel record in SI units, node frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSi {
    /// Angular rate about node x, y, z, rad/s.
    pub angular_rate_rad_s: Vector3<f64>,
    /// Specific force along node x, y, z, m/s².
    pub specific_force_m_s2: Vector3<f64>,
    /// Gyro channels at an ADC limit (0 or 1023): the value is clipped.
    pub gyro_at_limit: [bool; 3],
    /// Accelerometer channels at an ADC limit.
    pub acc_at_limit: [bool; 3],
}

/// Converts one record with the given gyroscope and accelerometer models.
#[inline]
pub fn imu_to_si(gyro: &SensorCal, acc: &SensorCal, record: &ImuRecord) -> ImuSi {
    ImuSi {
        angular_rate_rad_s: gyro.to_si(record.gyro),
        specific_force_m_s2: acc.to_si(record.acc),
        gyro_at_limit: record.gyro.map(at_adc_limit),
        acc_at_limit: record.acc.map(at_adc_limit),
    }
}

/// Why a compass reading was not turned into an orientation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "compass reading heading {heading_decideg}, pitch {pitch_decideg}, roll {roll_decideg} \
     (0.1°) is outside the chip's range"
)]
pub struct CompassRangeError {
    /// Heading, 0.1°.
    pub heading_decideg: u16,
    /// Pitch, 0.1°.
    pub pitch_decideg: i16,
    /// Roll, 0.1°.
    pub roll_decideg: i16,
}

/// The node-to-world orientation a compass record describes; refuses
/// readings outside heading 0..=3600, pitch ±900, roll ±1800.
pub fn compass_to_orientation(
    frame: &CompassFrame,
    record: &CompassRecord,
) -> Result<Orientation, CompassRangeError> {
    if record.heading_decideg > 3600
        || record.pitch_decideg.unsigned_abs() > 900
        || record.roll_decideg.unsigned_abs() > 1800
    {
        return Err(CompassRangeError {
            heading_decideg: record.heading_decideg,
            pitch_decideg: record.pitch_decideg,
            roll_decideg: record.roll_decideg,
        });
    }
    Ok(frame.to_orientation(&HeadingPitchRoll::from_decideg(
        record.heading_decideg,
        record.pitch_decideg,
        record.roll_decideg,
    )))
}

impl NodeCalibration {
    /// A high-range record in SI units.
    #[inline]
    pub fn high_to_si(&self, record: &ImuRecord) -> ImuSi {
        imu_to_si(&self.high_gyro, &self.high_acc, record)
    }

    /// A low-range record in SI units (each axis at its own instant; see
    /// [`crate::upsample`]).
    #[inline]
    pub fn low_to_si(&self, record: &ImuRecord) -> ImuSi {
        imu_to_si(&self.low_gyro, &self.low_acc, record)
    }

    /// A raw magnetometer reading (chip counts) in µT, node frame.
    pub fn magnetometer_to_node_ut(&self, raw: [i16; 3]) -> Vector3<f64> {
        self.magnetometer.to_node_ut(raw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use inkine_frames::angle_between;
    use nalgebra::UnitQuaternion;

    #[test]
    fn nominal_mid_scale_is_zero() {
        let cal = NodeCalibration::nominal(1, 1);
        let r = ImuRecord {
            gyro: [512, 512, 0],
            acc: [512, 1023, 511],
            timestamp_ms: 0,
        };
        let si = cal.high_to_si(&r);
        assert!(si.angular_rate_rad_s.x.abs() < 0.2);
        assert_eq!(si.gyro_at_limit, [false, false, true]);
        assert_eq!(si.acc_at_limit, [false, true, false]);
    }

    #[test]
    fn compass_goes_through_frames() {
        let frame = CompassFrame::new();
        let level = CompassRecord {
            heading_decideg: 0,
            pitch_decideg: 0,
            roll_decideg: 0,
            timestamp_ms: 0,
        };
        let q = compass_to_orientation(&frame, &level).unwrap();
        assert!(angle_between(&q, &UnitQuaternion::identity()) < 1e-12);
        let east = CompassRecord {
            heading_decideg: 900,
            ..level
        };
        let q = compass_to_orientation(&frame, &east).unwrap();
        assert!((q * Vector3::z() - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
        let bad = CompassRecord {
            pitch_decideg: 1200,
            ..level
        };
        assert!(compass_to_orientation(&frame, &bad).is_err());
    }
}
