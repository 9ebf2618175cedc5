//! The output of calibration, what `inkine-fusion` consumes: one
//! time-aligned 1 kHz stream per node.
//!
//! # Contract
//!
//! - One [`StreamSample`] per high-range record the node logged, in
//!   ascending node time (ms, unwrapped, the node's own clock: map it to the
//!   base station with `inkine_protocol::Alignment`). Consecutive samples
//!   are 1 ms apart except where records were lost; [`NodeStream::gaps`]
//!   lists those.
//! - Vectors are in the **node frame** (gyro pitch/roll/yaw = node x/y/z),
//!   SI units: specific force in m/s² (what an accelerometer measures: at
//!   rest it points up), angular rate in rad/s. To express them in the
//!   segment frame use [`NodeStream::segment_from_node`]
//!   (`v_segment = segment_from_node * v_node`).
//! - Each axis is the high/low merge of [`crate::merge`] with the low range
//!   upsampled by [`crate::upsample`]; its [`AxisFlags`] say which range it
//!   came from and whether it is clipped.
//! - The compass orientation (node-to-world, `inkine-frames` convention) is
//!   low-rate: it is `Some` only on the sample at (or first after) the
//!   instant the compass reading was logged, `None` elsewhere. It is tilted
//!   by dynamic acceleration (the chip computes tilt from its own
//!   accelerometer), so trust it when the node is quiet. The raw
//!   magnetometer, when logged, arrives the same way.

use crate::merge::RangeSource;
use inkine_frames::Orientation;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Where one axis' value came from, and whether it is clipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct AxisFlags {
    /// Which range the value came from.
    pub source: RangeSource,
    /// The value is at a range limit: the true value may be larger (the
    /// high-range channel sat at an ADC limit while it was used).
    pub saturated: bool,
}

/// Flags of one sample: accelerometer x, y, z and gyroscope x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct SampleFlags {
    /// Accelerometer axes.
    pub acc: [AxisFlags; 3],
    /// Gyroscope axes.
    pub gyro: [AxisFlags; 3],
}

impl SampleFlags {
    /// Whether any axis is saturated.
    pub fn any_saturated(&self) -> bool {
        self.acc.iter().chain(&self.gyro).any(|f| f.saturated)
    }

    /// Whether every axis came from the low range alone.
    pub fn all_low(&self) -> bool {
        self.acc
            .iter()
            .chain(&self.gyro)
            .all(|f| f.source == RangeSource::Low)
    }
}

/// One 1 kHz instant of one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamSample {
    /// Node time, ms (unwrapped).
    pub time_ms: u64,
    /// Specific force, node frame, m/s².
    pub specific_force_m_s2: Vector3<f64>,
    /// Angular rate, node frame, rad/s.
    pub angular_rate_rad_s: Vector3<f64>,
    /// A compass reading logged at this instant: the node-to-world
    /// orientation it describes.
    pub compass_orientation: Option<Orientation>,
    /// A raw magnetometer reading logged at this instant, node frame, µT.
    pub magnetic_field_node_ut: Option<Vector3<f64>>,
    /// Per-axis provenance.
    pub flags: SampleFlags,
}

/// What went into a stream and what was left out, and why.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StreamAccount {
    /// High-range records used (one sample each).
    pub high_records: u64,
    /// High-range records dropped because another had the same instant.
    pub high_duplicates: u64,
    /// Low-range records used.
    pub low_records: u64,
    /// Low-range records dropped as duplicates of an instant.
    pub low_duplicates: u64,
    /// Compass readings attached.
    pub compass_records: u64,
    /// Compass readings outside the chip's range, dropped.
    pub compass_rejected: u64,
    /// Compass or magnetometer readings outside the high-range span, dropped.
    pub outside_span: u64,
    /// Raw magnetometer readings attached.
    pub magnetometer_records: u64,
    /// Samples whose every axis had to come from the high range because
    /// the low range had no sample there.
    pub samples_without_low: u64,
}

/// A run of lost instants in a stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Gap {
    /// Node time of the last sample before the gap, ms.
    pub after_ms: u64,
    /// Milliseconds without a sample.
    pub missing_ms: u64,
}

/// The calibrated 1 kHz stream of one node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeStream {
    /// Node id.
    pub node: u8,
    /// Hardware revision of the calibration used.
    pub hardware_revision: u32,
    /// Rotation taking node-frame vectors into the segment frame.
    pub segment_from_node: Orientation,
    /// The samples, ascending in time.
    pub samples: Vec<StreamSample>,
    /// What went in and what was left out.
    pub account: StreamAccount,
}

impl NodeStream {
    /// Node time of the first sample, ms.
    pub fn start_ms(&self) -> Option<u64> {
        self.samples.first().map(|s| s.time_ms)
    }

    /// Node time of the last sample, ms.
    pub fn end_ms(&self) -> Option<u64> {
        self.samples.last().map(|s| s.time_ms)
    }

    /// Where records were lost (steps of more than 1 ms).
    pub fn gaps(&self) -> Vec<Gap> {
        self.samples
            .windows(2)
            .filter(|w| w[1].time_ms > w[0].time_ms + 1)
            .map(|w| Gap {
                after_ms: w[0].time_ms,
                missing_ms: w[1].time_ms - w[0].time_ms - 1,
            })
            .collect()
    }

    /// The compass readings alone: (node time ms, node-to-world).
    pub fn compass(&self) -> impl Iterator<Item = (u64, Orientation)> + '_ {
        self.samples
            .iter()
            .filter_map(|s| s.compass_orientation.map(|q| (s.time_ms, q)))
    }

    /// The index of the sample at `time_ms`, if there is one.
    pub fn index_of(&self, time_ms: u64) -> Option<usize> {
        self.samples
            .binary_search_by_key(&time_ms, |s| s.time_ms)
            .ok()
    }
}
