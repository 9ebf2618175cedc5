//! One node's raw samples of one gesture, as the store keeps them or as an
//! import framed them, and the gesture rebuilt through a calibration: the
//! calibrated 1 kHz stream on base-station time (what fusion consumes) and
//! the rows of the calibrated tables.

use crate::error::{PipelineError, Result};
use inkine_calib::{NodeCalibration, RangeSource, StreamSettings, assemble_node_stream};
use inkine_protocol::{CompassRecord, ImuRecord, Meta, MetaRecord, Record, TimedRecord};
use inkine_store::{
    CalibSample, GestureId, ImuRange, RawCompassSample, RawImuSample, RawMagSample, Store, Stored,
    import::NodeSamples,
};

/// A node's calibrated 1 kHz stream and the base-station time of each of
/// its samples, s ([`RawNode::stream`]).
pub type TimedStream = (inkine_calib::NodeStream, Vec<f64>);

/// A gesture-node's calibrated rows: (CALIB_GESTURE_DATA rows,
/// CALIB_LOW_GESTURE_DATA rows).
pub type CalibratedRows = (Vec<CalibSample>, Vec<CalibSample>);

/// Provenance bits of one sample: per axis (acc x, y, z, gyro x, y, z) two
/// bits of range source (0 low, 1 blend, 2 high, 3 high for lack of low)
/// and one saturation bit.
fn flag_bits(f: &inkine_calib::SampleFlags) -> u32 {
    let mut bits = 0u32;
    for (i, a) in f.acc.iter().chain(&f.gyro).enumerate() {
        let source = match a.source {
            RangeSource::Low => 0,
            RangeSource::Blend => 1,
            RangeSource::High => 2,
            _ => 3,
        };
        bits |= (source | (u32::from(a.saturated) << 2)) << (3 * i);
    }
    bits
}

/// One node's raw samples of one gesture, as stored.
pub struct RawNode {
    /// The node.
    pub node: u8,
    /// High-range samples.
    pub high: Vec<Stored<RawImuSample>>,
    /// Low-range samples.
    pub low: Vec<Stored<RawImuSample>>,
    /// Compass samples.
    pub compass: Vec<Stored<RawCompassSample>>,
    /// Raw magnetometer samples.
    pub mag: Vec<Stored<RawMagSample>>,
}

impl RawNode {
    /// Reads a node's raw samples of a gesture.
    pub fn load(store: &Store, gesture: GestureId, node: u8) -> Result<Self> {
        Ok(Self {
            node,
            high: store.raw_imu(gesture, node, ImuRange::High)?,
            low: store.raw_imu(gesture, node, ImuRange::Low)?,
            compass: store
                .raw_compass(gesture, node)?
                .into_iter()
                .map(|(_, c)| c)
                .collect(),
            mag: store.raw_mag(gesture, node)?,
        })
    }

    /// A node's samples of a gesture as an import framed them, the rows
    /// [`Store::commit_log`] wrote: each table's samples in order, indexed
    /// from 0, so they equal what [`RawNode::load`] reads back.
    pub fn from_framed(node: u8, samples: &NodeSamples) -> Self {
        fn stored<T: Copy>(rows: &[(f64, T)]) -> Vec<Stored<T>> {
            rows.iter()
                .enumerate()
                .map(|(i, &(base_time_s, sample))| Stored {
                    sample_index: i as u32,
                    base_time_s,
                    sample,
                })
                .collect()
        }
        Self {
            node,
            high: stored(&samples.high),
            low: stored(&samples.low),
            compass: stored(&samples.compass),
            mag: stored(&samples.mag),
        }
    }

    /// The gesture rebuilt through the calibration: the calibrated 1 kHz
    /// stream (with compass and magnetometer readings, which the calibrated
    /// tables do not keep) and the base-station time of each of its
    /// samples, s. `fuse` starts from here too. Pure computation, so it
    /// runs on any core.
    pub fn stream(&self, cal: &NodeCalibration) -> Result<TimedStream> {
        let (node, high) = (self.node, &self.high);
        let mut records: Vec<TimedRecord> = Vec::with_capacity(
            self.high.len() + self.low.len() + self.compass.len() + self.mag.len(),
        );
        let imu = |s: &RawImuSample| ImuRecord {
            gyro: s.gyro_counts,
            acc: s.acc_counts,
            timestamp_ms: s.node_time_ms as u16,
        };
        let timed = |t: u64, record| TimedRecord {
            node,
            time_ms: t,
            record,
        };
        records.extend(
            self.high
                .iter()
                .map(|s| timed(s.sample.node_time_ms, Record::High(imu(&s.sample)))),
        );
        records.extend(
            self.low
                .iter()
                .map(|s| timed(s.sample.node_time_ms, Record::Low(imu(&s.sample)))),
        );
        records.extend(self.compass.iter().map(|c| {
            timed(
                c.sample.node_time_ms,
                Record::Compass(CompassRecord {
                    heading_decideg: c.sample.heading_decideg,
                    pitch_decideg: c.sample.pitch_decideg,
                    roll_decideg: c.sample.roll_decideg,
                    timestamp_ms: c.sample.node_time_ms as u16,
                }),
            )
        }));
        records.extend(self.mag.iter().map(|m| {
            timed(
                m.sample.node_time_ms,
                Record::Meta(MetaRecord {
                    timestamp_ms: m.sample.node_time_ms as u16,
                    meta: Meta::Magnetometer {
                        raw: m.sample.mag_counts,
                    },
                }),
            )
        }));
        // stable: same-millisecond records keep the order high, low, compass, mag
        records.sort_by_key(|r| r.time_ms);
        let stream = assemble_node_stream(&records, cal, &StreamSettings::default())
            .map_err(|source| PipelineError::Stream { node, source })?;
        // base time of each node ms, from the stored high-range samples
        let base_of = |t: u64| -> f64 {
            let i = high.partition_point(|h| h.sample.node_time_ms < t);
            let (a, b) = match (i.checked_sub(1).and_then(|j| high.get(j)), high.get(i)) {
                (_, Some(b)) if b.sample.node_time_ms == t => return b.base_time_s,
                (Some(a), Some(b)) => (a, b),
                (Some(a), None) => return a.base_time_s + (t - a.sample.node_time_ms) as f64 / 1e3,
                (None, Some(b)) => return b.base_time_s - (b.sample.node_time_ms - t) as f64 / 1e3,
                (None, None) => return t as f64 / 1e3,
            };
            let f = (t - a.sample.node_time_ms) as f64
                / (b.sample.node_time_ms - a.sample.node_time_ms) as f64;
            a.base_time_s + f * (b.base_time_s - a.base_time_s)
        };
        let times = stream.samples.iter().map(|s| base_of(s.time_ms)).collect();
        Ok((stream, times))
    }

    /// The gesture through the calibration as the calibrated tables keep
    /// it: (CALIB_GESTURE_DATA rows, CALIB_LOW_GESTURE_DATA rows).
    pub fn calibrated(&self, cal: &NodeCalibration) -> Result<CalibratedRows> {
        let (stream, times) = self.stream(cal)?;
        Ok(self.calibrated_rows(cal, &stream, &times))
    }

    /// [`RawNode::calibrated`] from the stream [`RawNode::stream`] gave.
    pub fn calibrated_rows(
        &self,
        cal: &NodeCalibration,
        stream: &inkine_calib::NodeStream,
        times: &[f64],
    ) -> CalibratedRows {
        let rows = stream
            .samples
            .iter()
            .zip(times)
            .map(|(s, &base_time_s)| CalibSample {
                base_time_s,
                acc_m_s2: s.specific_force_m_s2.into(),
                gyro_rad_s: s.angular_rate_rad_s.into(),
                flags: flag_bits(&s.flags),
            })
            .collect();
        let low_rows = self
            .low
            .iter()
            .map(|s| {
                let r = ImuRecord {
                    gyro: s.sample.gyro_counts,
                    acc: s.sample.acc_counts,
                    timestamp_ms: s.sample.node_time_ms as u16,
                };
                let v = inkine_calib::imu_to_si(&cal.low_gyro, &cal.low_acc, &r);
                CalibSample {
                    base_time_s: s.base_time_s,
                    acc_m_s2: v.specific_force_m_s2.into(),
                    gyro_rad_s: v.angular_rate_rad_s.into(),
                    flags: 0,
                }
            })
            .collect();
        (rows, low_rows)
    }
}
