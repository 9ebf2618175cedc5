//! Calibration for inkine: from a node's raw 10-bit ADC counts to a
//! time-aligned 1 kHz stream of SI units.
//!
//! | module | what it holds |
//! |---|---|
//! | [`model`] | the calibration of a node: per sensor and axis slope, offset, offset sigma; magnetometer; [`CalibrationSet`] |
//! | [`full_model`] | the optional full 3×3 model (scale, cross-axis, offset) |
//! | [`mounting`] | node frame → segment frame: the nominal [`AxisMap`] and the measured offset |
//! | [`procedure`] | the fits: gyro rates, accelerometer poses and drill, offset recalibration, density check, 3×3, alignment |
//! | [`mod@apply`] | counts → SI for each record; compass → orientation; magnetometer → µT |
//! | [`merge`] | the high/low range hand-over (thesis 4.4, symmetric in \|value\|) |
//! | [`upsample`] | low range 333 Hz → 1 kHz on each axis' true sample instants, linear or cubic |
//! | [`stream`] | the output: [`NodeStream`], what fusion consumes |
//! | [`assemble`] | records + calibration → [`NodeStream`] |
//! | [`recording`] | one sensor channel's counts out of decoded records, for the procedures |
//! | [`quality`] | whether a calibration and mounting can be trusted: the [`Flag`] / [`Severity`] type and the alignment, channel, fit and age checks |
//! | [`rig`] | a calibration session's SD image + the operator's step sheet (JSON) → a fitted [`NodeCalibration`] |
//!
//! # Using it
//!
//! Fusion takes a [`NodeStream`] per node; the store persists
//! [`NodeCalibration`]s (serde) in a [`CalibrationSet`]:
//!
//! ```
//! use inkine_calib::{CalibrationSet, NodeCalibration, StreamSettings, assemble_all};
//! use inkine_protocol::{ImuRecord, Record, TimedRecord};
//!
//! let mut set = CalibrationSet::default();
//! set.insert(NodeCalibration::nominal(1, 1)); // or fitted, or read back from the store
//! let records: Vec<TimedRecord> = (0..30)
//!     .map(|t| TimedRecord {
//!         node: 1,
//!         time_ms: t,
//!         record: Record::High(ImuRecord { gyro: [512; 3], acc: [512; 3], timestamp_ms: t as u16 }),
//!     })
//!     .collect();
//! for (node, stream) in assemble_all(&records, &set, &StreamSettings::default()) {
//!     let stream = stream?; // a node without a calibration is an error, the others go on
//!     for s in &stream.samples {
//!         // s.time_ms, s.specific_force_m_s2, s.angular_rate_rad_s (node frame, SI),
//!         // s.compass_orientation (Some at compass instants), s.flags (range, saturation)
//!         let _ = (node, s);
//!     }
//! }
//! # Ok::<(), inkine_calib::StreamError>(())
//! ```
//!
//! A calibration session is a set of procedure calls over the counts of
//! its runs ([`recording::channel_counts`] picks them out of decoded
//! records), each returning a fit whose channel goes into the model:
//! `cal.low_gyro.axes[0] = fit_gyro_rate(..)?.channel`.
//! A whole bench session as an operator brings it back (the node's SD
//! images with a step sheet each, JSON, documented in [`rig`]) goes
//! through [`fit_rig`], which runs every procedure and returns the complete
//! [`NodeCalibration`] or a [`RigError`] naming the sheet, step, sensor or
//! axis at fault.
//!
//! The count convention, shared with the simulator:
//! `counts = offset_counts + slope_counts_per_si × value_si`, rounded and
//! clamped to 0..=1023, `value_si` along the channel's axis in the node
//! frame. Frames and quaternions are `inkine-frames`' (body-to-world,
//! Hamilton, y up).

pub mod apply;
pub mod assemble;
pub mod error;
pub mod full_model;
pub mod merge;
pub mod model;
pub mod mounting;
pub mod procedure;
pub mod quality;
pub mod recording;
pub mod rig;
pub mod stream;
pub mod upsample;

pub use apply::{CompassRangeError, ImuSi, compass_to_orientation, imu_to_si};
pub use assemble::{
    StreamError, StreamSettings, assemble_all, assemble_node_stream, calibration_for,
    logged_hardware_revision,
};
pub use error::{FitError, ModelError, Sign};
pub use full_model::FullModel;
pub use merge::{MergeSettings, RangeMerger, RangeSource};
pub use model::{
    CalibrationSet, ChannelCal, MagnetometerCal, NodeCalibration, STANDARD_GRAVITY_M_S2, Sensor,
    SensorCal,
};
pub use mounting::{AxisMap, Mounting, SignedAxis};
pub use quality::{Flag, Severity, inputs_wrong};
pub use rig::{RigError, RigFit, RigRecording, RigSettings, RigSheet, fit_rig};
pub use stream::{AxisFlags, Gap, NodeStream, SampleFlags, StreamAccount, StreamSample};
pub use upsample::{Interpolation, UpsampleSettings};
