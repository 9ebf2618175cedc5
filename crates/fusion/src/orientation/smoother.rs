//! Offline forward-backward smoothing over a recorded gesture.
//!
//! Processing is not real time, so every instant can use the data after it too. Two
//! [`OrientationFilter`]s run over the samples, one forward and one backward in time
//! (the backward one integrates the negated gyro), each anchored by the gravity and
//! heading references at its own starting rest; at every sample the two estimates are
//! fused by their covariances (the two-filter smoother of Fraser and Potter):
//! `q = exp(W·δ) ⊗ q_f`, `δ = log(q_b ⊗ q_f⁻¹)`, `W = P_f (P_f + P_b)⁻¹`. The error of
//! the forward filter grows through the gesture and the backward one's shrinks, so the
//! fused error stays near its value at the ends. Give it the rest before and after the
//! gesture, or the filters have nothing to anchor on.

use inkine_frames::{Orientation, closest_sign, from_rotation_vector, to_rotation_vector};
use nalgebra::{Matrix3, Vector3};

use super::{HeadingInput, HeadingSource, OrientationFilter, Settings};

/// One sample of a recording: the gyro over the interval ending at this sample, and
/// what else arrived at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Angular rate, rad/s, node axes.
    pub gyro_rad_s: Vector3<f64>,
    /// Specific force, m/s², node axes, if an accelerometer sample arrived.
    pub acc_m_s2: Option<Vector3<f64>>,
    /// A heading sample, if one arrived.
    pub heading: Option<HeadingInput>,
    /// Time since the previous sample, s.
    pub dt_s: f64,
}

/// Smoothed node-to-world orientation at every sample (empty input → empty output).
pub fn smooth(settings: &Settings, samples: &[Sample]) -> Vec<Orientation> {
    let n = samples.len();
    if n == 0 {
        return Vec::new();
    }
    let mut fwd = OrientationFilter::new(*settings);
    let mut forward = Vec::with_capacity(n);
    for s in samples {
        fwd.update(
            &s.gyro_rad_s,
            s.acc_m_s2.as_ref(),
            s.heading.as_ref(),
            s.dt_s,
        );
        forward.push((fwd.orientation(), fwd.attitude_covariance()));
    }
    // Backward: without a heading reference the backward pass would pick its own,
    // unrelated heading, so it starts from the forward pass' end instead.
    let mut bwd = if settings.heading_source == HeadingSource::None {
        let (q_end, p_end) = forward[n - 1];
        let mut f = OrientationFilter::with_orientation(*settings, q_end, p_end.trace().sqrt());
        f.set_bias(-fwd.bias_rad_s(), settings.gyro_bias_prior_rad_s);
        f
    } else {
        OrientationFilter::new(*settings)
    };
    let mut backward = vec![(Orientation::identity(), Matrix3::zeros(), false); n];
    let last = &samples[n - 1];
    if let Some(a) = last.acc_m_s2.as_ref() {
        bwd.update_acc(a);
    }
    if let Some(h) = last.heading.as_ref() {
        bwd.update_heading(h);
    }
    backward[n - 1] = (
        bwd.orientation(),
        bwd.attitude_covariance(),
        !bwd.flags().initialising,
    );
    for k in (0..n - 1).rev() {
        let next = &samples[k + 1];
        let s = &samples[k];
        bwd.update(
            &-next.gyro_rad_s,
            s.acc_m_s2.as_ref(),
            s.heading.as_ref(),
            next.dt_s,
        );
        backward[k] = (
            bwd.orientation(),
            bwd.attitude_covariance(),
            !bwd.flags().initialising,
        );
    }
    forward
        .iter()
        .zip(&backward)
        .map(|((qf, pf), (qb, pb, b_ready))| {
            if !b_ready {
                return *qf;
            }
            let Some(inv) = (pf + pb).try_inverse() else {
                return *qf;
            };
            let delta: Vector3<f64> = to_rotation_vector(&(closest_sign(qb, qf) * qf.inverse()));
            from_rotation_vector(&(pf * inv * delta)) * qf
        })
        .collect()
}
