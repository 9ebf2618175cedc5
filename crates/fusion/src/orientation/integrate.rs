//! Gyroscope integration: the exact quaternion increment of a constant rate over one
//! step, and a gyro-only integrator (the baseline every figure is compared with).
//!
//! The thesis integrates with `q_k = (I + Ω(ω)·Δt/2)·q_{k−1}` and renormalises, which is
//! first order; the increment here is the exact exponential `exp(ω·Δt/2)` (evaluated by
//! its series for the small angles of a 1 kHz step, so it costs no trigonometry), which
//! is exact for a constant rate over the step.

use inkine_frames::Orientation;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The body-frame rotation over `dt_s` at constant `omega_body_rad_s`:
/// `exp(ω·Δt/2)` as a unit quaternion, to be applied on the right (`q ⊗ Δq`).
#[inline]
pub fn rotation_increment(omega_body_rad_s: &Vector3<f64>, dt_s: f64) -> UnitQuaternion<f64> {
    let half = omega_body_rad_s * (0.5 * dt_s);
    let t2 = half.norm_squared();
    let (c, s_over_t) = if t2 < 0.01 {
        // cos t and sin t / t to t⁸ / t⁸·t: relative error below 3e-15 for t < 0.1.
        let c = 1.0 - t2 / 2.0 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0)));
        let s = 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0)));
        (c, s)
    } else {
        let t = t2.sqrt();
        (t.cos(), t.sin() / t)
    };
    UnitQuaternion::new_unchecked(Quaternion::from_parts(c, half * s_over_t))
}

/// Integrates the gyroscope alone from an initial orientation: no bias estimate, no
/// correction. Drift is the point: it is the figure the filter must beat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroIntegrator {
    q: Orientation,
}

impl GyroIntegrator {
    /// Starts at `initial` (node-to-world).
    pub fn new(initial: Orientation) -> Self {
        Self { q: initial }
    }

    /// Advances by one gyro sample; non-finite input or a non-positive step is ignored.
    pub fn update(&mut self, gyro_body_rad_s: &Vector3<f64>, dt_s: f64) {
        if !(dt_s > 0.0 && dt_s.is_finite() && gyro_body_rad_s.iter().all(|v| v.is_finite())) {
            return;
        }
        self.q *= rotation_increment(gyro_body_rad_s, dt_s);
        // Renormalise: the increment is unit to rounding, the product drifts slowly.
        self.q.renormalize_fast();
    }

    /// The current orientation.
    pub fn orientation(&self) -> Orientation {
        self.q
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use inkine_frames::angle_between;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn increment_matches_the_exponential(
            w in prop::array::uniform3(-150.0f64..150.0), dt in 1e-4f64..0.01
        ) {
            let w = Vector3::from(w);
            let ours = rotation_increment(&w, dt);
            let exact = UnitQuaternion::from_scaled_axis(w * dt);
            prop_assert!((ours.quaternion() - exact.quaternion()).norm() < 1e-14);
        }
    }

    #[test]
    fn constant_rate_spin_is_exact() {
        // 3 rad/s about a tilted axis for 2 s at 1 kHz.
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        let w = axis * 3.0;
        let mut g = GyroIntegrator::new(UnitQuaternion::identity());
        for _ in 0..2000 {
            g.update(&w, 0.001);
        }
        let truth = UnitQuaternion::from_scaled_axis(axis * 6.0);
        assert!(angle_between(&g.orientation(), &truth) < 1e-10);
    }

    #[test]
    fn bad_input_is_ignored() {
        let mut g = GyroIntegrator::new(UnitQuaternion::identity());
        g.update(&Vector3::new(f64::NAN, 0.0, 0.0), 0.001);
        g.update(&Vector3::new(1.0, 0.0, 0.0), -1.0);
        g.update(&Vector3::new(1.0, 0.0, 0.0), f64::INFINITY);
        assert_eq!(g.orientation(), UnitQuaternion::identity());
    }
}
