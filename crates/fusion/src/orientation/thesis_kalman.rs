//! The thesis' quaternion Kalman filter (section 4.3.1, listing A.2), re-derived and
//! with its defects fixed; kept as the baseline the project's filter is measured
//! against, and as the reading of what the thesis meant.
//!
//! State: the quaternion q = (w, x, y, z) itself, a 4-vector. Time update at the gyro
//! rate from `q̇ = ½ q ⊗ (0, ω)` (body rates, body-to-world q):
//! `q_k = A q_{k−1}`, `A = I + Ω(ω)Δt`, `P_k⁻ = A P Aᵀ + Q`,
//! `Q = (Δt/2)² Ξ(q) Σ_G Ξ(q)ᵀ` where `q ⊗ (0, n) = Ξ(q) n`. Measurement update with
//! the compass quaternion (H = I, R = σ_c² I) whenever one arrives, normalisation after
//! each step.
//!
//! Fixed against listing A.2:
//! 1. the constructor's `timestep=timestep;` assigned the parameter to itself, so the
//!    filter ran with an uninitialised Δt: here Δt is stored (and can vary per sample);
//! 2. `Pkmin = A·Pkmin1·(Aᵀ + Q)` put Q inside the product: here `A P Aᵀ + Q`;
//! 3. q and −q were treated as different, so a compass quaternion of the other sign
//!    pulled the estimate through zero: here the measurement's sign is chosen closest
//!    to the prediction;
//! 4. the listing's `qk = qkmin + Kk·qmeasure − qkmin` is `K·z` (operator precedence
//!    aside): here the innovation `z − q⁻` is weighted.
//!
//! What it cannot fix is its measurement: the compass' tilt comes from its own
//! accelerometer, wrong whenever the body accelerates. [`super::OrientationFilter`] is
//! the answer to that.

use inkine_frames::{Orientation, closest_sign};
use nalgebra::{Matrix3x4, Matrix4, Matrix4x3, Quaternion, UnitQuaternion, Vector3, Vector4};

/// The thesis' filter, state and settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisKalman {
    q: Vector4<f64>,
    p: Matrix4<f64>,
    dt_s: f64,
    gyro_var: f64,
    compass_var: f64,
}

/// `Ω(ω)` with the ½ included: `q̇ = Ω(ω) q` for q stored (w, x, y, z).
pub fn omega_matrix(w: &Vector3<f64>) -> Matrix4<f64> {
    #[rustfmt::skip]
    let m = Matrix4::new(
        0.0, -w.x, -w.y, -w.z,
        w.x, 0.0, w.z, -w.y,
        w.y, -w.z, 0.0, w.x,
        w.z, w.y, -w.x, 0.0,
    );
    m * 0.5
}

/// `Ξ(q)`: `q ⊗ (0, v) = Ξ(q) v` for q stored (w, x, y, z).
pub fn xi_matrix(q: &Vector4<f64>) -> Matrix4x3<f64> {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    #[rustfmt::skip]
    let m = Matrix4x3::new(
        -x, -y, -z,
        w, -z, y,
        z, w, -x,
        -y, x, w,
    );
    m
}

impl ThesisKalman {
    /// A filter at `initial` with covariance `p0·I`, gyro noise variance `gyro_var`
    /// (rad²/s², the thesis' Σ_G = σ²I), compass quaternion noise variance
    /// `compass_var` (R = σ²I) and the default time step `dt_s`.
    pub fn new(initial: Orientation, p0: f64, gyro_var: f64, compass_var: f64, dt_s: f64) -> Self {
        Self {
            q: wxyz(&initial),
            p: Matrix4::identity() * p0,
            dt_s,
            gyro_var,
            compass_var,
        }
    }

    /// Time update with the stored Δt.
    pub fn predict(&mut self, gyro_rad_s: &Vector3<f64>) {
        self.predict_dt(gyro_rad_s, self.dt_s);
    }

    /// Time update over `dt_s`; non-finite input or a non-positive step is ignored.
    pub fn predict_dt(&mut self, gyro_rad_s: &Vector3<f64>, dt_s: f64) {
        if !(dt_s > 0.0 && dt_s.is_finite() && gyro_rad_s.iter().all(|v| v.is_finite())) {
            return;
        }
        let a = Matrix4::identity() + omega_matrix(gyro_rad_s) * dt_s;
        let xi = xi_matrix(&self.q);
        let xi_t: Matrix3x4<f64> = xi.transpose();
        let q_noise = xi * xi_t * (self.gyro_var * (dt_s / 2.0).powi(2));
        self.q = a * self.q;
        self.p = a * self.p * a.transpose() + q_noise;
        self.normalise();
    }

    /// Measurement update with a compass (or any) orientation.
    pub fn correct(&mut self, measured: &Orientation) {
        let prediction = self.orientation();
        let z = wxyz(&closest_sign(measured, &prediction));
        let s = self.p + Matrix4::identity() * self.compass_var;
        let Some(s_inv) = s.try_inverse() else {
            return;
        };
        let k = self.p * s_inv;
        self.q += k * (z - self.q);
        self.p = (Matrix4::identity() - k) * self.p;
        self.normalise();
    }

    fn normalise(&mut self) {
        let n = self.q.norm();
        if n > 0.0 && n.is_finite() {
            self.q /= n;
        }
    }

    /// The current estimate.
    pub fn orientation(&self) -> Orientation {
        UnitQuaternion::new_normalize(Quaternion::new(self.q[0], self.q[1], self.q[2], self.q[3]))
    }

    /// The state covariance (of the 4-vector, (w, x, y, z) order).
    pub fn covariance(&self) -> Matrix4<f64> {
        self.p
    }
}

fn wxyz(q: &Orientation) -> Vector4<f64> {
    Vector4::new(q.w, q.i, q.j, q.k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::orientation::tests_support::any_orientation;
    use inkine_frames::angle_between;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn omega_and_xi_are_the_quaternion_product(
            q in any_orientation(), w in prop::array::uniform3(-10.0f64..10.0)
        ) {
            let w = Vector3::from(w);
            let prod = q.quaternion() * Quaternion::from_parts(0.0, w);
            let expect = Vector4::new(prod.w, prod.i, prod.j, prod.k);
            let qv = wxyz(&q);
            prop_assert!((omega_matrix(&w) * qv * 2.0 - expect).norm() < 1e-12);
            prop_assert!((xi_matrix(&qv) * w - expect).norm() < 1e-12);
            // Ξ's columns are orthonormal and orthogonal to q: Q never changes |q|.
            let xi = xi_matrix(&qv);
            prop_assert!((xi.transpose() * xi - Matrix3::identity()).norm() < 1e-12);
            prop_assert!((xi.transpose() * qv).norm() < 1e-12);
        }
    }

    use nalgebra::Matrix3;

    #[test]
    fn follows_a_spin_without_measurements() {
        let w = Vector3::new(0.0, 2.0, 0.0);
        let mut k = ThesisKalman::new(UnitQuaternion::identity(), 1e-4, 1e-4, 1e-2, 0.001);
        for _ in 0..1000 {
            k.predict(&w);
        }
        let truth = UnitQuaternion::from_scaled_axis(w);
        // First-order integration with renormalisation: the error is O(|ω|²Δt)·t.
        assert!(angle_between(&k.orientation(), &truth).to_degrees() < 0.01);
    }

    #[test]
    fn measurement_of_the_opposite_sign_is_the_same_rotation() {
        let truth = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.1));
        let negated = UnitQuaternion::new_unchecked(-truth.quaternion());
        let mut k = ThesisKalman::new(UnitQuaternion::identity(), 1.0, 1e-4, 1e-2, 0.001);
        for _ in 0..20 {
            k.correct(&negated);
        }
        assert!(angle_between(&k.orientation(), &truth).to_degrees() < 0.1);
    }

    #[test]
    fn covariance_grows_by_a_p_at_plus_q() {
        let mut k = ThesisKalman::new(UnitQuaternion::identity(), 0.0, 1.0, 1e-2, 0.01);
        k.predict(&Vector3::zeros());
        // From P = 0 at identity: P = (Δt/2)² Ξ Ξᵀ = 2.5e-5 (I − q qᵀ).
        let expect = (Matrix4::identity()
            - Matrix4::from_diagonal(&Vector4::new(1.0, 0.0, 0.0, 0.0)))
            * 2.5e-5;
        assert!((k.covariance() - expect).norm() < 1e-15);
    }
}
