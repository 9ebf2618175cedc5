//! The calibration model of one node: for each of its four inertial sensors
//! and each axis a slope and an offset (the thesis' NODE_DATA), the offset's
//! sigma from recalibration (NODE_OFFSET_DATA), optionally a full 3×3 model,
//! the magnetometer scale, and how the node sits on its segment.
//!
//! The convention, shared with the simulator, is
//! `counts = offset_counts + slope_counts_per_si × value_si`, rounded and
//! clamped to `0..=1023`, where `value_si` is the quantity along the
//! channel's sensing axis in the node frame (m/s² of specific force, rad/s).
//! Channel order follows the records: gyro `[pitch, roll, yaw]` = node
//! `[x, y, z]`, acc `[x, y, z]`.

use crate::error::ModelError;
use crate::full_model::FullModel;
use crate::mounting::Mounting;
use inkine_frames::compass::chip_to_node;
use inkine_protocol::record::ADC_MAX;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Standard gravity, m/s², the unit "g" of every range and pose here (the
/// project's constant, from `inkine-frames`).
pub use inkine_frames::world::STANDARD_GRAVITY_M_S2;

/// One of the node's four inertial sensors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Sensor {
    /// ADXL193 pair, ±120 g, every 1 ms.
    HighAcc,
    /// LIS344ALH, ±6 g, one axis per 1 ms slot.
    LowAcc,
    /// Modified ADXRS300 triple, ±10000 °/s, every 1 ms.
    HighGyro,
    /// ADXRS300/IDG-300, ±300 °/s, one axis per 1 ms slot.
    LowGyro,
}

impl Sensor {
    /// All four, in model order.
    pub const ALL: [Sensor; 4] = [Self::HighAcc, Self::LowAcc, Self::HighGyro, Self::LowGyro];

    /// The nominal full-scale value (one side) in SI units: m/s² or rad/s.
    pub fn range_si(self) -> f64 {
        match self {
            Self::HighAcc => 120.0 * STANDARD_GRAVITY_M_S2,
            Self::LowAcc => 6.0 * STANDARD_GRAVITY_M_S2,
            Self::HighGyro => 10_000f64.to_radians(),
            Self::LowGyro => 300f64.to_radians(),
        }
    }

    /// Whether the sensor measures angular rate.
    pub fn is_gyro(self) -> bool {
        matches!(self, Self::HighGyro | Self::LowGyro)
    }

    /// The SI unit of its values.
    pub fn unit(self) -> &'static str {
        if self.is_gyro() { "rad/s" } else { "m/s²" }
    }

    /// A short name for messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::HighAcc => "high acc",
            Self::LowAcc => "low acc",
            Self::HighGyro => "high gyro",
            Self::LowGyro => "low gyro",
        }
    }

    /// The datasheet slope: full scale over half the ADC span, positive.
    pub fn nominal_slope_counts_per_si(self) -> f64 {
        (f64::from(ADC_MAX) / 2.0) / self.range_si()
    }
}

/// The smallest slope magnitude accepted, counts per SI unit. The ADC's
/// 1024 counts span a sensor's range: even a 1e4 rad/s or m/s² range is
/// 0.05 counts per unit, so anything below this is a wrong unit or a typo.
pub const MIN_SLOPE_COUNTS_PER_SI: f64 = 1e-6;
/// The largest slope magnitude accepted, counts per SI unit: a range of
/// 1e-3 SI units over the whole ADC, far finer than any of the node's sensors.
pub const MAX_SLOPE_COUNTS_PER_SI: f64 = 1e6;
/// The smallest magnetometer scale accepted, µT per count (the chip's own
/// is 0.1).
pub const MIN_MAG_SCALE_UT_PER_COUNT: f64 = 1e-4;
/// The largest magnetometer scale accepted, µT per count.
pub const MAX_MAG_SCALE_UT_PER_COUNT: f64 = 100.0;

/// Axis names of the node frame, in channel order.
pub const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// Linear model of one channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChannelCal {
    /// Counts per SI unit (counts per m/s² or per rad/s); negative for an
    /// axis mounted reversed.
    pub slope_counts_per_si: f64,
    /// Counts at zero physical value.
    pub offset_counts: f64,
    /// Standard deviation of the at-rest value found by offset
    /// recalibration, counts (`None` until recalibrated).
    pub offset_sigma_counts: Option<f64>,
}

impl ChannelCal {
    /// A channel model; fails on a zero or non-finite slope or offset.
    pub fn new(slope_counts_per_si: f64, offset_counts: f64) -> Result<Self, ModelError> {
        let c = Self {
            slope_counts_per_si,
            offset_counts,
            offset_sigma_counts: None,
        };
        c.check("channel")?;
        Ok(c)
    }

    /// Checks the channel can be inverted and its slope is plausible: a
    /// subnormal slope inverts to infinities, a huge one to zeros.
    pub fn check(&self, what: &str) -> Result<(), ModelError> {
        let slope = self.slope_counts_per_si;
        if !slope.is_normal()
            || !(MIN_SLOPE_COUNTS_PER_SI..=MAX_SLOPE_COUNTS_PER_SI).contains(&slope.abs())
        {
            return Err(ModelError::BadSlope {
                what: what.to_owned(),
                slope: self.slope_counts_per_si,
            });
        }
        if !self.offset_counts.is_finite() {
            return Err(ModelError::BadOffset {
                what: what.to_owned(),
                offset: self.offset_counts,
            });
        }
        Ok(())
    }

    /// Physical value for a (possibly averaged) count value.
    #[inline]
    pub fn to_si(&self, counts: f64) -> f64 {
        (counts - self.offset_counts) / self.slope_counts_per_si
    }

    /// Exact (unrounded, unclamped) counts for a physical value.
    #[inline]
    pub fn to_counts(&self, value_si: f64) -> f64 {
        self.offset_counts + self.slope_counts_per_si * value_si
    }

    /// What the node would record: rounded and clamped to the ADC.
    pub fn to_adc(&self, value_si: f64) -> u16 {
        let c = self.to_counts(value_si).round();
        if c.is_nan() {
            return 0;
        }
        c.clamp(0.0, f64::from(ADC_MAX)) as u16
    }

    /// One LSB in SI units.
    pub fn lsb_si(&self) -> f64 {
        1.0 / self.slope_counts_per_si.abs()
    }

    /// The largest magnitude this channel can report on both sides before
    /// the ADC clamps: the smaller of the two distances from zero to the
    /// values at counts 0 and 1023.
    pub fn symmetric_limit_si(&self) -> f64 {
        let a = self.to_si(0.0).abs();
        let b = self.to_si(f64::from(ADC_MAX)).abs();
        a.min(b)
    }
}

/// Whether a count value sits at an ADC limit, where the true value is
/// unknown.
#[inline]
pub fn at_adc_limit(counts: u16) -> bool {
    counts == 0 || counts >= ADC_MAX
}

/// Model of one three-axis sensor: per-axis lines, and optionally a full
/// 3×3 model that replaces them when present.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorCal {
    /// Per-axis linear models, node x, y, z.
    pub axes: [ChannelCal; 3],
    /// Scale, cross-axis and offset fitted from multi-position data.
    pub full: Option<FullModel>,
}

impl SensorCal {
    /// The datasheet model: offset mid-scale, nominal positive slopes.
    pub fn nominal(sensor: Sensor) -> Self {
        let ch = ChannelCal {
            slope_counts_per_si: sensor.nominal_slope_counts_per_si(),
            offset_counts: f64::from(ADC_MAX) / 2.0,
            offset_sigma_counts: None,
        };
        Self {
            axes: [ch; 3],
            full: None,
        }
    }

    /// Physical vector (node frame) for one sample of three channels.
    #[inline]
    pub fn to_si(&self, counts: [u16; 3]) -> Vector3<f64> {
        let c = Vector3::new(
            f64::from(counts[0]),
            f64::from(counts[1]),
            f64::from(counts[2]),
        );
        self.to_si_f64(c)
    }

    /// Physical vector for averaged (non-integer) counts.
    #[inline]
    pub fn to_si_f64(&self, counts: Vector3<f64>) -> Vector3<f64> {
        match &self.full {
            Some(full) => full.to_si(counts),
            None => Vector3::new(
                self.axes[0].to_si(counts[0]),
                self.axes[1].to_si(counts[1]),
                self.axes[2].to_si(counts[2]),
            ),
        }
    }

    /// Checks every axis can be inverted.
    pub fn check(&self, sensor: Sensor) -> Result<(), ModelError> {
        for (i, a) in self.axes.iter().enumerate() {
            a.check(&format!("{} {}", sensor.name(), AXIS_NAMES[i]))?;
        }
        if let Some(f) = &self.full {
            f.check(sensor.name())?;
        }
        Ok(())
    }
}

/// The raw magnetometer (HMC6343 command 0x45) model: hard-iron offset and
/// scale per chip axis. The chip's counts are milligauss (0.1 µT) by its
/// datasheet; a fitted scale replaces that when known.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MagnetometerCal {
    /// µT per count, chip axes forward, right, down.
    pub scale_ut_per_count: [f64; 3],
    /// Hard-iron offset, counts, chip axes.
    pub offset_counts: [f64; 3],
}

impl Default for MagnetometerCal {
    fn default() -> Self {
        Self {
            scale_ut_per_count: [0.1; 3],
            offset_counts: [0.0; 3],
        }
    }
}

impl MagnetometerCal {
    /// Checks each chip axis' scale (a normal float in the plausible range:
    /// a zero scale makes every field zero, and the heading meaningless) and
    /// offset (finite).
    pub fn check(&self) -> Result<(), ModelError> {
        const AXES: [&str; 3] = ["forward", "right", "down"];
        for (i, axis) in AXES.into_iter().enumerate() {
            let scale = self.scale_ut_per_count[i];
            if !scale.is_normal()
                || !(MIN_MAG_SCALE_UT_PER_COUNT..=MAX_MAG_SCALE_UT_PER_COUNT).contains(&scale.abs())
            {
                return Err(ModelError::BadMagScale { axis, scale });
            }
            let offset = self.offset_counts[i];
            if !offset.is_finite() {
                return Err(ModelError::BadMagOffset { axis, offset });
            }
        }
        Ok(())
    }

    /// The field in µT, in the NODE frame (the chip's axes mapped by
    /// `inkine_frames::compass::chip_to_node`).
    pub fn to_node_ut(&self, raw: [i16; 3]) -> Vector3<f64> {
        let chip =
            |i: usize| (f64::from(raw[i]) - self.offset_counts[i]) * self.scale_ut_per_count[i];
        chip_to_node(&Vector3::new(chip(0), chip(1), chip(2)))
    }
}

/// Everything needed to turn one node's raw records into SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NodeCalibration {
    /// Node id (block header).
    pub node: u8,
    /// Hardware revision (meta config `HARDWARE_REVISION`).
    pub hardware_revision: u32,
    /// High-range accelerometer.
    pub high_acc: SensorCal,
    /// Low-range accelerometer.
    pub low_acc: SensorCal,
    /// High-range gyroscope.
    pub high_gyro: SensorCal,
    /// Low-range gyroscope.
    pub low_gyro: SensorCal,
    /// Raw magnetometer.
    pub magnetometer: MagnetometerCal,
    /// How the node sits on its segment.
    pub mounting: Mounting,
}

impl NodeCalibration {
    /// The datasheet calibration, identity mounting: a starting point, and
    /// the source of each axis' expected slope sign.
    pub fn nominal(node: u8, hardware_revision: u32) -> Self {
        Self {
            node,
            hardware_revision,
            high_acc: SensorCal::nominal(Sensor::HighAcc),
            low_acc: SensorCal::nominal(Sensor::LowAcc),
            high_gyro: SensorCal::nominal(Sensor::HighGyro),
            low_gyro: SensorCal::nominal(Sensor::LowGyro),
            magnetometer: MagnetometerCal::default(),
            mounting: Mounting::default(),
        }
    }

    /// The model of one sensor.
    pub fn sensor(&self, sensor: Sensor) -> &SensorCal {
        match sensor {
            Sensor::HighAcc => &self.high_acc,
            Sensor::LowAcc => &self.low_acc,
            Sensor::HighGyro => &self.high_gyro,
            Sensor::LowGyro => &self.low_gyro,
        }
    }

    /// The model of one sensor, mutable (to store a fit).
    pub fn sensor_mut(&mut self, sensor: Sensor) -> &mut SensorCal {
        match sensor {
            Sensor::HighAcc => &mut self.high_acc,
            Sensor::LowAcc => &mut self.low_acc,
            Sensor::HighGyro => &mut self.high_gyro,
            Sensor::LowGyro => &mut self.low_gyro,
        }
    }

    /// Checks every channel can be inverted, the magnetometer's scales and
    /// offsets are plausible and a measured mounting is a rotation.
    pub fn check(&self) -> Result<(), ModelError> {
        for s in Sensor::ALL {
            self.sensor(s).check(s)?;
        }
        self.magnetometer.check()?;
        self.mounting.check()
    }
}

/// The calibrations of a fleet of nodes, looked up by node and revision.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSet {
    /// One entry per (node, hardware revision).
    pub nodes: Vec<NodeCalibration>,
}

impl CalibrationSet {
    /// The calibration of `node` at `hardware_revision`, if known.
    pub fn get(&self, node: u8, hardware_revision: u32) -> Option<&NodeCalibration> {
        self.nodes
            .iter()
            .find(|c| c.node == node && c.hardware_revision == hardware_revision)
    }

    /// Adds or replaces the entry for the calibration's node and revision.
    pub fn insert(&mut self, cal: NodeCalibration) {
        match self
            .nodes
            .iter_mut()
            .find(|c| c.node == cal.node && c.hardware_revision == cal.hardware_revision)
        {
            Some(slot) => *slot = cal,
            None => self.nodes.push(cal),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn implausible_slopes_and_magnetometer_scales_are_refused() {
        for slope in [0.0, 1e-320, 1e-7, 1e7, 1e308, f64::NAN, f64::INFINITY] {
            assert!(ChannelCal::new(slope, 512.0).is_err(), "{slope}");
        }
        assert!(ChannelCal::new(-1e-6, 512.0).is_ok());
        let mut cal = NodeCalibration::nominal(3, 1);
        assert!(cal.check().is_ok());
        cal.low_gyro.axes[1].slope_counts_per_si = 1e-320;
        let e = cal.check().unwrap_err().to_string();
        assert!(e.starts_with("low gyro y: slope 1e-320"), "{e}");
        let mut cal = NodeCalibration::nominal(3, 1);
        cal.magnetometer.scale_ut_per_count[2] = 0.0;
        let e = cal.check().unwrap_err().to_string();
        assert!(e.starts_with("magnetometer down: scale 0e0"), "{e}");
    }

    #[test]
    fn round_trip_through_counts() {
        let c = ChannelCal::new(-8.3, 509.2).unwrap();
        let v = 12.5;
        assert!((c.to_si(c.to_counts(v)) - v).abs() < 1e-12);
        let adc = c.to_adc(v);
        assert!((c.to_si(f64::from(adc)) - v).abs() <= 0.5 * c.lsb_si() + 1e-12);
    }

    #[test]
    fn zero_slope_is_refused() {
        assert!(matches!(
            ChannelCal::new(0.0, 512.0),
            Err(ModelError::BadSlope { .. })
        ));
    }

    #[test]
    fn nominal_low_acc_spans_six_g() {
        let c = SensorCal::nominal(Sensor::LowAcc).axes[0];
        assert!((c.symmetric_limit_si() - 6.0 * STANDARD_GRAVITY_M_S2).abs() < 1e-9);
    }

    #[test]
    fn magnetometer_chip_axes_map_to_node() {
        let m = MagnetometerCal::default();
        // 100 counts forward = 10 µT along node +z.
        let v = m.to_node_ut([100, 0, 0]);
        assert!((v - Vector3::new(0.0, 0.0, 10.0)).norm() < 1e-12);
        let v = m.to_node_ut([0, 100, 0]);
        assert!((v - Vector3::new(-10.0, 0.0, 0.0)).norm() < 1e-12);
        let v = m.to_node_ut([0, 0, 100]);
        assert!((v - Vector3::new(0.0, -10.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn set_replaces_same_node_and_revision() {
        let mut s = CalibrationSet::default();
        s.insert(NodeCalibration::nominal(3, 1));
        let mut c = NodeCalibration::nominal(3, 1);
        c.low_acc.axes[0].offset_counts = 500.0;
        s.insert(c);
        s.insert(NodeCalibration::nominal(3, 2));
        assert_eq!(s.nodes.len(), 2);
        assert_eq!(s.get(3, 1).unwrap().low_acc.axes[0].offset_counts, 500.0);
    }
}
