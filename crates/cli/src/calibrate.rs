//! `inkine node calibrate` and `inkine calibrate`: storing a node's
//! calibration model (known, or fitted from rig recordings in [`rig`],
//! which also holds `session align`), and turning a session's raw gesture
//! samples into calibrated SI samples with it.

pub mod rig;

use crate::args::{CalibrateArgs, NodeCalibrateArgs};
use crate::output::{json, progress};
use crate::people::open;
use anyhow::Context;
use inkine_calib::{NodeCalibration, RangeSource, StreamSettings, assemble_node_stream};
use inkine_protocol::{CompassRecord, ImuRecord, Meta, MetaRecord, Record, TimedRecord};
use inkine_store::{
    CalibSample, ChannelCalibration, GestureId, ImuRange, RawCompassSample, RawImuSample,
    RawMagSample, SessionId, Store, Stored, import::NodeSamples,
};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

fn store_sensor(s: inkine_calib::Sensor) -> inkine_store::Sensor {
    match s {
        inkine_calib::Sensor::HighAcc => inkine_store::Sensor::AccHigh,
        inkine_calib::Sensor::LowAcc => inkine_store::Sensor::AccLow,
        inkine_calib::Sensor::HighGyro => inkine_store::Sensor::GyroHigh,
        inkine_calib::Sensor::LowGyro => inkine_store::Sensor::GyroLow,
    }
}

/// The NODE_OFFSET_DATA rows of a model.
pub fn channels(cal: &NodeCalibration) -> Vec<ChannelCalibration> {
    let mut out = Vec::new();
    for sensor in [
        inkine_calib::Sensor::HighAcc,
        inkine_calib::Sensor::LowAcc,
        inkine_calib::Sensor::HighGyro,
        inkine_calib::Sensor::LowGyro,
    ] {
        for (axis, c) in cal.sensor(sensor).axes.iter().enumerate() {
            out.push(ChannelCalibration {
                sensor: store_sensor(sensor),
                axis: axis as u8,
                slope_counts_per_si: c.slope_counts_per_si,
                offset_counts: c.offset_counts,
                offset_sigma_counts: c.offset_sigma_counts,
            });
        }
    }
    out
}

/// Stores `cal` as its node's calibration (the node is registered if new).
pub fn store_model(store: &mut Store, cal: &NodeCalibration) -> anyhow::Result<()> {
    cal.check()
        .with_context(|| format!("calibration of node {}", cal.node))?;
    if !store.nodes()?.iter().any(|n| n.id == cal.node) {
        store.upsert_node(cal.node, cal.hardware_revision, "")?;
    }
    store.set_node_calibration(cal.node, &channels(cal), cal)?;
    Ok(())
}

/// `inkine node calibrate ID --model FILE` (or `--rig SHEET...`)
pub fn node(db: &std::path::Path, a: &NodeCalibrateArgs) -> anyhow::Result<()> {
    let Some(model) = &a.model else {
        return rig::node(db, a);
    };
    let name = model.display().to_string();
    let text = std::fs::read_to_string(model).with_context(|| name.clone())?;
    let mut cal: NodeCalibration =
        serde_json::from_str(&text).with_context(|| format!("{name}: not a node calibration"))?;
    if cal.node != a.id {
        anyhow::bail!(
            "{name}: the model is for node {}, not node {}",
            cal.node,
            a.id
        );
    }
    if let Some(rev) = a.hw_rev {
        cal.hardware_revision = rev;
    }
    let mut store = open(db)?;
    store_model(&mut store, &cal)?;
    if a.json {
        return json(&cal);
    }
    println!("node {}: calibration stored", cal.node);
    Ok(())
}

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
    pub fn load(store: &Store, gesture: GestureId, node: u8) -> anyhow::Result<Self> {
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
    pub fn stream(
        &self,
        cal: &NodeCalibration,
    ) -> anyhow::Result<(inkine_calib::NodeStream, Vec<f64>)> {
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
            .with_context(|| format!("node {node}"))?;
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
    pub fn calibrated(
        &self,
        cal: &NodeCalibration,
    ) -> anyhow::Result<(Vec<CalibSample>, Vec<CalibSample>)> {
        let (stream, times) = self.stream(cal)?;
        Ok(self.calibrated_rows(cal, &stream, &times))
    }

    /// [`RawNode::calibrated`] from the stream [`RawNode::stream`] gave.
    pub fn calibrated_rows(
        &self,
        cal: &NodeCalibration,
        stream: &inkine_calib::NodeStream,
        times: &[f64],
    ) -> (Vec<CalibSample>, Vec<CalibSample>) {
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

/// What `calibrate` did for one node.
#[derive(Debug, Clone, Serialize)]
pub struct NodeResult {
    /// The node.
    pub node: u8,
    /// Gestures calibrated.
    pub gestures: u64,
    /// Rows of the 1 kHz stream written (CALIB_GESTURE_DATA).
    pub stream_samples: u64,
    /// Low-range rows written (CALIB_LOW_GESTURE_DATA).
    pub low_samples: u64,
    /// Stream samples with a saturated axis.
    pub saturated_samples: u64,
}

/// Gesture-nodes read, calibrated and written per round. Rounds overlap:
/// while one round's gesture-nodes are calibrated on the cores, the
/// database writes the round before and, on a second connection, reads the
/// round after; a day's raw samples never sit in memory at once.
const ROUND: usize = 32;

/// One round's calibrated rows, by gesture-node: (stream rows, low rows).
pub(crate) type Calibrated = Vec<(Vec<CalibSample>, Vec<CalibSample>)>;

/// Calibrates every gesture of `session` with its nodes' stored models,
/// replacing earlier results; `progress` is told the gesture-nodes done
/// out of the total. Every node must have a model before anything is
/// written.
pub fn calibrate_session(
    store: &mut Store,
    session: SessionId,
    progress: &mut dyn FnMut(u64, u64),
) -> anyhow::Result<Vec<NodeResult>> {
    let gestures = store.gestures(session)?;
    let models = node_models(store, gestures.iter().flat_map(|g| g.nodes.iter().copied()))?;
    // the calibrated-sample writer checks its parents: no per-row checks in between
    store.bulk(|store| calibrate_all(store, &gestures, &models, progress))
}

/// The stored calibration of every node in `nodes`; fails, naming the
/// first node without one, before anything is written.
pub(crate) fn node_models(
    store: &Store,
    nodes: impl IntoIterator<Item = u8>,
) -> anyhow::Result<BTreeMap<u8, NodeCalibration>> {
    let mut models = BTreeMap::new();
    for n in nodes {
        if models.contains_key(&n) {
            continue;
        }
        let Some(model) = store.node_model::<NodeCalibration>(n)? else {
            anyhow::bail!(
                "node {n} has no calibration (store one with `inkine node calibrate {n} --rig SHEET...` or `--model FILE`)"
            );
        };
        models.insert(n, model);
    }
    Ok(models)
}

/// [`calibrate_session`]'s rounds, every node's model at hand.
fn calibrate_all(
    store: &mut Store,
    gestures: &[inkine_store::Gesture],
    models: &BTreeMap<u8, NodeCalibration>,
    progress: &mut dyn FnMut(u64, u64),
) -> anyhow::Result<Vec<NodeResult>> {
    let work: Vec<(GestureId, u8)> = gestures
        .iter()
        .flat_map(|g| g.nodes.iter().map(move |&n| (g.id, n)))
        .collect();
    let total = work.len() as u64;
    let mut results: BTreeMap<u8, NodeResult> = BTreeMap::new();
    let load = |store: &Store, round: Option<&[(GestureId, u8)]>| {
        round
            .unwrap_or_default()
            .iter()
            .map(|&(g, n)| Ok(((g, n), RawNode::load(store, g, n)?)))
            .collect::<anyhow::Result<Vec<_>>>()
    };
    let mut reader = store.reader()?;
    let mut rounds = work.chunks(ROUND);
    let mut raw = load(store, rounds.next())?;
    let mut written: Option<(Vec<(GestureId, u8)>, Calibrated)> = None;
    let mut done = 0;
    while !raw.is_empty() {
        let next = rounds.next();
        let (calibrated, io) = rayon::join(
            || {
                raw.par_iter()
                    .map(|((g, _), r)| {
                        r.calibrated(&models[&r.node])
                            .with_context(|| format!("gesture {g}"))
                    })
                    .collect::<anyhow::Result<Calibrated>>()
            },
            || -> anyhow::Result<_> {
                let write = |store: &mut Store| -> anyhow::Result<()> {
                    if let Some((which, rows)) = written.take() {
                        write_round(store, &which, rows, &mut results)?;
                    }
                    Ok(())
                };
                let (wrote, next) =
                    crate::rounds::write_and_read(store, reader.as_mut(), write, |reader| {
                        load(reader, next)
                    });
                wrote?;
                next
            },
        );
        let next = io?;
        done += raw.len() as u64;
        let which = raw.iter().map(|(gn, _)| *gn).collect();
        written = Some((which, calibrated?));
        raw = next;
        progress(done, total);
    }
    if let Some((which, rows)) = written {
        write_round(store, &which, rows, &mut results)?;
    }
    Ok(results.into_values().collect())
}

/// Writes one round's calibrated rows and counts them per node.
pub(crate) fn write_round(
    store: &mut Store,
    which: &[(GestureId, u8)],
    calibrated: Calibrated,
    results: &mut BTreeMap<u8, NodeResult>,
) -> anyhow::Result<()> {
    for (&(gesture, node), (rows, low)) in which.iter().zip(calibrated) {
        store.replace_calibrated(gesture, node, &rows, &low)?;
        let e = results.entry(node).or_insert(NodeResult {
            node,
            gestures: 0,
            stream_samples: 0,
            low_samples: 0,
            saturated_samples: 0,
        });
        e.gestures += 1;
        e.stream_samples += rows.len() as u64;
        e.low_samples += low.len() as u64;
        e.saturated_samples += rows.iter().filter(|s| s.flags & 0o444444 != 0).count() as u64;
    }
    Ok(())
}

/// `inkine calibrate --session ID`
pub fn run(db: &std::path::Path, a: &CalibrateArgs) -> anyhow::Result<()> {
    let mut store = open(db)?;
    let session = SessionId(a.session);
    let bar = progress(0, "calibrating");
    let results = calibrate_session(&mut store, session, &mut |done, total| {
        bar.set_length(total);
        bar.set_position(done);
    })?;
    bar.finish_and_clear();
    let gestures = store.gestures(session)?;
    if a.json {
        return json(&results);
    }
    println!(
        "session {}: {} gestures calibrated",
        session,
        gestures.len()
    );
    for r in &results {
        print_node_result(r);
    }
    Ok(())
}

/// One node's calibration, as the text output shows it.
pub(crate) fn print_node_result(r: &NodeResult) {
    println!(
        "  node {}: {} gestures, {} samples at 1 kHz ({} with a saturated axis), {} low-range samples",
        r.node, r.gestures, r.stream_samples, r.saturated_samples, r.low_samples
    );
}
