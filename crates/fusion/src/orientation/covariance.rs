//! The error state of the filter and its covariance: three world-frame attitude errors
//! and three body-frame gyro-bias errors.
//!
//! Attitude error δθ is defined on the left, in the world frame:
//! `q_true = exp(δθ) ⊗ q_est`. With that choice the gyro's white noise enters the
//! attitude error as `R·n·Δt`, whose covariance is `σ²Δt·I` for an isotropic gyro,
//! independent of the orientation, and the only coupling left is the bias:
//! `δθ_{k+1} = δθ_k − R_k·δb·Δt`. Over any run of gyro samples the transition is
//! therefore `[[I, −S], [0, I]]` with `S = Σ R_k Δt`, so the covariance is propagated
//! once per measurement update from the accumulated S instead of every sample.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Error-state mean (between a batch of updates and its reset) and covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorState {
    /// Accumulated correction `[δθ_world; δb_body]` of the current update batch.
    pub x: Vector6<f64>,
    /// Covariance of the error state.
    pub p: Matrix6<f64>,
}

impl ErrorState {
    /// Independent attitude and bias errors with the given per-axis variances.
    pub fn new(attitude_var: Vector3<f64>, bias_var: f64) -> Self {
        let mut p = Matrix6::zeros();
        for i in 0..3 {
            p[(i, i)] = attitude_var[i];
            p[(i + 3, i + 3)] = bias_var;
        }
        Self {
            x: Vector6::zeros(),
            p,
        }
    }

    /// The attitude block (world frame), rad².
    pub fn attitude_cov(&self) -> Matrix3<f64> {
        self.p.fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// Propagates over a run of gyro samples: `s = Σ R_k Δt_k` (s), `t` = Σ Δt (s),
    /// `gyro_var_rate` = σ_g² (rad²/s² per Hz), `bias_var_rate` = σ_b² (rad²/s³).
    pub fn propagate(&mut self, s: &Matrix3<f64>, t: f64, gyro_var_rate: f64, bias_var_rate: f64) {
        let (paa_new, s_pbb) = self.propagated_attitude(s, t, gyro_var_rate, bias_var_rate);
        let pab = self.p.fixed_view::<3, 3>(0, 3).into_owned();
        let pbb = self.p.fixed_view::<3, 3>(3, 3).into_owned();
        let walk = bias_var_rate * t;
        let pab_new = pab - s_pbb - s * (walk / 2.0);
        let pbb_new = pbb + Matrix3::identity() * walk;
        self.p.fixed_view_mut::<3, 3>(0, 0).copy_from(&paa_new);
        self.p.fixed_view_mut::<3, 3>(0, 3).copy_from(&pab_new);
        self.p
            .fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&pab_new.transpose());
        self.p.fixed_view_mut::<3, 3>(3, 3).copy_from(&pbb_new);
    }

    /// The attitude block [`ErrorState::propagate`] would leave, without changing the
    /// state (what a caller that only reads the covariance needs, at a third of the
    /// work), and the `S·P_bb` the bias blocks need.
    fn propagated_attitude(
        &self,
        s: &Matrix3<f64>,
        t: f64,
        gyro_var_rate: f64,
        bias_var_rate: f64,
    ) -> (Matrix3<f64>, Matrix3<f64>) {
        let paa = self.p.fixed_view::<3, 3>(0, 0).into_owned();
        let pab = self.p.fixed_view::<3, 3>(0, 3).into_owned();
        let pbb = self.p.fixed_view::<3, 3>(3, 3).into_owned();
        let s_pbb = s * pbb;
        let s_pba = s * pab.transpose();
        let mut paa_new = paa - s_pba - s_pba.transpose() + s_pbb * s.transpose();
        // Gyro white noise, and the bias walk integrated through S (≈ T²/3 of it).
        let walk = bias_var_rate * t;
        paa_new += Matrix3::identity() * (gyro_var_rate * t) + s * s.transpose() * (walk / 3.0);
        (paa_new, s_pbb)
    }

    /// The attitude block after propagating over a run of gyro samples (the arguments
    /// of [`ErrorState::propagate`]), leaving the state as it is.
    pub fn propagated_attitude_cov(
        &self,
        s: &Matrix3<f64>,
        t: f64,
        gyro_var_rate: f64,
        bias_var_rate: f64,
    ) -> Matrix3<f64> {
        self.propagated_attitude(s, t, gyro_var_rate, bias_var_rate)
            .0
    }

    /// One scalar measurement `z = h·x + v`, `v ~ N(0, r)`, where `residual` is the
    /// measurement minus its prediction from the uncorrected estimate. With
    /// `update_bias` false the bias is a consider state (Schmidt): its covariance and
    /// correlations are kept, its value is not changed. Returns the squared normalised
    /// innovation (χ², 1 degree of freedom).
    pub fn update_scalar(
        &mut self,
        h: &Vector6<f64>,
        residual: f64,
        r: f64,
        update_bias: bool,
    ) -> f64 {
        let ph = self.p * h;
        let s = h.dot(&ph) + r;
        if !(s > 0.0 && s.is_finite() && residual.is_finite()) {
            return f64::INFINITY;
        }
        let innovation = residual - h.dot(&self.x);
        let mut k = ph / s;
        if !update_bias {
            k.fixed_rows_mut::<3>(3).fill(0.0);
        }
        self.x += k * innovation;
        if update_bias {
            // Optimal gain: P − (Ph)(Ph)ᵀ/s, symmetric by construction and a rank-one
            // update (36 products instead of the Joseph form's ~450).
            self.p -= ph * (ph.transpose() / s);
        } else {
            // Joseph form: valid for the suboptimal (Schmidt) gain.
            let i_kh = Matrix6::identity() - k * h.transpose();
            self.p = i_kh * self.p * i_kh.transpose() + k * k.transpose() * r;
        }
        innovation * innovation / s
    }

    /// [`ErrorState::update_scalar`] for the measurement `z = sign·x[i] + v` (a unit row
    /// `h`, what every update of the filter is): `P·h` is a column of `P` and `h·P·h`
    /// a diagonal entry, the same arithmetic as the general form without its products
    /// by zero.
    #[inline]
    pub fn update_unit(
        &mut self,
        i: usize,
        sign: f64,
        residual: f64,
        r: f64,
        update_bias: bool,
    ) -> f64 {
        if !update_bias {
            return self.update_scalar(&unit_row(i, sign), residual, r, false);
        }
        let ph = self.p.column(i) * sign;
        let s = self.p[(i, i)] + r;
        if !(s > 0.0 && s.is_finite() && residual.is_finite()) {
            return f64::INFINITY;
        }
        let innovation = residual - sign * self.x[i];
        self.x += (ph / s) * innovation;
        self.p -= ph * (ph.transpose() / s);
        innovation * innovation / s
    }

    /// Takes the accumulated correction and zeroes it (the reset after applying it).
    pub fn take_correction(&mut self) -> (Vector3<f64>, Vector3<f64>) {
        let a = self.x.fixed_rows::<3>(0).into_owned();
        let b = self.x.fixed_rows::<3>(3).into_owned();
        self.x = Vector6::zeros();
        (a, b)
    }
}

/// The unit row selecting error-state component `i`, scaled by `sign`.
pub fn unit_row(i: usize, sign: f64) -> Vector6<f64> {
    let mut h = Vector6::zeros();
    h[i] = sign;
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn propagation_matches_the_dense_product() {
        let mut e = ErrorState::new(Vector3::new(1e-3, 2e-3, 3e-3), 1e-4);
        e.p[(0, 4)] = 1e-5;
        e.p[(4, 0)] = 1e-5;
        let s = Matrix3::new(0.01, 0.002, 0.0, -0.001, 0.009, 0.003, 0.0, 0.0, 0.01);
        let mut f = Matrix6::identity();
        f.fixed_view_mut::<3, 3>(0, 3).copy_from(&-s);
        let dense = f * e.p * f.transpose();
        e.propagate(&s, 0.01, 0.0, 0.0);
        assert!((e.p - dense).norm() < 1e-15);
    }

    #[test]
    fn attitude_block_alone_is_the_propagated_one() {
        let mut e = ErrorState::new(Vector3::new(1e-3, 2e-3, 3e-3), 1e-4);
        e.p[(1, 5)] = -2e-5;
        e.p[(5, 1)] = -2e-5;
        let s = Matrix3::new(0.01, 0.002, 0.0, -0.001, 0.009, 0.003, 0.0, 0.0, 0.01);
        let alone = e.propagated_attitude_cov(&s, 0.01, 1e-6, 1e-8);
        let before = e;
        e.propagate(&s, 0.01, 1e-6, 1e-8);
        assert_eq!(alone, e.attitude_cov(), "the same arithmetic, bit for bit");
        assert_ne!(before.p, e.p);
    }

    #[test]
    fn unit_update_matches_the_general_form() {
        let mut a = ErrorState::new(Vector3::new(1e-2, 2e-2, 3e-3), 1e-3);
        a.p[(0, 4)] = 2e-4;
        a.p[(4, 0)] = 2e-4;
        a.p[(2, 5)] = -1e-4;
        a.p[(5, 2)] = -1e-4;
        a.x[2] = 0.01;
        let mut b = a;
        for (i, sign) in [(2, 1.0), (0, -1.0), (1, 1.0), (4, 1.0)] {
            let ca = a.update_scalar(&unit_row(i, sign), 0.03, 1e-3, true);
            let cb = b.update_unit(i, sign, 0.03, 1e-3, true);
            assert!((ca - cb).abs() <= 1e-12 * ca.abs());
            assert!((a.x - b.x).norm() <= 1e-15 && (a.p - b.p).norm() <= 1e-15);
        }
        assert!(b.update_unit(0, 1.0, f64::NAN, 1.0, true).is_infinite());
    }

    #[test]
    fn scalar_update_shrinks_variance_and_moves_mean() {
        let mut e = ErrorState::new(Vector3::new(1.0, 1.0, 1.0), 1.0);
        let chi2 = e.update_scalar(&unit_row(1, 1.0), 0.5, 1.0, true);
        assert!((e.x[1] - 0.25).abs() < 1e-12);
        assert!((e.p[(1, 1)] - 0.5).abs() < 1e-12);
        assert!((chi2 - 0.125).abs() < 1e-12);
        let mut c = ErrorState::new(Vector3::new(1.0, 1.0, 1.0), 1.0);
        c.p[(0, 3)] = 0.5;
        c.p[(3, 0)] = 0.5;
        c.update_scalar(&unit_row(0, 1.0), 1.0, 1.0, false);
        assert_eq!(c.x[3], 0.0, "a consider state is not corrected");
        assert!(
            c.p[(3, 3)] >= 0.99,
            "nor is its variance reduced as if it were"
        );
        assert!(
            e.update_scalar(&unit_row(0, 1.0), f64::NAN, 1.0, true)
                .is_infinite()
        );
    }
}
