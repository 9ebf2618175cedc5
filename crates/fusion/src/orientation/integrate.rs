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
        // Products by the reciprocals (folded at compile time), not divisions: the
        // Horner chains are the step's critical path, and a division is ~4× slower.
        let c = 1.0
            - t2 * (1.0 / 2.0)
                * (1.0 - t2 * (1.0 / 12.0) * (1.0 - t2 * (1.0 / 30.0) * (1.0 - t2 * (1.0 / 56.0))));
        let s = 1.0
            - t2 * (1.0 / 6.0)
                * (1.0 - t2 * (1.0 / 20.0) * (1.0 - t2 * (1.0 / 42.0) * (1.0 - t2 * (1.0 / 72.0))));
        (c, s)
    } else {
        let t = t2.sqrt();
        (t.cos(), t.sin() / t)
    };
    UnitQuaternion::new_unchecked(Quaternion::from_parts(c, half * s_over_t))
}

/// The body-frame rotation over one interval of `dt_s` from instantaneous rate
/// samples (rad/s, bias removed): `w0` at its start, `w1` at its end and, when known,
/// `before`, the sample one step before `w0` (the same step).
///
/// With `before`, the rate is the parabola through the three samples: its midpoint
/// value `ω_m = −⅛·ω₋₁ + ¾·ω₀ + ⅜·ω₁` and its integrals over the two half intervals,
/// `Δθ₁ = (5ω₀ + 8ω_m − ω₁)·Δt/24` and `Δθ₂ = (−ω₀ + 8ω_m + 5ω₁)·Δt/24` (Simpson's
/// rule in sum), give the rotation vector with the two-sample coning correction,
/// `φ = Δθ₁ + Δθ₂ + ⅔·Δθ₁ × Δθ₂`. Without `before`, the trapezoid with its coning
/// term, `φ = (ω₀ + ω₁)·Δt/2 + ω₀ × ω₁·Δt²/12`, exact only for a rate linear in time
/// about a fixed axis. At a pitch's 100 rad/s changing over tens of milliseconds, the
/// difference between the two is hundredths to tenths of a degree.
#[inline]
pub fn interval_increment(
    before: Option<&Vector3<f64>>,
    w0: &Vector3<f64>,
    w1: &Vector3<f64>,
    dt_s: f64,
) -> UnitQuaternion<f64> {
    let phi = match before {
        Some(p) => {
            // ω_m substituted: Δθ₁ = (−ω₋₁ + 11ω₀ + 2ω₁)·Δt/24,
            // Δθ₂ = (−ω₋₁ + 5ω₀ + 8ω₁)·Δt/24, and Δθ₁ + Δθ₂ = (−ω₋₁ + 8ω₀ + 5ω₁)·Δt/12
            // (fewer products than through ω_m, the same values).
            let k = dt_s * (1.0 / 24.0);
            let common = w0 * 5.0 - p;
            let d1 = (common + w0 * 6.0 + w1 * 2.0) * k;
            let d2 = (common + w1 * 8.0) * k;
            d1 + d2 + d1.cross(&d2) * (2.0 / 3.0)
        }
        None => (w0 + w1) * (0.5 * dt_s) + w0.cross(w1) * (dt_s * dt_s * (1.0 / 12.0)),
    };
    rotation_increment(&phi, 1.0)
}

/// Integrates the gyroscope alone from an initial orientation: no bias estimate, no
/// correction. Drift is the point: it is the figure the filter must beat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroIntegrator {
    q: Orientation,
    /// `Some` when the samples are instantaneous rates: the last two samples and the
    /// step between them, for [`interval_increment`].
    instantaneous: Option<History>,
}

/// The samples an instantaneous-rate step needs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct History {
    prev: Option<Vector3<f64>>,
    before: Option<(Vector3<f64>, f64)>,
}

impl GyroIntegrator {
    /// Starts at `initial` (node-to-world), for samples that are the mean rate over
    /// the interval ending at them: the rectangle rule, exact for them.
    pub fn new(initial: Orientation) -> Self {
        Self {
            q: initial,
            instantaneous: None,
        }
    }

    /// Starts at `initial` (node-to-world), for samples that are the rate at their
    /// instant (what calibration delivers), the first being the rate at `initial`:
    /// [`interval_increment`], as the filter integrates.
    pub fn instantaneous(initial: Orientation, first_gyro_body_rad_s: &Vector3<f64>) -> Self {
        Self {
            q: initial,
            instantaneous: Some(History {
                prev: first_gyro_body_rad_s
                    .iter()
                    .all(|v| v.is_finite())
                    .then_some(*first_gyro_body_rad_s),
                before: None,
            }),
        }
    }

    /// Advances by one gyro sample; non-finite input or a non-positive step is ignored.
    pub fn update(&mut self, gyro_body_rad_s: &Vector3<f64>, dt_s: f64) {
        if !(dt_s > 0.0 && dt_s.is_finite() && gyro_body_rad_s.iter().all(|v| v.is_finite())) {
            return;
        }
        let increment = match &mut self.instantaneous {
            None => rotation_increment(gyro_body_rad_s, dt_s),
            Some(h) => {
                let prev = h.prev.replace(*gyro_body_rad_s);
                let before = core::mem::replace(&mut h.before, prev.map(|p| (p, dt_s)));
                match prev {
                    Some(w0) => {
                        let before = before
                            .filter(|(_, step)| (step - dt_s).abs() <= 1e-9 * dt_s)
                            .map(|(w, _)| w);
                        interval_increment(before.as_ref(), &w0, gyro_body_rad_s, dt_s)
                    }
                    None => rotation_increment(gyro_body_rad_s, dt_s),
                }
            }
        };
        self.q *= increment;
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

    proptest! {
        #[test]
        fn interval_step_is_exact_for_a_fixed_axis_and_a_parabolic_rate(
            axis in prop::array::uniform3(-1.0f64..1.0), c in prop::array::uniform3(-50.0f64..50.0)
        ) {
            // ω(t) = (c0 + c1·t/Δt + c2·(t/Δt)²)·axis: the parabola through the three
            // samples is the rate itself, and about one axis the coning term vanishes,
            // so the angle is the rate's integral exactly.
            let axis = Vector3::from(axis);
            prop_assume!(axis.norm() > 0.1);
            let axis = axis.normalize();
            let dt = 0.001;
            let w = |u: f64| axis * (c[0] + c[1] * u + c[2] * u * u);
            let q = interval_increment(Some(&w(-1.0)), &w(0.0), &w(1.0), dt);
            let angle = (c[0] + c[1] / 2.0 + c[2] / 3.0) * dt;
            let exact = UnitQuaternion::from_scaled_axis(axis * angle);
            prop_assert!(angle_between(&q, &exact) < 1e-12);
            // Without the sample before, the trapezoid: exact for a linear rate.
            let lin = |u: f64| axis * (c[0] + c[1] * u);
            let q = interval_increment(None, &lin(0.0), &lin(1.0), dt);
            let exact = UnitQuaternion::from_scaled_axis(axis * (c[0] + c[1] / 2.0) * dt);
            prop_assert!(angle_between(&q, &exact) < 1e-12);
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
    fn instantaneous_integrator_matches_the_filter_step() {
        // Rate growing and turning: every step after the second uses the parabola.
        let w = |k: usize| {
            let t = k as f64 * 0.001;
            Vector3::new(30.0 * t, 5.0 - 20.0 * t * t, 3.0 * (10.0 * t).sin())
        };
        let mut g = GyroIntegrator::instantaneous(UnitQuaternion::identity(), &w(0));
        let mut q = UnitQuaternion::identity();
        for k in 1..200 {
            g.update(&w(k), 0.001);
            let before = (k >= 2).then(|| w(k - 2));
            q *= interval_increment(before.as_ref(), &w(k - 1), &w(k), 0.001);
        }
        assert!(angle_between(&g.orientation(), &q) < 1e-12);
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
