//! `inkine fuse`: every gesture with calibrated samples on all five nodes
//! through the orientation smoother and the kinetics, into GESTURE_PHYSICS
//! and the statistics tables.
//!
//! The per-node streams are rebuilt from the stored raw samples with the
//! node's stored calibration (the same code as `calibrate`, because the
//! calibrated tables do not keep the compass and magnetometer readings the
//! smoother needs for heading), put on one 1 kHz base-station grid, and
//! fused. Reading and writing the database is sequential; the fusion of the
//! gestures runs on every core.

use crate::args::{FuseArgs, FusionModeArg};
use crate::calibrate::RawNode;
use crate::output::{json, progress, table};
use crate::people::open;
use anyhow::{Context, anyhow};
use inkine_calib::NodeCalibration;
use inkine_fusion::angles::angle_series;
use inkine_fusion::kinetics::direct::{KineticsSettings, fuse_direct};
use inkine_fusion::kinetics::{FusionOutput, GestureInput, NodeStream, Recorded};
use inkine_fusion::orientation::{Settings, smooth_stream};
use inkine_fusion::ragdoll::{Ragdoll, RagdollMode, RagdollSettings};
use inkine_fusion::skeleton::{
    Anthropometrics, BodyTable, Handedness, JointKind, SegmentKind, Skeleton,
};
use inkine_fusion::stats::{
    LAB_LOW_PASS_HZ, SegmentPeaks, Summary, pitch_metrics, pitch_metrics_low_passed, segment_peaks,
    session_segment_metadata,
};
use inkine_store::{
    CalibTable, Gesture, GestureId, GestureStats, JointSample, LowPassedPeaks, Peak, PitchStats,
    SegmentPeakRow, SessionId, SessionPitchSummary, Spread, Store, physics::SessionSegmentSummary,
};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;

const DT_S: f64 = 1e-3;
const MPH_PER_M_S: f64 = 2.236_936_292_054_402;

/// A gesture ready to fuse: its skeleton and input, and the grid's times.
pub(crate) struct Prepared {
    skeleton: Skeleton,
    handedness: Handedness,
    input: GestureInput,
    nodes: Vec<u8>,
    grid_base_s: Vec<f64>,
}

/// What one fused gesture produced.
pub(crate) struct Fused {
    joints: Vec<inkine_store::JointSeries>,
    stats: PitchStats,
    peaks: Vec<SegmentPeakRow>,
    /// Segment poses for the exports (SEGMENT_POSE).
    poses: Vec<inkine_store::SegmentPoseSeries>,
}

/// One fused gesture, for the summary.
#[derive(Debug, Serialize)]
pub struct FusedGesture {
    /// The gesture.
    pub gesture: GestureId,
    /// Its session.
    pub session: SessionId,
    /// Its number in the session.
    pub number: u32,
    /// Its statistics.
    pub stats: PitchStats,
}

/// A gesture that could not be fused, and why.
#[derive(Debug, Serialize)]
pub struct Skipped {
    /// The gesture.
    pub gesture: GestureId,
    /// Why.
    pub reason: String,
}

/// What `fuse` did.
#[derive(Debug, Serialize)]
pub struct FuseOutput {
    /// Fused gestures.
    pub fused: Vec<FusedGesture>,
    /// Skipped gestures.
    pub skipped: Vec<Skipped>,
}

/// The skeleton segments in chain order, with the store's name for each.
const CHAIN: [(SegmentKind, inkine_store::Segment); 5] = [
    (SegmentKind::Waist, inkine_store::Segment::Hip),
    (SegmentKind::Chest, inkine_store::Segment::Chest),
    (SegmentKind::UpperArm, inkine_store::Segment::UpperArm),
    (SegmentKind::Forearm, inkine_store::Segment::Forearm),
    (SegmentKind::Hand, inkine_store::Segment::Hand),
];

/// The player's skeleton with the session's node placement.
pub(crate) fn skeleton_of(
    store: &Store,
    session: &inkine_store::Session,
) -> anyhow::Result<(Skeleton, Handedness)> {
    let player = store.player(session.info.player)?;
    let p = &player.info;
    let default = Anthropometrics::default();
    // without measured lengths, the default pitcher's scaled by height
    let scale = p.height_m / default.height_m;
    let anthro = Anthropometrics {
        height_m: p.height_m,
        mass_kg: p.mass_kg,
        upper_arm_m: p
            .anthropometrics
            .map_or(default.upper_arm_m * scale, |a| a.upper_arm_length_m),
        forearm_m: p
            .anthropometrics
            .map_or(default.forearm_m * scale, |a| a.forearm_length_m),
        sternum_to_shoulder_m: p
            .anthropometrics
            .map_or(default.sternum_to_shoulder_m * scale, |a| {
                a.sternum_to_shoulder_m
            }),
        handedness: match p.pitching_hand {
            inkine_store::Hand::Left => Handedness::Left,
            inkine_store::Hand::Right => Handedness::Right,
        },
        ..default
    };
    // SESSION_DATA's measured node sites, the typical ones on this athlete for the rest
    let placement = crate::people::fusion_placement(&session.info.placement, &anthro);
    let skeleton = Skeleton::pitcher(&anthro, BodyTable::DeLeva, &placement)
        .with_context(|| format!("player {}", player.id))?;
    Ok((skeleton, anthro.handedness))
}

/// What fusing a gesture takes: its nodes' raw samples (in chain order),
/// their models, and the session's skeleton.
pub(crate) struct Loaded {
    pub(crate) skeleton: Skeleton,
    pub(crate) handedness: Handedness,
    pub(crate) nodes: Vec<(SegmentKind, RawNode, Arc<NodeCalibration>)>,
}

/// The node the session places on each segment of the chain, in chain
/// order; refuses a gesture without samples of one of them (`nodes`, the
/// nodes it has samples of).
pub(crate) fn chain_nodes(
    nodes: &[u8],
    session: &inkine_store::Session,
) -> anyhow::Result<Vec<(SegmentKind, inkine_store::Segment, u8)>> {
    let placed = session.info.placement.nodes();
    CHAIN
        .iter()
        .map(|&(kind, segment)| {
            let node = placed
                .iter()
                .find(|(s, _)| *s == segment)
                .map(|&(_, n)| n)
                .ok_or_else(|| anyhow!("the session places no node on the {segment}"))?;
            if !nodes.contains(&node) {
                anyhow::bail!("no samples of node {node} ({segment}) in this gesture");
            }
            Ok((kind, segment, node))
        })
        .collect()
}

/// Reads what fusing `gesture` needs; refuses a gesture some node of the
/// chain has no calibrated samples in.
fn load(
    store: &Store,
    gesture: &Gesture,
    session: &inkine_store::Session,
    body: &(Skeleton, Handedness),
    models: &mut BTreeMap<u8, Arc<NodeCalibration>>,
) -> anyhow::Result<Loaded> {
    let mut nodes = Vec::new();
    for (kind, segment, node) in chain_nodes(&gesture.nodes, session)? {
        if store.calibrated_count(gesture.id, node, CalibTable::Stream)? == 0 {
            anyhow::bail!(
                "no calibrated samples of node {node} ({segment}); run `inkine calibrate`"
            );
        }
        let model = match models.get(&node) {
            Some(m) => m.clone(),
            None => {
                let m: NodeCalibration = store
                    .node_model(node)?
                    .ok_or_else(|| anyhow!("node {node} has no calibration"))?;
                let m = Arc::new(m);
                models.insert(node, m.clone());
                m
            }
        };
        nodes.push((kind, RawNode::load(store, gesture.id, node)?, model));
    }
    Ok(Loaded {
        skeleton: body.0.clone(),
        handedness: body.1,
        nodes,
    })
}

/// Builds a loaded gesture's fusion input: calibrated streams, smoothed
/// orientations, all on one 1 kHz base-station grid. Pure computation.
pub(crate) fn prepare(loaded: Loaded) -> anyhow::Result<Prepared> {
    let Loaded {
        skeleton,
        handedness,
        nodes: raw,
    } = loaded;
    let calibrated = raw
        .iter()
        .map(|(kind, raw, model)| Ok((*kind, raw.node, raw.stream(model)?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    drop(raw);
    prepare_streams(skeleton, handedness, calibrated)
}

/// A node's calibrated 1 kHz stream and the base-station time of each of
/// its samples, s ([`RawNode::stream`]).
pub(crate) type TimedStream = (inkine_calib::NodeStream, Vec<f64>);

/// [`prepare`] from the nodes' calibrated streams, in chain order with
/// their segment and node. Pure computation.
pub(crate) fn prepare_streams(
    mut skeleton: Skeleton,
    handedness: Handedness,
    calibrated: Vec<(SegmentKind, u8, TimedStream)>,
) -> anyhow::Result<Prepared> {
    let mut streams = Vec::new();
    let mut nodes = Vec::new();
    for (kind, node, (stream, times)) in calibrated {
        if stream.samples.len() < 100 {
            anyhow::bail!("node {node}: only {} samples", stream.samples.len());
        }
        let i = skeleton
            .index_of(kind)
            .ok_or_else(|| anyhow!("skeleton without {}", kind.name()))?;
        // The nodes' axes as worn are the segment's ISB axes (X anterior,
        // Y proximal, Z right), then the node's measured mounting.
        skeleton.segments[i].node.segment_to_node =
            inkine_fusion::kinetics::calibrated::segment_to_node(&stream)
                * inkine_fusion::frames::world::isb_from_segment();
        streams.push((stream, times));
        nodes.push(node);
    }
    // one grid on base-station time, where every node has samples
    let t0 = streams
        .iter()
        .map(|(_, t)| t[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let t1 = streams
        .iter()
        .map(|(_, t)| t[t.len() - 1])
        .fold(f64::INFINITY, f64::min);
    let overlap_s = t1 - t0;
    if overlap_s.is_nan() || overlap_s <= 0.2 {
        anyhow::bail!("the nodes overlap for {:.3} s only", (t1 - t0).max(0.0));
    }
    let n = ((t1 - t0) / DT_S).floor() as usize;
    let grid: Vec<f64> = (0..n).map(|k| t0 + k as f64 * DT_S).collect();
    let settings = Settings::default();
    let mut input_nodes = Vec::new();
    let mut corrections = Vec::new();
    for (stream, times) in &streams {
        let q = smooth_stream(&settings, stream, 0..stream.samples.len());
        let mut ns = NodeStream {
            specific_force_node_m_s2: Vec::with_capacity(n),
            omega_node_rad_s: Vec::with_capacity(n),
            orientation: Vec::with_capacity(n),
        };
        // The grid rises, so on sorted times the count of samples at or before each
        // grid instant only moves forward: a cursor instead of a search per instant.
        let sorted = times.is_sorted();
        let mut at_or_before = 0;
        for (k, &t) in grid.iter().enumerate() {
            let count = if sorted {
                while at_or_before < times.len() && times[at_or_before] <= t {
                    at_or_before += 1;
                }
                at_or_before
            } else {
                times.partition_point(|&x| x <= t)
            };
            let i = count.saturating_sub(1).min(times.len() - 2);
            let span = times[i + 1] - times[i];
            let u = if span > 0.0 {
                ((t - times[i]) / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (a, b) = (&stream.samples[i], &stream.samples[i + 1]);
            ns.specific_force_node_m_s2
                .push(a.specific_force_m_s2.lerp(&b.specific_force_m_s2, u));
            ns.omega_node_rad_s
                .push(a.angular_rate_rad_s.lerp(&b.angular_rate_rad_s, u));
            ns.orientation.push(q[i].slerp(&q[i + 1], u));
            if a.compass_orientation.is_some() || a.magnetic_field_node_ut.is_some() {
                corrections.push(k);
            }
        }
        input_nodes.push(ns);
    }
    corrections.sort_unstable();
    corrections.dedup();
    Ok(Prepared {
        skeleton,
        handedness,
        input: GestureInput {
            sample_period_s: DT_S,
            nodes: input_nodes,
            correction_samples: corrections,
            release_sample: None,
        },
        nodes,
        grid_base_s: grid,
    })
}

fn peak(p: (f64, usize)) -> Peak {
    Peak {
        value: p.0,
        index: p.1 as u32,
    }
}

/// The kinetics `fuse` runs: the defaults, recording only the series the
/// angles, statistics and stored physics read.
fn fuse_kinetics() -> KineticsSettings {
    KineticsSettings {
        recorded: Recorded::Essential,
        ..KineticsSettings::default()
    }
}

/// Fuses one prepared gesture.
pub(crate) fn fuse_one(p: &Prepared, mode: FusionModeArg) -> anyhow::Result<Fused> {
    let out: FusionOutput = match mode {
        FusionModeArg::Direct => fuse_direct(&p.skeleton, &p.input, &fuse_kinetics())?,
        FusionModeArg::PoseReset | FusionModeArg::Free => {
            let settings = RagdollSettings {
                mode: if mode == FusionModeArg::Free {
                    RagdollMode::Free
                } else {
                    RagdollMode::PoseReset
                },
                kinetics: fuse_kinetics(),
                ..RagdollSettings::default()
            };
            Ragdoll::new(p.skeleton.clone(), settings, DT_S)?.fuse(&p.input)?
        }
    };
    let angles = angle_series(&p.skeleton, &out, p.handedness);
    let metrics = pitch_metrics(&p.skeleton, &out, &angles, p.handedness, None)
        .ok_or_else(|| anyhow!("too few samples for pitch statistics"))?;
    let n = out.len().min(angles.len());
    let joints = out
        .joints
        .iter()
        .filter_map(|j| j.kind.map(|k| (k, j)))
        .map(|(kind, j)| inkine_store::JointSeries {
            joint: kind.name().to_string(),
            samples: (0..n)
                .map(|k| {
                    let a = &angles[k];
                    let angle = match kind {
                        JointKind::Trunk => a.trunk_zxy_rad,
                        JointKind::Shoulder => a.shoulder_yxy_rad,
                        JointKind::Elbow => a.elbow_zxy_rad,
                        JointKind::Wrist => a.wrist_zxy_rad,
                        // the ground joint has no anatomical angle
                        _ => [0.0; 3],
                    };
                    let f = j.force_world_n[k];
                    let m = j.moment_world_n_m[k];
                    JointSample {
                        sample_index: k as u32,
                        base_time_s: p.grid_base_s[k],
                        force_n: f.into(),
                        torque_n_m: m.into(),
                        impulse_n_s: (f * out.sample_period_s).into(),
                        angle_rad: angle,
                    }
                })
                .collect(),
        })
        .collect();
    let release = metrics.ball_release_index.min(n.saturating_sub(1));
    let stats = PitchStats {
        mode: mode.as_str().to_string(),
        samples: n as u32,
        max_external_rotation_rad: peak(metrics.max_external_rotation_rad),
        peak_ir_velocity_rad_s: peak(metrics.peak_internal_rotation_velocity_rad_s),
        peak_elbow_varus_n_m: peak(metrics.peak_elbow_varus_n_m),
        peak_shoulder_ir_n_m: peak(metrics.peak_shoulder_internal_rotation_n_m),
        peak_distraction_n: peak(metrics.peak_shoulder_distraction_n),
        release_index: release as u32,
        release_base_s: p.grid_base_s[release],
        low_passed: pitch_metrics_low_passed(
            &p.skeleton,
            &out,
            &angles,
            p.handedness,
            Some(metrics.ball_release_index),
            LAB_LOW_PASS_HZ,
        )
        .map(|m| LowPassedPeaks {
            cutoff_hz: LAB_LOW_PASS_HZ,
            max_external_rotation_rad: peak(m.max_external_rotation_rad),
            peak_ir_velocity_rad_s: peak(m.peak_internal_rotation_velocity_rad_s),
            peak_elbow_varus_n_m: peak(m.peak_elbow_varus_n_m),
            peak_shoulder_ir_n_m: peak(m.peak_shoulder_internal_rotation_n_m),
            peak_distraction_n: peak(m.peak_shoulder_distraction_n),
        }),
    };
    let peaks = segment_peaks(&p.skeleton, &p.input, &out)
        .iter()
        .map(|s| {
            let i = CHAIN.iter().position(|(k, _)| *k == s.segment).unwrap_or(0);
            SegmentPeakRow {
                node: p.nodes[i],
                segment: CHAIN[i].1.as_str().to_string(),
                peak_acc: Peak {
                    value: s.peak_acceleration_m_s2,
                    index: s.peak_acceleration_index as u32,
                },
                peak_omega: Peak {
                    value: s.peak_angular_velocity_rad_s,
                    index: s.peak_angular_velocity_index as u32,
                },
                peak_speed_m_s: s.peak_speed_mph / MPH_PER_M_S,
            }
        })
        .collect();
    Ok(Fused {
        poses: crate::export::poses::segment_poses(&p.skeleton, &out, &p.grid_base_s, n),
        joints,
        stats,
        peaks,
    })
}

/// A fusion summary as the store keeps it.
pub(crate) fn spread(s: Option<Summary>) -> Option<Spread> {
    s.map(|s| Spread {
        mean: s.mean,
        sd: s.sd,
        min: s.min,
        max: s.max,
    })
}

/// The session summary of the stored per-gesture statistics.
pub fn summarise(stats: &[GestureStats]) -> SessionPitchSummary {
    let of = |f: fn(&PitchStats) -> f64| spread(Summary::of(stats.iter().map(|g| f(&g.stats))));
    SessionPitchSummary {
        gestures: stats.len() as u32,
        max_external_rotation_rad: of(|s| s.max_external_rotation_rad.value),
        peak_ir_velocity_rad_s: of(|s| s.peak_ir_velocity_rad_s.value),
        peak_elbow_varus_n_m: of(|s| s.peak_elbow_varus_n_m.value),
        peak_shoulder_ir_n_m: of(|s| s.peak_shoulder_ir_n_m.value),
        peak_distraction_n: of(|s| s.peak_distraction_n.value),
    }
}

/// Gestures read, fused and written per round: the fusion of a round's
/// gestures runs on every core while the database writes the round before
/// and reads the round after, and a day's raw samples never sit in memory
/// at once.
pub(crate) const ROUND: usize = 16;

/// The session's per-segment summary (SESSION_SEGMENT_METADATA) of the
/// per-node peaks stored for its fused gestures.
fn segment_summary(
    store: &Store,
    session: &inkine_store::Session,
) -> anyhow::Result<Vec<SessionSegmentSummary>> {
    let kind_of = |name: &str| {
        let segment: inkine_store::Segment = name.parse().ok()?;
        CHAIN.iter().find(|(_, s)| *s == segment).copied()
    };
    let gestures: Vec<Vec<SegmentPeaks>> = store
        .segment_peaks(session.id)?
        .into_iter()
        .map(|g| {
            g.peaks
                .iter()
                .filter_map(|p| {
                    let (kind, _) = kind_of(&p.segment)?;
                    Some(SegmentPeaks {
                        segment: kind,
                        peak_acceleration_index: p.peak_acc.index as usize,
                        peak_acceleration_m_s2: p.peak_acc.value,
                        peak_angular_velocity_index: p.peak_omega.index as usize,
                        peak_angular_velocity_rad_s: p.peak_omega.value,
                        peak_speed_mph: p.peak_speed_m_s * MPH_PER_M_S,
                    })
                })
                .collect()
        })
        .collect();
    let placed = session.info.placement.nodes();
    Ok(session_segment_metadata(&gestures)
        .into_iter()
        .filter_map(|m| {
            let (_, segment) = CHAIN.iter().find(|(k, _)| *k == m.segment).copied()?;
            let mph = |x: Option<Summary>| {
                spread(x).map(|s| Spread {
                    mean: s.mean / MPH_PER_M_S,
                    sd: s.sd / MPH_PER_M_S,
                    min: s.min / MPH_PER_M_S,
                    max: s.max / MPH_PER_M_S,
                })
            };
            Some(SessionSegmentSummary {
                segment,
                node: placed.iter().find(|(s, _)| *s == segment).map(|&(_, n)| n),
                peak_speed_m_s: mph(m.speed_mph),
                peak_acc_m_s2: spread(m.acceleration_m_s2),
                peak_omega_rad_s: spread(m.angular_velocity_rad_s),
            })
        })
        .collect())
}

/// One gesture to fuse: its session, the session's skeleton, the gesture.
type Work<'a> = (
    &'a inkine_store::Session,
    Arc<(Skeleton, Handedness)>,
    Gesture,
);

/// Stores one round's fused gestures; the failed ones are skipped.
pub(crate) fn write_results(
    store: &mut Store,
    results: Vec<(Gesture, anyhow::Result<Fused>)>,
    fused: &mut Vec<FusedGesture>,
    skipped: &mut Vec<Skipped>,
) -> anyhow::Result<()> {
    for (g, r) in results {
        match r {
            Ok(f) => {
                store.replace_physics(g.id, &f.joints, &f.stats, &f.peaks)?;
                store.replace_poses(g.id, &f.poses)?;
                fused.push(FusedGesture {
                    gesture: g.id,
                    session: g.session,
                    number: g.number,
                    stats: f.stats,
                });
            }
            Err(e) => skipped.push(Skipped {
                gesture: g.id,
                reason: format!("{e:#}"),
            }),
        }
    }
    Ok(())
}

/// Fuses every fusable gesture (of `session`, or of every session) and
/// stores the results; the sessions' summaries (SESSION_METADATA and
/// SESSION_SEGMENT_METADATA) are rebuilt from what is stored. Skipped
/// gestures are in the output; `progress` is told the gestures done out of
/// the total.
pub fn fuse_gestures(
    store: &mut Store,
    session: Option<SessionId>,
    mode: FusionModeArg,
    progress: &mut dyn FnMut(u64, u64),
) -> anyhow::Result<FuseOutput> {
    let sessions = match session {
        Some(id) => vec![store.session(id)?],
        None => store.sessions(None)?,
    };
    let mut models = BTreeMap::new();
    let mut skipped = Vec::new();
    let mut fused = Vec::new();
    let mut work: Vec<Work<'_>> = Vec::new();
    for s in &sessions {
        let gestures = store.gestures(s.id)?;
        match skeleton_of(store, s) {
            Ok(body) => {
                let body = Arc::new(body);
                work.extend(gestures.into_iter().map(|g| (s, body.clone(), g)));
            }
            Err(e) => skipped.extend(gestures.into_iter().map(|g| Skipped {
                gesture: g.id,
                reason: format!("{e:#}"),
            })),
        }
    }
    let total = work.len() as u64;
    let mut done = 0;
    // Rounds overlap: while one round's gestures are fused on the cores, the
    // database writes the round before and, on a second connection, reads the
    // round after.
    let load_round = |store: &Store,
                      round: Option<&[Work<'_>]>,
                      models: &mut BTreeMap<u8, Arc<NodeCalibration>>,
                      skipped: &mut Vec<Skipped>| {
        let mut loaded = Vec::new();
        for (s, body, g) in round.unwrap_or_default() {
            match load(store, g, s, body, models) {
                Ok(l) => loaded.push((g.clone(), l)),
                Err(e) => skipped.push(Skipped {
                    gesture: g.id,
                    reason: format!("{e:#}"),
                }),
            }
        }
        loaded
    };
    // the physics writers check their parents: no per-row checks in between
    store.bulk(|store| -> anyhow::Result<()> {
        let mut reader = store.reader()?;
        let mut load_skipped = Vec::new();
        let mut rounds = work.chunks(ROUND);
        let mut loaded = load_round(store, rounds.next(), &mut models, &mut load_skipped);
        let mut results: Vec<(Gesture, anyhow::Result<Fused>)> = Vec::new();
        let mut round_len = ROUND.min(work.len());
        while round_len > 0 {
            let next = rounds.next();
            let (fused_now, io) = rayon::join(
                || {
                    std::mem::take(&mut loaded)
                        .into_par_iter()
                        .map(|(gesture, l)| {
                            let r = prepare(l).and_then(|p| fuse_one(&p, mode));
                            (gesture, r)
                        })
                        .collect::<Vec<_>>()
                },
                || -> anyhow::Result<_> {
                    let ready = std::mem::take(&mut results);
                    let (models, load_skipped) = (&mut models, &mut load_skipped);
                    let (wrote, next) = crate::rounds::write_and_read(
                        store,
                        reader.as_mut(),
                        |store| write_results(store, ready, &mut fused, &mut skipped),
                        |reader| load_round(reader, next, models, load_skipped),
                    );
                    wrote?;
                    Ok(next)
                },
            );
            loaded = io?;
            results = fused_now;
            done += round_len as u64;
            round_len = next.map_or(0, <[_]>::len);
            progress(done, total);
        }
        write_results(store, results, &mut fused, &mut skipped)?;
        skipped.append(&mut load_skipped);
        Ok(())
    })?;
    summarise_sessions(store, &sessions)?;
    skipped.sort_by_key(|s| s.gesture.0);
    Ok(FuseOutput { fused, skipped })
}

/// Rebuilds each session's summaries (SESSION_METADATA and
/// SESSION_SEGMENT_METADATA) from its stored per-gesture statistics.
pub(crate) fn summarise_sessions(
    store: &mut Store,
    sessions: &[inkine_store::Session],
) -> anyhow::Result<()> {
    for s in sessions {
        let stats = store.pitch_stats(s.id)?;
        if !stats.is_empty() {
            store.replace_session_summary(s.id, &summarise(&stats))?;
            let segments = segment_summary(store, s)?;
            store.replace_session_segment_summary(s.id, &segments)?;
        }
    }
    Ok(())
}

/// [`fuse_gestures`] with a progress bar on a terminal; skipped gestures
/// are reported on stderr, one line each.
pub fn fuse_all(
    store: &mut Store,
    session: Option<SessionId>,
    mode: FusionModeArg,
) -> anyhow::Result<FuseOutput> {
    let bar = progress(0, "fusing");
    let out = fuse_gestures(store, session, mode, &mut |done, total| {
        bar.set_length(total);
        bar.set_position(done);
    })?;
    bar.finish_and_clear();
    for s in &out.skipped {
        eprintln!("inkine: gesture {} skipped: {}", s.gesture, s.reason);
    }
    Ok(out)
}

/// The per-gesture joint-load table.
pub fn print_table(rows: &[(SessionId, u32, GestureId, &PitchStats)]) {
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|(session, number, gesture, s)| {
            vec![
                session.to_string(),
                number.to_string(),
                gesture.to_string(),
                s.mode.clone(),
                format!("{:.1}", s.max_external_rotation_rad.value.to_degrees()),
                format!("{:.0}", s.peak_ir_velocity_rad_s.value.to_degrees()),
                format!("{:.1}", s.peak_elbow_varus_n_m.value),
                format!("{:.1}", s.peak_shoulder_ir_n_m.value),
                format!("{:.0}", s.peak_distraction_n.value),
                format!("{:.3}", s.release_base_s),
            ]
        })
        .collect();
    table(
        &[
            "session",
            "pitch",
            "gesture",
            "mode",
            "max_ER_deg",
            "peak_IR_vel_deg_s",
            "elbow_varus_N_m",
            "shoulder_IR_N_m",
            "distraction_N",
            "release_s",
        ],
        &body,
    );
}

/// `inkine fuse`
pub fn run(db: &std::path::Path, a: &FuseArgs) -> anyhow::Result<()> {
    let mut store = open(db)?;
    let out = fuse_all(&mut store, a.session.map(SessionId), a.mode)?;
    if out.fused.is_empty() {
        anyhow::bail!(
            "nothing could be fused ({} gestures skipped)",
            out.skipped.len()
        );
    }
    if a.json {
        return json(&out);
    }
    println!(
        "{} gestures fused ({}), {} skipped",
        out.fused.len(),
        a.mode.as_str(),
        out.skipped.len()
    );
    let rows: Vec<_> = out
        .fused
        .iter()
        .map(|f| (f.session, f.number, f.gesture, &f.stats))
        .collect();
    print_table(&rows);
    Ok(())
}
