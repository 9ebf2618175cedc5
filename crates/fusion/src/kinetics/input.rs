//! The fusion's input: one calibrated, oriented 1 kHz stream per segment's node, in SI
//! units and node axes, and the per-sample quantities derived from it (angular
//! acceleration from consecutive gyro samples, the acceleration moved from the sensor to
//! the segment's centre of mass).

use inkine_frames::Orientation;
use nalgebra::Vector3;

use crate::skeleton::{NodePlacement, SegmentModel, Skeleton};

/// One node's stream: specific force and angular rate in node axes and the node's
/// orientation (node to world, from the orientation filter), one entry per sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeStream {
    /// Specific force (a − g), node frame, m/s².
    pub specific_force_node_m_s2: Vec<Vector3<f64>>,
    /// Angular rate, node frame, rad/s.
    pub omega_node_rad_s: Vec<Vector3<f64>>,
    /// Node-to-world orientation.
    pub orientation: Vec<Orientation>,
}

/// A framed gesture: one [`NodeStream`] per skeleton segment, in chain order.
#[derive(Debug, Clone, PartialEq)]
pub struct GestureInput {
    /// Sample period, s (0.001 for the 1 kHz streams).
    pub sample_period_s: f64,
    /// Streams, `nodes[i]` on `skeleton.segments[i]`.
    pub nodes: Vec<NodeStream>,
    /// Samples at which the orientation filter made an absolute (compass) update: the
    /// free ragdoll re-poses its segments to the filter there (thesis Fig. 4.8).
    pub correction_samples: Vec<usize>,
    /// The sample at which a held mass (the ball) leaves the hand, if one is modelled.
    pub release_sample: Option<usize>,
}

/// Why an input cannot be fused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    /// There must be one node stream per skeleton segment.
    #[error("{streams} node streams for {segments} segments")]
    SegmentCount {
        /// Streams given.
        streams: usize,
        /// Segments in the skeleton.
        segments: usize,
    },
    /// Streams must have equal length, at least 3 samples.
    #[error("stream of segment {segment} has {len} samples, expected {expected} (at least 3)")]
    Length {
        /// Segment index.
        segment: usize,
        /// Its length.
        len: usize,
        /// The length of the first stream.
        expected: usize,
    },
    /// A sample holds NaN or infinity.
    #[error("segment {segment}, sample {sample}: non-finite value")]
    NotFinite {
        /// Segment index.
        segment: usize,
        /// Sample index.
        sample: usize,
    },
    /// The sample period must be positive and finite.
    #[error("sample period {0} s is not positive")]
    SamplePeriod(f64),
    /// The skeleton itself is unusable.
    #[error(transparent)]
    Skeleton(#[from] crate::skeleton::SkeletonError),
}

impl GestureInput {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.nodes.first().map_or(0, |n| n.omega_node_rad_s.len())
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks the input against a skeleton.
    ///
    /// # Errors
    /// See [`InputError`].
    pub fn validate(&self, skeleton: &Skeleton) -> Result<(), InputError> {
        skeleton.validate()?;
        if !(self.sample_period_s.is_finite() && self.sample_period_s > 0.0) {
            return Err(InputError::SamplePeriod(self.sample_period_s));
        }
        if self.nodes.len() != skeleton.len() {
            return Err(InputError::SegmentCount {
                streams: self.nodes.len(),
                segments: skeleton.len(),
            });
        }
        let expected = self.len();
        for (segment, n) in self.nodes.iter().enumerate() {
            for len in [
                n.specific_force_node_m_s2.len(),
                n.omega_node_rad_s.len(),
                n.orientation.len(),
            ] {
                if len != expected || len < 3 {
                    return Err(InputError::Length {
                        segment,
                        len,
                        expected,
                    });
                }
            }
            for sample in 0..expected {
                let finite = n.specific_force_node_m_s2[sample]
                    .iter()
                    .all(|v| v.is_finite())
                    && n.omega_node_rad_s[sample].iter().all(|v| v.is_finite())
                    && n.orientation[sample].coords.iter().all(|v| v.is_finite());
                if !finite {
                    return Err(InputError::NotFinite { segment, sample });
                }
            }
        }
        Ok(())
    }
}

/// The angular acceleration in node axes from consecutive gyro samples: the central
/// difference (ω_{k+1} − ω_{k−1}) / 2Δt, one-sided at the ends. Never from post-solver
/// velocities: those carry the solver's correction (ragdoll-method note, item 2).
pub fn omega_dot_node(omega: &[Vector3<f64>], dt_s: f64) -> Vec<Vector3<f64>> {
    let n = omega.len();
    (0..n)
        .map(|k| {
            if n < 2 {
                Vector3::zeros()
            } else if k == 0 {
                (omega[1] - omega[0]) / dt_s
            } else if k == n - 1 {
                (omega[n - 1] - omega[n - 2]) / dt_s
            } else {
                (omega[k + 1] - omega[k - 1]) / (2.0 * dt_s)
            }
        })
        .collect()
}

/// A zero-phase (forward–backward) second-order Butterworth low-pass of a vector
/// series, for the gyro before it is differentiated: the 10-bit high-range gyro's steps
/// dominate the noise of α. Cut-off at or above Nyquist returns the input.
pub fn zero_phase_lowpass(x: &[Vector3<f64>], dt_s: f64, cutoff_hz: f64) -> Vec<Vector3<f64>> {
    let nyquist = 0.5 / dt_s;
    if !(cutoff_hz > 0.0 && cutoff_hz < nyquist) || x.len() < 3 {
        return x.to_vec();
    }
    // Bilinear-transform Butterworth biquad.
    let k = (core::f64::consts::PI * cutoff_hz * dt_s).tan();
    let q = core::f64::consts::FRAC_1_SQRT_2;
    let norm = 1.0 / (1.0 + k / q + k * k);
    let b0 = k * k * norm;
    let (b1, b2) = (2.0 * b0, b0);
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - k / q + k * k) * norm;
    let pass = |input: &[Vector3<f64>]| -> Vec<Vector3<f64>> {
        // Start in the steady state of the first sample so that the edges do not ring.
        let (mut x1, mut x2, mut y1, mut y2) = (input[0], input[0], input[0], input[0]);
        input
            .iter()
            .map(|&x0| {
                let y0 = x0 * b0 + x1 * b1 + x2 * b2 - y1 * a1 - y2 * a2;
                (x2, x1, y2, y1) = (x1, x0, y1, y0);
                y0
            })
            .collect()
    };
    let mut forward = pass(x);
    forward.reverse();
    let mut both = pass(&forward);
    both.reverse();
    both
}

/// One segment's motion at one instant, world frame, as the kinetics need it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentMotion {
    /// Segment-to-world orientation.
    pub orientation: Orientation,
    /// Acceleration of the centre of mass, m/s².
    pub a_com_world_m_s2: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub omega_world_rad_s: Vector3<f64>,
    /// Angular acceleration, rad/s².
    pub alpha_world_rad_s2: Vector3<f64>,
}

/// Moves a node's measurement to its segment's centre of mass, for a segment at
/// `segment_orientation`: a_com = R·f + g − α × r − ω × (ω × r), r = sensor − CoM (the
/// lever-arm terms the thesis' method loses, ragdoll-method note item 1).
pub fn transfer_to_com(
    segment: &SegmentModel,
    node: &NodePlacement,
    segment_orientation: &Orientation,
    specific_force_node_m_s2: &Vector3<f64>,
    omega_node_rad_s: &Vector3<f64>,
    omega_dot_node_rad_s2: &Vector3<f64>,
    gravity_world_m_s2: &Vector3<f64>,
) -> SegmentMotion {
    let node_to_world = segment_orientation * node.segment_to_node.inverse();
    let omega = node_to_world * omega_node_rad_s;
    // d/dt(R ω_b) = R (ω̇_b + ω_b × ω_b) = R ω̇_b.
    let alpha = node_to_world * omega_dot_node_rad_s2;
    let r = segment_orientation * (node.position_m - segment.com_m);
    let a_sensor = node_to_world * specific_force_node_m_s2 + gravity_world_m_s2;
    let a_com = a_sensor - alpha.cross(&r) - omega.cross(&omega.cross(&r));
    SegmentMotion {
        orientation: *segment_orientation,
        a_com_world_m_s2: a_com,
        omega_world_rad_s: omega,
        alpha_world_rad_s2: alpha,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_difference_is_exact_for_a_parabola() {
        let dt = 1e-3;
        let w: Vec<_> = (0..10)
            .map(|k| Vector3::new((k as f64 * dt).powi(2), 0.0, 1.0))
            .collect();
        let d = omega_dot_node(&w, dt);
        for (k, v) in d.iter().enumerate().take(9).skip(1) {
            assert!((v.x - 2.0 * k as f64 * dt).abs() < 1e-9);
            assert!(v.z.abs() < 1e-12);
        }
    }

    #[test]
    fn lowpass_keeps_a_constant_and_damps_nyquist() {
        let dt = 1e-3;
        let c: Vec<_> = (0..200).map(|_| Vector3::new(3.0, -1.0, 2.0)).collect();
        let f = zero_phase_lowpass(&c, dt, 200.0);
        assert!(
            f.iter()
                .all(|v| (v - Vector3::new(3.0, -1.0, 2.0)).norm() < 1e-9)
        );
        let alt: Vec<_> = (0..200)
            .map(|k| Vector3::new(if k % 2 == 0 { 1.0 } else { -1.0 }, 0.0, 0.0))
            .collect();
        let f = zero_phase_lowpass(&alt, dt, 200.0);
        assert!(f[100].x.abs() < 0.05);
    }
}
