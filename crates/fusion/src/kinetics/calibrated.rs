//! The adapter from calibration's output (`inkine_calib::NodeStream`, one per node) and
//! the orientation filter's per-sample orientations to the fusion's [`GestureInput`].
//!
//! The streams must already share one time grid (nodes aligned on the base station's
//! beacons upstream): sample `start + k` of every stream is instant `k` of the gesture.

use inkine_calib::NodeStream as CalibratedStream;
use inkine_frames::Orientation;

use super::input::{GestureInput, NodeStream};
use crate::skeleton::Skeleton;

/// Why calibrated streams cannot be turned into a gesture input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AdapterError {
    /// One stream (and one orientation series) per skeleton segment is required.
    #[error("{streams} streams and {orientations} orientation series for {segments} segments")]
    Count {
        /// Streams given.
        streams: usize,
        /// Orientation series given.
        orientations: usize,
        /// Segments in the skeleton.
        segments: usize,
    },
    /// The range runs past a stream or its orientations.
    #[error("samples {start}..{end} exceed stream {segment} ({len} samples)")]
    Range {
        /// Segment index.
        segment: usize,
        /// Range start.
        start: usize,
        /// Range end.
        end: usize,
        /// The shorter of the stream and its orientation series.
        len: usize,
    },
}

/// Builds the input of samples `start..end` from one calibrated stream and one
/// orientation series (from the filter, aligned with the stream's samples) per segment,
/// in skeleton order. A sample at which any stream carries a compass or magnetometer
/// reading is a correction instant for the free ragdoll.
///
/// # Errors
/// [`AdapterError`] for a count mismatch or a range outside the streams.
pub fn gesture_input(
    skeleton: &Skeleton,
    streams: &[&CalibratedStream],
    orientations: &[&[Orientation]],
    start: usize,
    end: usize,
    sample_period_s: f64,
) -> Result<GestureInput, AdapterError> {
    if streams.len() != skeleton.len() || orientations.len() != skeleton.len() {
        return Err(AdapterError::Count {
            streams: streams.len(),
            orientations: orientations.len(),
            segments: skeleton.len(),
        });
    }
    let mut nodes = Vec::with_capacity(streams.len());
    let mut corrections = Vec::new();
    for (segment, (stream, q)) in streams.iter().zip(orientations).enumerate() {
        let len = stream.samples.len().min(q.len());
        if start > end || end > len {
            return Err(AdapterError::Range {
                segment,
                start,
                end,
                len,
            });
        }
        let samples = &stream.samples[start..end];
        for (k, s) in samples.iter().enumerate() {
            if s.compass_orientation.is_some() || s.magnetic_field_node_ut.is_some() {
                corrections.push(k);
            }
        }
        nodes.push(NodeStream {
            specific_force_node_m_s2: samples.iter().map(|s| s.specific_force_m_s2).collect(),
            omega_node_rad_s: samples.iter().map(|s| s.angular_rate_rad_s).collect(),
            orientation: q[start..end].to_vec(),
        });
    }
    corrections.sort_unstable();
    corrections.dedup();
    Ok(GestureInput {
        sample_period_s,
        nodes,
        correction_samples: corrections,
        release_sample: None,
    })
}

/// The node-to-segment alignment calibration found (`segment_from_node`), as the
/// skeleton's `segment_to_node` of that node.
pub fn segment_to_node(stream: &CalibratedStream) -> Orientation {
    stream.segment_from_node.inverse()
}

#[cfg(test)]
mod tests {
    use super::*;
    use inkine_calib::{SampleFlags, StreamAccount, StreamSample};
    use nalgebra::Vector3;

    fn stream(n: usize) -> CalibratedStream {
        CalibratedStream {
            node: 1,
            hardware_revision: 1,
            segment_from_node: Orientation::from_axis_angle(&Vector3::y_axis(), 0.5),
            samples: (0..n)
                .map(|k| StreamSample {
                    time_ms: k as u64,
                    specific_force_m_s2: Vector3::new(0.0, 9.8, k as f64),
                    angular_rate_rad_s: Vector3::new(k as f64, 0.0, 0.0),
                    compass_orientation: (k % 150 == 3).then(Orientation::identity),
                    magnetic_field_node_ut: None,
                    flags: SampleFlags::default(),
                })
                .collect(),
            account: StreamAccount::default(),
        }
    }

    #[test]
    fn streams_become_a_gesture_input() {
        let skeleton =
            Skeleton::pitcher(&Default::default(), Default::default(), &Default::default())
                .unwrap();
        let s = stream(400);
        let q = vec![Orientation::identity(); 400];
        let streams = vec![&s; skeleton.len()];
        let qs = vec![q.as_slice(); skeleton.len()];
        let input = gesture_input(&skeleton, &streams, &qs, 100, 300, 1e-3).unwrap();
        assert_eq!(input.len(), 200);
        assert_eq!(input.nodes[2].omega_node_rad_s[0].x, 100.0);
        assert_eq!(input.correction_samples, vec![53]);
        input.validate(&skeleton).unwrap();
        assert!((segment_to_node(&s) * s.segment_from_node).angle() < 1e-15);
        assert!(matches!(
            gesture_input(&skeleton, &streams, &qs, 300, 500, 1e-3),
            Err(AdapterError::Range { .. })
        ));
    }
}
