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
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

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

/// χ² (3 degrees of freedom) above which the two passes are called inconsistent.
const CONSISTENCY_CHI2: f64 = 16.3;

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
    // Backward: the forward pass' bias, negated (the backward pass integrates the
    // negated gyro), is its prior, and it learns the bias from rest only: inside a
    // gesture the corrections are too few to teach it anything but noise. Without a
    // heading reference the backward pass would pick its own, unrelated heading, so it
    // also starts from the forward pass' end orientation.
    let bwd_settings = Settings {
        motion_bias_estimation: false,
        ..*settings
    };
    let mut bwd = if settings.heading_source == HeadingSource::None {
        let (q_end, p_end) = forward[n - 1];
        OrientationFilter::with_orientation(bwd_settings, q_end, p_end.trace().sqrt())
    } else {
        OrientationFilter::new(bwd_settings)
    };
    bwd.set_bias(-fwd.bias_rad_s(), settings.gyro_bias_prior_rad_s * 0.2);
    // A heading sample is a reading up to `heading_latency_s` old: whether it is sharp
    // depends on the rotation before it in time, which the backward pass has not seen
    // yet when it meets the sample. Judge every heading sample in forward time here.
    let sharp: Vec<bool> = {
        let mut max_rate = 0.0f64;
        samples
            .iter()
            .map(|s| {
                max_rate = max_rate.max(s.gyro_rad_s.norm());
                let ok = max_rate * settings.heading_latency_s <= settings.max_heading_blur_rad;
                if s.heading.is_some() {
                    max_rate = s.gyro_rad_s.norm();
                }
                ok
            })
            .collect()
    };
    let heading_at = |k: usize| samples[k].heading.as_ref().filter(|_| sharp[k]);
    let mut backward = vec![(Orientation::identity(), Matrix3::zeros(), false); n];
    let last = &samples[n - 1];
    if let Some(a) = last.acc_m_s2.as_ref() {
        bwd.update_acc(a);
    }
    if let Some(h) = heading_at(n - 1) {
        bwd.update_heading(h);
    }
    backward[n - 1] = (
        bwd.orientation(),
        bwd.attitude_covariance(),
        !bwd.flags().initialising,
    );
    // Backward over the interval (k, k+1]: the rectangle rule uses the rate at its
    // (forward) end, ω_{k+1}; the trapezoid uses both ends, so it is fed ω_k with
    // ω_{k+1} as the previous sample.
    let trapezoid = settings.trapezoidal_gyro;
    if trapezoid {
        bwd.prime_gyro(&-samples[n - 1].gyro_rad_s);
    }
    for k in (0..n - 1).rev() {
        let next = &samples[k + 1];
        let s = &samples[k];
        let w = if trapezoid {
            s.gyro_rad_s
        } else {
            next.gyro_rad_s
        };
        bwd.update(&-w, s.acc_m_s2.as_ref(), heading_at(k), next.dt_s);
        backward[k] = (
            bwd.orientation(),
            bwd.attitude_covariance(),
            !bwd.flags().initialising,
        );
    }
    let tilt_only = settings.heading_source == HeadingSource::None;
    forward
        .iter()
        .zip(&backward)
        .map(|((qf, pf), (qb, pb, b_ready))| {
            if !b_ready {
                return *qf;
            }
            let mut qb = closest_sign(qb, qf);
            let (mut pf, mut pb) = (*pf, *pb);
            if tilt_only {
                // Without a heading reference the two passes' headings are unrelated:
                // remove the heading difference (the twist about world up) and fuse
                // the tilt alone.
                let d = qb * qf.inverse();
                let twist = 2.0 * d.j.atan2(d.w);
                qb = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -twist) * qb;
                for p in [&mut pf, &mut pb] {
                    for j in 0..3 {
                        p[(1, j)] = 0.0;
                        p[(j, 1)] = 0.0;
                    }
                    p[(1, 1)] = 1.0;
                }
            }
            let Some(inv) = (pf + pb).try_inverse() else {
                return *qf;
            };
            let delta: Vector3<f64> = to_rotation_vector(&(qb * qf.inverse()));
            // Consistency gate: passes that disagree by more than their covariances
            // allow (χ² with 3 degrees of freedom, p < 0.001) are not fused; the forward
            // (causal) estimate stands.
            if delta.dot(&(inv * delta)) > CONSISTENCY_CHI2 {
                return *qf;
            }
            let mut step = pf * inv * delta;
            if tilt_only {
                step.y = 0.0;
            }
            from_rotation_vector(&step) * qf
        })
        .collect()
}
