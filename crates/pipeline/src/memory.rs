//! The whole pipeline as one library call: a session's decoded cards to the
//! joint loads of every gesture in it, without the database. For people who
//! benchmark or extend the fusion core; the CLI runs the same stages through
//! the store.
//!
//! Order of the stages: every node calibrated and put on the base station's
//! clock ([`aligned_streams`]); one 1 kHz grid of base-station time where all
//! nodes have samples; gestures framed on that grid (all nodes at rest before
//! and after); per gesture, each node's orientation smoothed over the gesture
//! and a rest margin on the node's own samples, then resampled onto the grid;
//! the direct Newton–Euler path, twice for a held ball: once to find the
//! release at the peak speed of the ball's grip point, once with the ball leaving the hand there.

use inkine_calib::{CalibrationSet, StreamSettings};
use inkine_fusion::framing::{FramingError, FramingSettings, Gesture, NodeSignals, find_gestures};
use inkine_fusion::kinetics::direct::{KineticsSettings, fuse_direct};
use inkine_fusion::kinetics::held::release_at_peak_ball_speed;
use inkine_fusion::kinetics::{FusionOutput, GestureInput, InputError};
use inkine_fusion::orientation::{Settings as OrientationSettings, smooth_stream};
use inkine_fusion::skeleton::{Handedness, SegmentKind, Skeleton};

use crate::cards::{AlignedStream, DecodedSession, SessionError, aligned_streams};

/// The fusion grid's step, ms (1 kHz).
const GRID_STEP_MS: f64 = 1.0;

/// How the pipeline runs each stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipelineSettings {
    /// Calibration's stream assembly (range merge, upsampling).
    pub stream: StreamSettings,
    /// The orientation smoother.
    pub orientation: OrientationSettings,
    /// Gesture framing on the common grid.
    pub framing: FramingSettings,
    /// The direct Newton–Euler path.
    pub kinetics: KineticsSettings,
    /// Rest kept before and after each framed gesture for the smoother, s: its
    /// forward pass settles on gravity and heading there. Default 1 s.
    pub smoothing_margin_s: f64,
}

impl Default for PipelineSettings {
    fn default() -> Self {
        Self {
            stream: StreamSettings::default(),
            orientation: OrientationSettings::default(),
            framing: FramingSettings::default(),
            kinetics: KineticsSettings::default(),
            smoothing_margin_s: 1.0,
        }
    }
}

/// Why a session could not be fused.
#[derive(Debug, thiserror::Error)]
pub enum MemoryError {
    /// Decoding, calibration or clock alignment failed.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// `node_of_segment` must name one node per skeleton segment.
    #[error("{nodes} nodes given for {segments} skeleton segments")]
    NodeCount {
        /// Nodes given.
        nodes: usize,
        /// Segments in the skeleton.
        segments: usize,
    },
    /// A segment's node is not in the session's cards.
    #[error("node {node} (on the {segment}) is not on any card")]
    MissingNode {
        /// The node.
        node: u8,
        /// The segment it should be on.
        segment: &'static str,
    },
    /// The nodes' recordings do not overlap in base-station time.
    #[error("the nodes' recordings do not overlap in base-station time")]
    NoOverlap,
    /// Framing could not run.
    #[error("framing: {0}")]
    Framing(#[from] FramingError),
    /// The fusion input was rejected.
    #[error("gesture at {start_base_ms:.0} ms: {source}")]
    Input {
        /// The gesture's start, base-station ms.
        start_base_ms: f64,
        /// Why.
        source: InputError,
    },
}

/// One fused gesture.
#[derive(Debug, Clone)]
pub struct FusedGesture {
    /// The framing on the session grid (indices into the grid that starts at
    /// [`SessionFusion::grid_start_base_ms`]).
    pub framing: Gesture,
    /// Base-station time of every fused sample, ms (the grid from the
    /// gesture's start to its end).
    pub base_ms: Vec<f64>,
    /// The sample at which the ball leaves the hand, if the skeleton holds one.
    pub release_sample: Option<usize>,
    /// Joint loads, segment motion and angles at 1 kHz.
    pub output: FusionOutput,
}

/// A fused session.
#[derive(Debug, Clone)]
pub struct SessionFusion {
    /// Base-station time of the grid's first sample, ms.
    pub grid_start_base_ms: f64,
    /// Samples on the grid.
    pub grid_len: usize,
    /// The gestures, in time order.
    pub gestures: Vec<FusedGesture>,
}

/// Who wore the nodes, and where.
#[derive(Debug, Clone, Copy)]
pub struct Athlete<'a> {
    /// The skeleton, sized for the athlete, with the session's node placement.
    pub skeleton: &'a Skeleton,
    /// The throwing (or batting top) hand, for the clinical joint angles.
    pub handedness: Handedness,
    /// `node_of_segment[i]` is the id of the node worn on `skeleton.segments[i]`.
    pub node_of_segment: &'a [u8],
}

/// Fuses every gesture of a decoded session on the direct Newton–Euler path.
///
/// # Errors
/// See [`MemoryError`]. A stretch of motion that framing cannot bound by rest
/// is left out, not an error (as [`find_gestures`] does).
pub fn fuse_session(
    decoded: &DecodedSession,
    calibrations: &CalibrationSet,
    athlete: &Athlete<'_>,
    settings: &PipelineSettings,
) -> Result<SessionFusion, MemoryError> {
    let (skeleton, node_of_segment) = (athlete.skeleton, athlete.node_of_segment);
    if node_of_segment.len() != skeleton.segments.len() {
        return Err(MemoryError::NodeCount {
            nodes: node_of_segment.len(),
            segments: skeleton.segments.len(),
        });
    }
    let all = aligned_streams(decoded, calibrations, &settings.stream)?;
    let streams: Vec<&AlignedStream> = node_of_segment
        .iter()
        .zip(&skeleton.segments)
        .map(|(&node, seg)| {
            all.iter()
                .find(|s| s.node() == node)
                .ok_or(MemoryError::MissingNode {
                    node,
                    segment: seg.kind.name(),
                })
        })
        .collect::<Result<_, _>>()?;
    let (t0, t1) = streams.iter().fold((f64::MIN, f64::MAX), |(a, b), s| {
        (a.max(s.base_ms[0]), b.min(s.base_ms[s.base_ms.len() - 1]))
    });
    if t1 - t0 < 2.0 * GRID_STEP_MS {
        return Err(MemoryError::NoOverlap);
    }
    let t0 = t0.ceil();
    let grid: Vec<f64> = (0..)
        .map(|k| t0 + k as f64 * GRID_STEP_MS)
        .take_while(|&t| t <= t1)
        .collect();

    let gridded: Vec<_> = streams
        .iter()
        .map(|s| {
            inkine_fusion::kinetics::grid::signals_on_grid(&s.base_ms, &s.stream.samples, &grid)
        })
        .collect();
    let signals: Vec<NodeSignals<'_>> = gridded
        .iter()
        .map(|(gyro, acc)| NodeSignals {
            gyro_rad_s: gyro,
            acc_m_s2: acc,
        })
        .collect();
    let framing = FramingSettings {
        sample_rate_hz: 1000.0 / GRID_STEP_MS,
        ..settings.framing
    };
    let margin_ms = settings.smoothing_margin_s * 1000.0;
    let gestures = find_gestures(&signals, &framing)?
        .into_iter()
        .map(|g| fuse_gesture(&streams, &grid, g, margin_ms, athlete, settings))
        .collect::<Result<_, _>>()?;
    Ok(SessionFusion {
        grid_start_base_ms: t0,
        grid_len: grid.len(),
        gestures,
    })
}

/// One framed gesture: orientations smoothed per node, the grid input, the
/// direct path (twice when a ball is held).
fn fuse_gesture(
    streams: &[&AlignedStream],
    grid: &[f64],
    framing: Gesture,
    margin_ms: f64,
    athlete: &Athlete<'_>,
    settings: &PipelineSettings,
) -> Result<FusedGesture, MemoryError> {
    let skeleton = athlete.skeleton;
    let base_ms = grid[framing.start..=framing.end].to_vec();
    let (from_ms, to_ms) = (
        base_ms[0] - margin_ms,
        base_ms[base_ms.len() - 1] + margin_ms,
    );
    let mut input = GestureInput {
        sample_period_s: GRID_STEP_MS * 1e-3,
        nodes: Vec::with_capacity(streams.len()),
        correction_samples: Vec::new(),
        release_sample: None,
    };
    for s in streams {
        let first = s.index_at(from_ms);
        let last = (s.index_at(to_ms) + 2).min(s.base_ms.len());
        let q = smooth_stream(&settings.orientation, &s.stream, first..last);
        let on = inkine_fusion::kinetics::grid::on_grid(
            &s.base_ms,
            &s.stream.samples,
            &q,
            first,
            &base_ms,
        );
        input.nodes.push(on.stream);
    }
    let error = |source| MemoryError::Input {
        start_base_ms: base_ms[0],
        source,
    };
    // the one release finder (the store's path uses it too): the peak hand
    // speed, for a hand that holds the ball
    let holds_ball = skeleton.held.as_ref().is_some_and(|h| {
        skeleton.segments.get(h.segment).map(|s| s.kind) == Some(SegmentKind::Hand)
    });
    if holds_ball {
        input.release_sample =
            release_at_peak_ball_speed(skeleton, &input, &settings.kinetics).map_err(error)?;
    }
    let release_sample = input.release_sample;
    let output = fuse_direct(skeleton, &input, &settings.kinetics).map_err(error)?;
    Ok(FusedGesture {
        framing,
        base_ms,
        release_sample,
        output,
    })
}
