//! Records + calibration → [`NodeStream`]: the one place that knows the
//! order of the stages (counts → upsampled low counts → SI → merge), as
//! the pipeline facade does for the crates.
//!
//! The low range is interpolated in counts and converted afterwards: the
//! conversion is linear, so for per-axis lines this is the same as
//! interpolating SI values, and a full 3×3 model (which mixes channels
//! that were sampled at different instants) then sees all three channels
//! at the same instant.

use crate::apply::compass_to_orientation;
use crate::error::ModelError;
use crate::merge::{LowReading, MergeSettings, RangeMerger, RangeSource};
use crate::model::{CalibrationSet, NodeCalibration, at_adc_limit};
use crate::stream::{AxisFlags, NodeStream, SampleFlags, StreamAccount, StreamSample};
use crate::upsample::{AxisSample, Interpolated, Resampler, UpsampleSettings, axis_instant_ms};
use inkine_frames::CompassFrame;
use inkine_protocol::{ConfigKey, ImuRecord, Meta, Record, TimedRecord};
use nalgebra::Vector3;
use std::collections::BTreeSet;

/// Settings of the whole conversion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StreamSettings {
    /// The high/low hand-over.
    pub merge: MergeSettings,
    /// Low-range upsampling.
    pub upsample: UpsampleSettings,
    /// Where magnetic north lies in the world.
    pub compass: CompassFrame,
}

/// Why no stream could be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StreamError {
    /// The node logged no high-range record: there is no 1 kHz grid.
    #[error("node {node}: no high-range records, so no 1 kHz grid")]
    NoHighRange {
        /// The node.
        node: u8,
    },
    /// No calibration in the set for this node (at the revision it logged,
    /// or, if it logged none, no single entry for the node).
    #[error("node {node}: no calibration for hardware revision {revision:?}")]
    NoCalibration {
        /// The node.
        node: u8,
        /// The revision the node logged, if any.
        revision: Option<u32>,
    },
    /// The calibration cannot be applied.
    #[error("node {node}: unusable calibration")]
    Model {
        /// The node.
        node: u8,
        /// What is wrong with it.
        source: ModelError,
    },
}

/// Sorts by time and drops repeated instants, counting them.
fn sorted_unique(mut v: Vec<(u64, ImuRecord)>, dropped: &mut u64) -> Vec<(u64, ImuRecord)> {
    // Decoded logs are in order already; sorting is for merged or
    // reordered inputs.
    if !v.is_sorted_by_key(|(t, _)| *t) {
        v.sort_by_key(|(t, _)| *t);
    }
    let before = v.len();
    v.dedup_by_key(|(t, _)| *t);
    *dropped += (before - v.len()) as u64;
    v
}

/// The index of the first grid instant at or after `t`, if any.
fn slot(grid: &[(u64, ImuRecord)], t: u64) -> Option<usize> {
    let i = grid.partition_point(|(g, _)| *g < t);
    (i < grid.len()).then_some(i)
}

/// Builds the stream of `calibration.node` from `records` (records of
/// other nodes are ignored).
pub fn assemble_node_stream(
    records: &[TimedRecord],
    calibration: &NodeCalibration,
    settings: &StreamSettings,
) -> Result<NodeStream, StreamError> {
    let node = calibration.node;
    calibration
        .check()
        .map_err(|source| StreamError::Model { node, source })?;
    let mut account = StreamAccount::default();
    let mut high = Vec::new();
    let mut low = Vec::new();
    let mut compass = Vec::new();
    let mut magnetometer = Vec::new();
    for r in records.iter().filter(|r| r.node == node) {
        match &r.record {
            Record::High(x) => high.push((r.time_ms, *x)),
            Record::Low(x) => low.push((r.time_ms, *x)),
            Record::Compass(c) => compass.push((r.time_ms, *c)),
            Record::Meta(m) => {
                if let Meta::Magnetometer { raw } = m.meta {
                    magnetometer.push((r.time_ms, raw));
                }
            }
        }
    }
    let high = sorted_unique(high, &mut account.high_duplicates);
    if high.is_empty() {
        return Err(StreamError::NoHighRange { node });
    }
    let low = sorted_unique(low, &mut account.low_duplicates);
    account.high_records = high.len() as u64;
    account.low_records = low.len() as u64;

    // Six low-range count series, gyro and acc axis i sharing instants. A
    // sample is clipped at the ADC rails, or beyond the merge limit: a low
    // range sensor saturates on its own (near its range, before the ADC
    // does), and such a sample must not bend the interpolation beside it.
    let merger = RangeMerger::new(calibration, &settings.merge);
    let series = |cal: &crate::model::SensorCal,
                  limit: [f64; 3],
                  pick: &dyn Fn(&ImuRecord) -> [u16; 3],
                  axis: usize|
     -> Vec<AxisSample> {
        low.iter()
            .map(|(t, r)| {
                let c = pick(r)[axis];
                let beyond = cal.axes[axis].to_si(f64::from(c)).abs() >= limit[axis];
                AxisSample {
                    time_ms: axis_instant_ms(*t, axis),
                    value: f64::from(c),
                    clipped: at_adc_limit(c) || beyond,
                }
            })
            .collect()
    };
    let gyro_series: [Vec<AxisSample>; 3] = [0, 1, 2].map(|a| {
        series(
            &calibration.low_gyro,
            merger.gyro_limit_rad_s(),
            &|r| r.gyro,
            a,
        )
    });
    let acc_series: [Vec<AxisSample>; 3] =
        [0, 1, 2].map(|a| series(&calibration.low_acc, merger.acc_limit_m_s2(), &|r| r.acc, a));
    let mut gyro_rs = [0, 1, 2].map(|a| Resampler::new(&gyro_series[a], settings.upsample));
    let mut acc_rs = [0, 1, 2].map(|a| Resampler::new(&acc_series[a], settings.upsample));

    let mut samples = Vec::with_capacity(high.len());
    for (t, rec) in &high {
        let tf = *t as f64;
        let hi = calibration.high_to_si(rec);
        let gyro_lo = [0, 1, 2].map(|a| gyro_rs[a].at(tf));
        let acc_lo = [0, 1, 2].map(|a| acc_rs[a].at(tf));
        let gyro_low = low_si(&calibration.low_gyro, gyro_lo);
        let acc_low = low_si(&calibration.low_acc, acc_lo);
        let mut flags = SampleFlags::default();
        let mut angular_rate_rad_s = Vector3::zeros();
        let mut specific_force_m_s2 = Vector3::zeros();
        for a in 0..3 {
            let g = merger.gyro(a, gyro_low[a], hi.angular_rate_rad_s[a]);
            angular_rate_rad_s[a] = g.value;
            flags.gyro[a] = AxisFlags {
                source: g.source,
                saturated: g.source != RangeSource::Low && hi.gyro_at_limit[a],
            };
            let f = merger.acc(a, acc_low[a], hi.specific_force_m_s2[a]);
            specific_force_m_s2[a] = f.value;
            flags.acc[a] = AxisFlags {
                source: f.source,
                saturated: f.source != RangeSource::Low && hi.acc_at_limit[a],
            };
        }
        if flags
            .acc
            .iter()
            .chain(&flags.gyro)
            .all(|f| f.source == RangeSource::HighOnly)
        {
            account.samples_without_low += 1;
        }
        samples.push(StreamSample {
            time_ms: *t,
            specific_force_m_s2,
            angular_rate_rad_s,
            compass_orientation: None,
            magnetic_field_node_ut: None,
            flags,
        });
    }
    for (t, c) in &compass {
        match compass_to_orientation(&settings.compass, c) {
            Err(_) => account.compass_rejected += 1,
            Ok(q) => match slot(&high, *t) {
                Some(i) => {
                    samples[i].compass_orientation = Some(q);
                    account.compass_records += 1;
                }
                None => account.outside_span += 1,
            },
        }
    }
    for (t, raw) in &magnetometer {
        match slot(&high, *t) {
            Some(i) => {
                samples[i].magnetic_field_node_ut = Some(calibration.magnetometer_to_node_ut(*raw));
                account.magnetometer_records += 1;
            }
            None => account.outside_span += 1,
        }
    }
    Ok(NodeStream {
        node,
        hardware_revision: calibration.hardware_revision,
        segment_from_node: calibration.mounting.segment_from_node(),
        samples,
        account,
    })
}

/// The hardware revision `node` logged (its last `HARDWARE_REVISION`
/// config record), if any.
pub fn logged_hardware_revision(records: &[TimedRecord], node: u8) -> Option<u32> {
    records
        .iter()
        .rev()
        .filter(|r| r.node == node)
        .filter_map(|r| match &r.record {
            Record::Meta(m) => match m.meta {
                Meta::Config { key, value } if key == ConfigKey::HARDWARE_REVISION => Some(value),
                _ => None,
            },
            _ => None,
        })
        .next()
}

/// The calibration for `node` in `set`: the entry for the revision it
/// logged, or, when it logged none, the node's only entry.
pub fn calibration_for<'a>(
    records: &[TimedRecord],
    node: u8,
    set: &'a CalibrationSet,
) -> Result<&'a NodeCalibration, StreamError> {
    let revision = logged_hardware_revision(records, node);
    let found = match revision {
        Some(rev) => set.get(node, rev),
        None => {
            let mut of_node = set.nodes.iter().filter(|c| c.node == node);
            match (of_node.next(), of_node.next()) {
                (Some(only), None) => Some(only),
                _ => None,
            }
        }
    };
    found.ok_or(StreamError::NoCalibration { node, revision })
}

/// One stream per node that logged anything, each with the calibration
/// [`calibration_for`] finds; a node without one gets its error, the
/// others their streams.
pub fn assemble_all(
    records: &[TimedRecord],
    set: &CalibrationSet,
    settings: &StreamSettings,
) -> Vec<(u8, Result<NodeStream, StreamError>)> {
    let nodes: BTreeSet<u8> = records.iter().map(|r| r.node).collect();
    nodes
        .into_iter()
        .map(|node| {
            let stream = calibration_for(records, node, set)
                .and_then(|cal| assemble_node_stream(records, cal, settings));
            (node, stream)
        })
        .collect()
}

/// Converts interpolated low-range counts to SI with the sensor's model.
/// A full 3×3 model needs all three channels; per-axis lines do not.
fn low_si(
    cal: &crate::model::SensorCal,
    counts: [Option<Interpolated>; 3],
) -> [Option<LowReading>; 3] {
    if cal.full.is_some() {
        let [Some(x), Some(y), Some(z)] = counts else {
            return [None; 3];
        };
        let v = cal.to_si_f64(Vector3::new(x.value, y.value, z.value));
        let clipped = x.clipped || y.clipped || z.clipped;
        return [0, 1, 2].map(|a| {
            Some(LowReading {
                value: v[a],
                clipped,
            })
        });
    }
    [0, 1, 2].map(|a| {
        counts[a].map(|c| LowReading {
            value: cal.axes[a].to_si(c.value),
            clipped: c.clipped,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use inkine_protocol::{CompassRecord, MetaRecord};

    fn rec(node: u8, time_ms: u64, record: Record) -> TimedRecord {
        TimedRecord {
            node,
            time_ms,
            record,
        }
    }

    /// Records a node would log for a constant state, per the schedule:
    /// high every ms, low every 3 ms, compass every 150 ms.
    fn constant_log(
        cal: &NodeCalibration,
        omega: Vector3<f64>,
        f: Vector3<f64>,
        ms: u64,
    ) -> Vec<TimedRecord> {
        let imu = |gyro: &crate::SensorCal, acc: &crate::SensorCal| ImuRecord {
            gyro: [0, 1, 2].map(|a| gyro.axes[a].to_adc(omega[a])),
            acc: [0, 1, 2].map(|a| acc.axes[a].to_adc(f[a])),
            timestamp_ms: 0,
        };
        let mut v = Vec::new();
        for t in 0..ms {
            v.push(rec(1, t, Record::High(imu(&cal.high_gyro, &cal.high_acc))));
            if t % 3 == 2 {
                v.push(rec(1, t, Record::Low(imu(&cal.low_gyro, &cal.low_acc))));
            }
            if t % 150 == 5 {
                v.push(rec(
                    1,
                    t,
                    Record::Compass(CompassRecord {
                        heading_decideg: 900,
                        pitch_decideg: 0,
                        roll_decideg: 0,
                        timestamp_ms: t as u16,
                    }),
                ));
            }
        }
        v.push(rec(
            1,
            20,
            Record::Meta(MetaRecord {
                timestamp_ms: 20,
                meta: Meta::Magnetometer {
                    raw: [200, 0, -400],
                },
            }),
        ));
        v.push(rec(2, 10, Record::High(ImuRecord::default())));
        v
    }

    #[test]
    fn constant_state_comes_out_in_si() {
        let cal = NodeCalibration::nominal(1, 1);
        let omega = Vector3::new(0.5, -1.0, 2.0);
        let f = Vector3::new(0.0, 9.80665, 3.0);
        let log = constant_log(&cal, omega, f, 600);
        let s = assemble_node_stream(&log, &cal, &StreamSettings::default()).unwrap();
        assert_eq!(s.samples.len(), 600);
        assert_eq!(s.account.compass_records, 4);
        assert_eq!(s.account.magnetometer_records, 1);
        assert!(s.gaps().is_empty());
        // Inside the low series every axis comes from the low range.
        let mid = &s.samples[300];
        assert!(mid.flags.all_low());
        let lsb_g = cal.low_gyro.axes[0].lsb_si();
        let lsb_a = cal.low_acc.axes[0].lsb_si();
        assert!((mid.angular_rate_rad_s - omega).abs().max() <= 0.5 * lsb_g + 1e-12);
        assert!((mid.specific_force_m_s2 - f).abs().max() <= 0.5 * lsb_a + 1e-12);
        // At t = 0 only the x axis of the first low record (logged at 2) exists.
        let first = s.samples[0].flags.acc.map(|a| a.source);
        assert_eq!(
            first,
            [
                RangeSource::Low,
                RangeSource::HighOnly,
                RangeSource::HighOnly
            ]
        );
        assert_eq!(s.compass().count(), 4);
        assert_eq!(
            s.index_of(20)
                .map(|i| s.samples[i].magnetic_field_node_ut.is_some()),
            Some(true)
        );
    }

    #[test]
    fn fast_rotation_hands_over_to_high() {
        let cal = NodeCalibration::nominal(1, 1);
        let omega = Vector3::new(10.0, 0.0, 0.0); // 573 °/s, beyond the low range
        let log = constant_log(&cal, omega, Vector3::zeros(), 100);
        let s = assemble_node_stream(&log, &cal, &StreamSettings::default()).unwrap();
        let mid = &s.samples[50];
        assert_eq!(mid.flags.gyro[0].source, RangeSource::High);
        assert!((mid.angular_rate_rad_s.x - 10.0).abs() < cal.high_gyro.axes[0].lsb_si());
        assert!(!mid.flags.gyro[0].saturated);
    }

    #[test]
    fn streams_per_node_with_the_logged_revision() {
        let cal1 = NodeCalibration::nominal(1, 3);
        let mut log = constant_log(&cal1, Vector3::zeros(), Vector3::zeros(), 30);
        log.push(rec(
            1,
            0,
            Record::Meta(MetaRecord {
                timestamp_ms: 0,
                meta: Meta::Config {
                    key: ConfigKey::HARDWARE_REVISION,
                    value: 3,
                },
            }),
        ));
        let mut set = CalibrationSet::default();
        set.insert(NodeCalibration::nominal(1, 2));
        set.insert(cal1);
        let out = assemble_all(&log, &set, &StreamSettings::default());
        assert_eq!(out.len(), 2);
        let s1 = out[0].1.as_ref().unwrap();
        assert_eq!((s1.node, s1.hardware_revision), (1, 3));
        assert!(matches!(
            out[1].1,
            Err(StreamError::NoCalibration {
                node: 2,
                revision: None
            })
        ));
    }

    #[test]
    fn no_high_range_is_an_error() {
        let cal = NodeCalibration::nominal(7, 1);
        assert!(matches!(
            assemble_node_stream(&[], &cal, &StreamSettings::default()),
            Err(StreamError::NoHighRange { node: 7 })
        ));
    }
}
