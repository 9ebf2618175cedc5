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

/// One filter step; the accelerometer window is refused unless the sample is
/// quasi-static.
fn step(
    f: &mut OrientationFilter,
    gyro_rad_s: &Vector3<f64>,
    acc_m_s2: Option<&Vector3<f64>>,
    heading: Option<&HeadingInput>,
    dt_s: f64,
    still: bool,
) {
    f.update_gyro(gyro_rad_s, dt_s);
    if !still {
        f.refuse_gravity_window();
    }
    if let Some(a) = acc_m_s2 {
        f.update_acc(a);
    }
    if let Some(h) = heading {
        f.update_heading(h);
    }
}

/// Running sums of a vector signal and its square, per axis.
struct Prefix {
    n: Vec<u32>,
    sum: Vec<Vector3<f64>>,
    sum_sq: Vec<Vector3<f64>>,
}

impl Prefix {
    fn new<'a>(values: impl Iterator<Item = Option<&'a Vector3<f64>>>) -> Self {
        let mut p = Self {
            n: vec![0],
            sum: vec![Vector3::zeros()],
            sum_sq: vec![Vector3::zeros()],
        };
        for v in values {
            let k = p.n.len() - 1;
            let (n, sum, sum_sq) = match v.filter(|v| v.iter().all(|x| x.is_finite())) {
                Some(v) => (p.n[k] + 1, p.sum[k] + v, p.sum_sq[k] + v.component_mul(v)),
                None => (p.n[k], p.sum[k], p.sum_sq[k]),
            };
            p.n.push(n);
            p.sum.push(sum);
            p.sum_sq.push(sum_sq);
        }
        p
    }

    /// Count, mean and largest per-axis standard deviation over `lo..hi`.
    fn stats(&self, lo: usize, hi: usize) -> (u32, Vector3<f64>, f64) {
        let n = self.n[hi] - self.n[lo];
        let nf = f64::from(n.max(1));
        let mean = (self.sum[hi] - self.sum[lo]) / nf;
        let var = (self.sum_sq[hi] - self.sum_sq[lo]) / nf - mean.component_mul(&mean);
        (n, mean, var.max().max(0.0).sqrt())
    }
}

/// Whether each sample is quasi-static over the window of
/// [`Settings::smoother_static_window_s`] centred on it (every sample, when that is
/// zero): the two-sided form of the rest test, which only an offline pass can use.
fn quasi_static(settings: &Settings, samples: &[Sample]) -> Vec<bool> {
    let n = samples.len();
    if settings.smoother_static_window_s <= 0.0 || n == 0 {
        return vec![true; n];
    }
    let mean_dt = samples
        .iter()
        .map(|s| s.dt_s)
        .filter(|d| *d > 0.0)
        .sum::<f64>()
        / n as f64;
    let half = if mean_dt > 0.0 && mean_dt.is_finite() {
        ((settings.smoother_static_window_s / (2.0 * mean_dt)).round() as usize).max(1)
    } else {
        1
    };
    let gyro = Prefix::new(samples.iter().map(|s| Some(&s.gyro_rad_s)));
    let acc = Prefix::new(samples.iter().map(|s| s.acc_m_s2.as_ref()));
    (0..n)
        .map(|k| {
            let (lo, hi) = (k.saturating_sub(half), (k + half + 1).min(n));
            let (_, g_mean, g_std) = gyro.stats(lo, hi);
            let (a_n, _, a_std) = acc.stats(lo, hi);
            g_mean.norm() < settings.rest_max_rate_rad_s
                && g_std < settings.rest_gyro_std_rad_s
                && (a_n < 2 || a_std < settings.rest_acc_std_m_s2)
        })
        .collect()
}

/// Smoothed node-to-world orientation at every sample (empty input → empty output).
pub fn smooth(settings: &Settings, samples: &[Sample]) -> Vec<Orientation> {
    let n = samples.len();
    if n == 0 {
        return Vec::new();
    }
    let still = quasi_static(settings, samples);
    let mut fwd = OrientationFilter::new(*settings);
    let mut forward = Vec::with_capacity(n);
    for (s, &still) in samples.iter().zip(&still) {
        step(
            &mut fwd,
            &s.gyro_rad_s,
            s.acc_m_s2.as_ref(),
            s.heading.as_ref(),
            s.dt_s,
            still,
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
        step(
            &mut bwd,
            &-w,
            s.acc_m_s2.as_ref(),
            heading_at(k),
            next.dt_s,
            still[k],
        );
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

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(gyro: Vector3<f64>, acc: Vector3<f64>) -> Sample {
        Sample {
            gyro_rad_s: gyro,
            acc_m_s2: Some(acc),
            heading: None,
            dt_s: 0.001,
        }
    }

    #[test]
    fn quasi_static_is_two_sided_and_sees_horizontal_acceleration() {
        let up = Vector3::new(0.0, 9.80665, 0.0);
        // 1 s rest, 0.2 s of horizontal push (|f| within 0.5 % of g, no rotation),
        // 1 s rest, 0.2 s of slow turning, 1 s rest.
        let mut s = vec![sample(Vector3::zeros(), up); 3400];
        for (k, x) in s.iter_mut().enumerate().skip(1000).take(200) {
            let u = (k - 1000) as f64 / 200.0;
            x.acc_m_s2 = Some(up + Vector3::new(0.0, 0.0, 1.0 * (u * core::f64::consts::PI).sin()));
        }
        for x in s.iter_mut().skip(2200).take(200) {
            x.gyro_rad_s = Vector3::new(0.0, 0.3, 0.0);
        }
        let still = quasi_static(&Settings::default(), &s);
        let half = 150;
        assert!(still[..1000 - half].iter().all(|v| *v));
        assert!(!still[1020] && !still[1100] && !still[2300]);
        assert!(still[1200 + half + 1..2200 - half].iter().all(|v| *v));
        assert!(still[2400 + half + 1..].iter().all(|v| *v));
        // Zero window: every sample passes (the online gates alone).
        let off = Settings {
            smoother_static_window_s: 0.0,
            ..Settings::default()
        };
        assert!(quasi_static(&off, &s).iter().all(|v| *v));
    }
}
