//! Calibration: a node's model stored as a new immutable version, and a
//! session's raw gesture samples turned into calibrated SI samples with the
//! session's recorded calibrations, under a run that records them.

use crate::error::{PipelineError, Result};
use crate::inputs::{InputChange, InputChoice, record_run, resolve};
use crate::raw::{CalibratedRows, RawNode};
use inkine_calib::{NodeCalibration, StreamSettings};
use inkine_store::{CalibrationId, ChannelCalibration, GestureId, RunId, SessionId, Source, Store};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;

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

/// Stores `cal` as a new calibration version of its node, made as `source`
/// says (the node is registered if new). Sessions that recorded an earlier
/// version keep it.
pub fn store_model(
    store: &mut Store,
    cal: &NodeCalibration,
    source: &Source,
) -> Result<CalibrationId> {
    cal.check().map_err(|source| PipelineError::Model {
        node: cal.node,
        source,
    })?;
    if !store.nodes()?.iter().any(|n| n.id == cal.node) {
        store.upsert_node(cal.node, cal.hardware_revision, "")?;
    }
    Ok(store.set_node_calibration(cal.node, &channels(cal), cal, source)?)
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
pub type Calibrated = Vec<CalibratedRows>;

/// Calibrates every gesture of `session` with the session's recorded
/// calibrations (or, with [`InputChoice::Latest`], the nodes' latest),
/// replacing earlier results, under one run; `progress` is told the
/// gesture-nodes done out of the total. Every node must have a calibration
/// before anything is written.
pub fn calibrate_session(
    store: &mut Store,
    session: SessionId,
    choice: InputChoice,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<CalibrateOutput> {
    let gestures = store.gestures(session)?;
    let inputs = resolve(
        store,
        session,
        gestures.iter().flat_map(|g| g.nodes.iter().copied()),
        choice,
    )?;
    let run = record_run(store, &inputs, "calibrate", None, calibrate_settings())?;
    crate::inputs::record_calibration_flags(store, &store.session(session)?, &inputs, run)?;
    let models = inputs.models();
    // the calibrated-sample writer checks its parents: no per-row checks in between
    let nodes = store.bulk(|store| calibrate_all(store, &gestures, &models, run, progress))?;
    Ok(CalibrateOutput {
        run,
        changes: inputs.changes,
        nodes,
    })
}

/// What a calibration run did.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrateOutput {
    /// The run.
    pub run: RunId,
    /// What changed in the session's recorded inputs for it.
    pub changes: Vec<InputChange>,
    /// Per node.
    pub nodes: Vec<NodeResult>,
}

/// The settings of a calibration run, as its record keeps them.
pub fn calibrate_settings() -> String {
    format!("stream: {:?}", StreamSettings::default())
}

/// [`calibrate_session`]'s rounds, every node's model at hand.
fn calibrate_all(
    store: &mut Store,
    gestures: &[inkine_store::Gesture],
    models: &BTreeMap<u8, Arc<NodeCalibration>>,
    run: RunId,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Vec<NodeResult>> {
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
            .collect::<Result<Vec<_>>>()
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
                        let model = models
                            .get(&r.node)
                            .ok_or(PipelineError::NoCalibration { node: r.node })?;
                        r.calibrated(model).map_err(|e| e.in_gesture(g))
                    })
                    .collect::<Result<Calibrated>>()
            },
            || -> Result<_> {
                let write = |store: &mut Store| -> Result<()> {
                    if let Some((which, rows)) = written.take() {
                        write_round(store, &which, rows, run, &mut results)?;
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
        write_round(store, &which, rows, run, &mut results)?;
    }
    Ok(results.into_values().collect())
}

/// Writes one round's calibrated rows under `run` and counts them per node.
pub fn write_round(
    store: &mut Store,
    which: &[(GestureId, u8)],
    calibrated: Calibrated,
    run: RunId,
    results: &mut BTreeMap<u8, NodeResult>,
) -> Result<()> {
    for (&(gesture, node), (rows, low)) in which.iter().zip(calibrated) {
        store.replace_calibrated(gesture, node, &rows, &low)?;
        store.set_calibrated_run(gesture, node, run)?;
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
