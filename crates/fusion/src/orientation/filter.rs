//! The online orientation filter: an error-state (multiplicative) quaternion Kalman
//! filter with gyro-bias states.
//!
//! It is the thesis' quaternion Kalman filter (sections 4.2–4.3) carried where the
//! thesis points (6.1): the gyro propagates the quaternion at its own rate; the
//! accelerometer corrects tilt when the specific force is close to 1 g; the raw
//! magnetometer (9-axis), the compass (when quasi-static) or nothing (6-axis) corrects
//! heading; rest windows and the corrections themselves estimate the gyro bias. The
//! state is the quaternion and the bias; the Kalman filter runs on their errors
//! ([`super::covariance`]), so the quaternion stays unit and q ≡ −q never matters.
//!
//! Per gyro sample the work is one quaternion product, one rotation matrix and a few
//! sums, with no square root, trigonometry or heap; the covariance is propagated and
//! updated once per accelerometer window or heading sample. Rates and |f| are gated
//! on their squares against thresholds squared once, in [`Derived`].

use inkine_frames::{Orientation, world};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::covariance::ErrorState;
use super::initial::{HeadingInput, heading_residual, shortest_arc};
use super::integrate::{interval_increment, rotation_increment};
use super::magnetic::{MagVerdict, MagneticReference};
use super::rest::RestDetector;
use super::{Counters, Flags, HeadingSource, Settings};

/// Attitude standard deviation assumed after the first gravity or heading fix, rad.
const FIRST_FIX_STD_RAD: f64 = 0.1;
/// Floor of the zero-rate measurement noise, rad/s: the residual motion of a body
/// that the rest detector calls still.
const REST_RATE_FLOOR_RAD_S: f64 = 2e-3;

/// What the per-sample gates and the updates need from [`Settings`], computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Derived {
    /// [`Settings::gravity_max_rate_rad_s`]², rad²/s².
    gravity_max_rate_sq: f64,
    /// The high-g gate on |f|², m²/s⁴: `(g·(1 ∓ gate))²`.
    acc_norm_sq_lo: f64,
    acc_norm_sq_hi: f64,
    /// `(acc_noise / g)²`, the per-sample accelerometer direction variance, rad².
    acc_dir_var: f64,
    /// [`Settings::gravity_noise_floor_rad`]², rad².
    gravity_floor_var: f64,
    /// [`Settings::heading_noise_rad`]², rad².
    heading_var: f64,
    /// σ_g², rad²/s² per Hz.
    gyro_var_rate: f64,
    /// σ_b² when a bias estimate runs, else 0, rad²/s³.
    bias_walk_rate: f64,
}

impl Derived {
    fn new(s: &Settings) -> Self {
        let g = world::STANDARD_GRAVITY_M_S2;
        let lo = (g * (1.0 - s.gravity_gate)).max(0.0);
        Self {
            gravity_max_rate_sq: s.gravity_max_rate_rad_s * s.gravity_max_rate_rad_s,
            acc_norm_sq_lo: lo * lo,
            acc_norm_sq_hi: (g * (1.0 + s.gravity_gate)).powi(2),
            acc_dir_var: (s.acc_noise_m_s2 / g).powi(2),
            gravity_floor_var: s.gravity_noise_floor_rad.powi(2),
            heading_var: s.heading_noise_rad.powi(2),
            gyro_var_rate: s.gyro_noise_density_rad_s_sqrt_hz.powi(2),
            bias_walk_rate: if s.rest_bias_estimation || s.motion_bias_estimation {
                s.gyro_bias_random_walk_rad_s_sqrt_s.powi(2)
            } else {
                0.0
            },
        }
    }
}

/// One node's orientation filter. Create with [`OrientationFilter::new`], feed with
/// [`OrientationFilter::update`] (or the per-sensor methods for separate rates), read
/// [`OrientationFilter::orientation`].
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationFilter {
    settings: Settings,
    derived: Derived,
    q: Orientation,
    r: Matrix3<f64>,
    bias_rad_s: Vector3<f64>,
    err: ErrorState,
    /// Σ R Δt and Σ Δt since the covariance was last propagated.
    s_sum: Matrix3<f64>,
    t_sum: f64,
    /// The current accelerometer window, in the world frame.
    acc_sum_world: Vector3<f64>,
    acc_n: u32,
    acc_elapsed_s: f64,
    acc_in_gate: bool,
    rest: RestDetector,
    mag_ref: MagneticReference,
    since_heading_s: f64,
    /// Squared bias-corrected rate of the last gyro sample, rad²/s².
    last_rate_sq: f64,
    /// The last two raw gyro samples `[ω₋₁, ω₀]`, for integrating instantaneous
    /// rates: ω₀ for the trapezoid, both for the parabola (used when the steps are
    /// equal). Plain fields rather than options: they are read every sample.
    gyro_hist_rad_s: [Vector3<f64>; 2],
    /// How many of them are known, 0–2.
    gyro_hist_len: u8,
    /// The step from ω₋₁ to ω₀, s.
    gyro_hist_step_s: f64,
    /// Largest squared bias-corrected rate since the previous heading sample, rad²/s².
    max_rate_sq_since_heading: f64,
    tilt_known: bool,
    heading_known: bool,
    /// A heading sample that arrived before the tilt was known, used as soon as it is.
    pending_heading: Option<HeadingInput>,
    flags: Flags,
    counters: Counters,
}

impl OrientationFilter {
    /// A filter that knows nothing yet: it takes its tilt from the first accelerometer
    /// window and its heading from the first heading sample after that.
    pub fn new(settings: Settings) -> Self {
        let pi2 = core::f64::consts::PI * core::f64::consts::PI;
        Self {
            settings,
            derived: Derived::new(&settings),
            q: UnitQuaternion::identity(),
            r: Matrix3::identity(),
            bias_rad_s: Vector3::zeros(),
            err: ErrorState::new(Vector3::repeat(pi2), settings.gyro_bias_prior_rad_s.powi(2)),
            s_sum: Matrix3::zeros(),
            t_sum: 0.0,
            acc_sum_world: Vector3::zeros(),
            acc_n: 0,
            acc_elapsed_s: 0.0,
            acc_in_gate: true,
            rest: RestDetector::new(
                settings.rest_window_s,
                settings.rest_max_rate_rad_s,
                settings.rest_gyro_std_rad_s,
                settings.rest_acc_std_m_s2,
            ),
            mag_ref: MagneticReference::default(),
            since_heading_s: 0.0,
            last_rate_sq: 0.0,
            gyro_hist_rad_s: [Vector3::zeros(); 2],
            gyro_hist_len: 0,
            gyro_hist_step_s: 0.0,
            max_rate_sq_since_heading: 0.0,
            tilt_known: false,
            heading_known: false,
            pending_heading: None,
            flags: Flags {
                initialising: true,
                ..Flags::default()
            },
            counters: Counters::default(),
        }
    }

    /// A filter that starts from a known orientation (e.g. a framed gesture's initial
    /// orientation at rest) with the given attitude standard deviation, rad.
    pub fn with_orientation(settings: Settings, q: Orientation, attitude_std_rad: f64) -> Self {
        let mut f = Self::new(settings);
        f.q = q;
        f.r = q.to_rotation_matrix().into_inner();
        let var = attitude_std_rad * attitude_std_rad;
        for i in 0..3 {
            f.err.p[(i, i)] = var;
        }
        f.tilt_known = true;
        f.heading_known = true;
        f.refresh_initialising();
        f
    }

    /// Sets the gyro bias estimate and its standard deviation (rad/s), e.g. from an
    /// earlier recording.
    pub fn set_bias(&mut self, bias_rad_s: Vector3<f64>, std_rad_s: f64) {
        self.bias_rad_s = bias_rad_s;
        for i in 3..6 {
            for j in 0..6 {
                self.err.p[(i, j)] = 0.0;
                self.err.p[(j, i)] = 0.0;
            }
            self.err.p[(i, i)] = std_rad_s * std_rad_s;
        }
    }

    /// One time step with whatever arrived in it: the gyro (always), the accelerometer
    /// and a heading sample when present. SI units, node axes; `dt_s` is the gyro
    /// interval. Non-finite values and non-positive steps are ignored and counted.
    pub fn update(
        &mut self,
        gyro_rad_s: &Vector3<f64>,
        acc_m_s2: Option<&Vector3<f64>>,
        heading: Option<&HeadingInput>,
        dt_s: f64,
    ) {
        self.update_gyro(gyro_rad_s, dt_s);
        if let Some(a) = acc_m_s2 {
            self.update_acc(a);
        }
        if let Some(h) = heading {
            self.update_heading(h);
        }
    }

    /// Propagates with one gyro sample (rad/s, node axes) over `dt_s`.
    #[inline]
    pub fn update_gyro(&mut self, gyro_rad_s: &Vector3<f64>, dt_s: f64) {
        // The bias is finite, so |ω − b|² is finite exactly when every component is
        // (or one is beyond 1e154 rad/s, as invalid): one test of a value needed anyway.
        let omega = gyro_rad_s - self.bias_rad_s;
        let rate_sq = omega.norm_squared();
        if !(dt_s > 0.0 && dt_s.is_finite() && rate_sq.is_finite()) {
            self.counters.invalid_samples += 1;
            return;
        }
        let [h_before, h_prev] = self.gyro_hist_rad_s;
        let increment = if self.settings.trapezoidal_gyro && self.gyro_hist_len > 0 {
            let w0 = h_prev - self.bias_rad_s;
            // The parabola needs equal steps (a lost record lengthens one).
            let before = (self.gyro_hist_len > 1
                && (self.gyro_hist_step_s - dt_s).abs() <= 1e-9 * dt_s)
                .then(|| h_before - self.bias_rad_s);
            interval_increment(before.as_ref(), &w0, &omega, dt_s)
        } else {
            rotation_increment(&omega, dt_s)
        };
        self.gyro_hist_rad_s = [h_prev, *gyro_rad_s];
        self.gyro_hist_step_s = dt_s;
        self.gyro_hist_len = (self.gyro_hist_len + 1).min(2);
        self.q *= increment;
        self.q.renormalize_fast();
        self.r = self.q.to_rotation_matrix().into_inner();
        self.s_sum += self.r * dt_s;
        self.t_sum += dt_s;
        self.acc_elapsed_s += dt_s;
        self.since_heading_s += dt_s;
        self.last_rate_sq = rate_sq;
        // `&=` rather than a branch: the gate is a mask, not a rare event.
        self.acc_in_gate &= rate_sq <= self.derived.gravity_max_rate_sq;
        self.max_rate_sq_since_heading = self.max_rate_sq_since_heading.max(rate_sq);
        if let Some(w) = self.rest.add_gyro(gyro_rad_s, dt_s) {
            self.rest_window(&w);
        }
        self.flags.at_rest = self.rest.at_rest();
    }

    /// A completed rest window: the zero-rate update of the bias.
    #[cold]
    fn rest_window(&mut self, w: &super::RestWindow) {
        if !self.settings.rest_bias_estimation {
            return;
        }
        self.propagate();
        let r = w.gyro_var / f64::from(w.samples) + REST_RATE_FLOOR_RAD_S.powi(2);
        for i in 0..3 {
            let residual = w.mean_gyro_rad_s[i] - self.bias_rad_s[i];
            self.err.update_unit(3 + i, 1.0, residual, r, true);
        }
        self.apply_correction();
        self.counters.rest_updates += 1;
    }

    /// Sets the previous gyro sample (rad/s) without integrating: the other end of the
    /// first interval for trapezoidal integration.
    pub fn prime_gyro(&mut self, gyro_rad_s: &Vector3<f64>) {
        if gyro_rad_s.iter().all(|v| v.is_finite()) {
            self.gyro_hist_rad_s[1] = *gyro_rad_s;
            self.gyro_hist_len = 1;
        }
    }

    /// Marks the current accelerometer window as taken during motion: it will not be
    /// used for a gravity update (as if it had failed the high-g gate). For callers
    /// that know more than the filter can, e.g. the smoother's two-sided
    /// quasi-static test.
    pub fn refuse_gravity_window(&mut self) {
        self.acc_in_gate = false;
    }

    /// Adds one accelerometer sample (specific force, m/s², node axes). A gravity
    /// update runs when the window ([`Settings::acc_window_s`]) is complete.
    #[inline]
    pub fn update_acc(&mut self, acc_m_s2: &Vector3<f64>) {
        // |f|² is finite exactly when every component is (or one is beyond 1e154).
        let f_sq = acc_m_s2.norm_squared();
        if !f_sq.is_finite() {
            self.counters.invalid_samples += 1;
            return;
        }
        self.rest.add_acc(acc_m_s2);
        // |f| within gate·g of g, on squares (no square root per sample).
        self.acc_in_gate &=
            f_sq >= self.derived.acc_norm_sq_lo && f_sq <= self.derived.acc_norm_sq_hi;
        self.acc_sum_world += self.r * acc_m_s2;
        self.acc_n += 1;
        if self.acc_elapsed_s + 1e-12 >= self.settings.acc_window_s {
            self.finish_acc_window();
        }
    }

    #[inline(never)]
    fn finish_acc_window(&mut self) {
        let g = world::STANDARD_GRAVITY_M_S2;
        let n = self.acc_n;
        let mean = self.acc_sum_world / f64::from(n.max(1));
        let in_gate = self.acc_in_gate;
        self.acc_sum_world = Vector3::zeros();
        self.acc_n = 0;
        self.acc_elapsed_s = 0.0;
        self.acc_in_gate = true;
        let norm = mean.norm();
        if !in_gate || n == 0 || !norm.is_finite() {
            self.flags.gravity_rejected = true;
            self.counters.gravity_rejections += 1;
            return;
        }
        self.flags.gravity_rejected = false;
        let up_est = mean / norm;
        if !self.tilt_known {
            self.q = shortest_arc(&up_est, &world::up()) * self.q;
            self.r = self.q.to_rotation_matrix().into_inner();
            let v = FIRST_FIX_STD_RAD * FIRST_FIX_STD_RAD;
            self.reset_attitude_var([Some(v), None, Some(v)]);
            self.tilt_known = true;
            self.counters.gravity_updates += 1;
            self.refresh_initialising();
            if let Some(h) = self.pending_heading.take() {
                let since = self.since_heading_s;
                self.update_heading(&h);
                self.since_heading_s = since;
            }
            return;
        }
        self.propagate();
        let s = &self.settings;
        let d = &self.derived;
        let r = d.acc_dir_var / f64::from(n)
            + d.gravity_floor_var
            + (s.gravity_dynamic_noise_rad * (norm - g).abs() / g).powi(2);
        let bias = s.motion_bias_estimation;
        // up_est ≈ ŷ + ŷ × δθ = (δθ_z, 0, −δθ_x).
        // The gate is for motion: at rest (a steady gyro and accelerometer over the
        // rest window) the specific force is gravity, and a large residual is the
        // filter's own error, which the update must be free to correct.
        if s.gravity_innovation_gate > 0.0 && !self.rest.at_rest() {
            let p = &self.err.p;
            let chi2 =
                up_est.x * up_est.x / (p[(2, 2)] + r) + up_est.z * up_est.z / (p[(0, 0)] + r);
            if chi2 > s.gravity_innovation_gate {
                self.flags.gravity_rejected = true;
                self.counters.gravity_rejections += 1;
                return;
            }
        }
        self.err.update_unit(2, 1.0, up_est.x, r, bias);
        self.err.update_unit(0, -1.0, up_est.z, r, bias);
        self.apply_correction();
        self.counters.gravity_updates += 1;
    }

    /// Fuses one heading sample: a raw magnetometer reading (9-axis) or a compass
    /// reading, whichever the settings' [`HeadingSource`] names; others are ignored.
    #[inline(never)]
    pub fn update_heading(&mut self, heading: &HeadingInput) {
        let dt_since = core::mem::replace(&mut self.since_heading_s, 0.0);
        let last_rate = self.last_rate_sq.sqrt();
        let max_rate =
            core::mem::replace(&mut self.max_rate_sq_since_heading, self.last_rate_sq).sqrt();
        let blur = max_rate.max(last_rate) * self.settings.heading_latency_s;
        let sharp = blur <= self.settings.max_heading_blur_rad;
        let usable = match (self.settings.heading_source, heading) {
            (HeadingSource::Magnetometer, HeadingInput::Magnetometer(m)) => {
                if !m.iter().all(|v| v.is_finite()) || m.norm() == 0.0 {
                    self.counters.invalid_samples += 1;
                    return;
                }
                if !self.tilt_known {
                    self.pending_heading = Some(*heading);
                    return;
                }
                if !sharp {
                    // A stale reading during fast rotation: neither fused nor used to
                    // judge the magnetic environment.
                    false
                } else {
                    let s = &self.settings;
                    let verdict = self.mag_ref.check(
                        &(self.r * m),
                        dt_since,
                        s.mag_norm_gate,
                        s.mag_dip_gate_rad,
                        s.mag_reject_timeout_s,
                    );
                    self.flags.magnetic_disturbance = verdict == MagVerdict::Disturbed;
                    verdict == MagVerdict::Accept
                }
            }
            (HeadingSource::Compass, HeadingInput::Compass(qc)) => {
                let finite = qc.coords.iter().all(|v| v.is_finite());
                if !finite {
                    self.counters.invalid_samples += 1;
                    return;
                }
                if !self.tilt_known {
                    self.pending_heading = Some(*heading);
                    return;
                }
                !self.flags.gravity_rejected
                    && sharp
                    && max_rate.max(last_rate) < self.settings.compass_max_rate_rad_s
            }
            _ => return,
        };
        let residual = if usable {
            heading_residual(&self.q, heading, &self.settings.compass_frame)
        } else {
            None
        };
        let Some(residual) = residual else {
            self.flags.heading_rejected = true;
            self.counters.heading_rejections += 1;
            return;
        };
        self.flags.heading_rejected = false;
        self.counters.heading_updates += 1;
        if !self.heading_known {
            self.q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), residual) * self.q;
            self.r = self.q.to_rotation_matrix().into_inner();
            self.reset_attitude_var([None, Some(FIRST_FIX_STD_RAD * FIRST_FIX_STD_RAD), None]);
            self.heading_known = true;
            self.refresh_initialising();
            return;
        }
        self.propagate();
        let r = self.derived.heading_var + blur * blur;
        let bias = self.settings.motion_bias_estimation;
        self.err.update_unit(1, 1.0, residual, r, bias);
        self.apply_correction();
    }

    /// Brings the covariance up to the present with the accumulated gyro run.
    fn propagate(&mut self) {
        if self.t_sum > 0.0 {
            let d = &self.derived;
            self.err
                .propagate(&self.s_sum, self.t_sum, d.gyro_var_rate, d.bias_walk_rate);
        }
        self.s_sum = Matrix3::zeros();
        self.t_sum = 0.0;
    }

    /// Applies and resets the accumulated error-state correction.
    fn apply_correction(&mut self) {
        let (dtheta, dbias) = self.err.take_correction();
        // exp(δθ/2) by its series for the small corrections of a running filter.
        self.q = rotation_increment(&dtheta, 1.0) * self.q;
        self.q.renormalize();
        self.r = self.q.to_rotation_matrix().into_inner();
        self.bias_rad_s += dbias;
        self.refresh_initialising();
    }

    /// Replaces attitude variances (and drops their correlations) on the axes given.
    fn reset_attitude_var(&mut self, var: [Option<f64>; 3]) {
        for (i, v) in var.iter().enumerate() {
            if let Some(v) = v {
                for j in 0..6 {
                    self.err.p[(i, j)] = 0.0;
                    self.err.p[(j, i)] = 0.0;
                }
                self.err.p[(i, i)] = *v;
            }
        }
    }

    fn refresh_initialising(&mut self) {
        let p = &self.err.p;
        let thr = self.settings.initialised_std_rad.powi(2);
        let tilt_ok = self.tilt_known && p[(0, 0)].max(p[(2, 2)]) < thr;
        let heading_ok = self.settings.heading_source == HeadingSource::None
            || (self.heading_known && p[(1, 1)] < thr);
        self.flags.initialising = !(tilt_ok && heading_ok);
    }

    /// The orientation estimate, node-to-world.
    pub fn orientation(&self) -> Orientation {
        self.q
    }

    /// The gyro bias estimate, rad/s, node axes (subtract it from raw readings).
    pub fn bias_rad_s(&self) -> Vector3<f64> {
        self.bias_rad_s
    }

    /// The attitude error covariance (world-frame rotation vector), rad², propagated to
    /// the present.
    pub fn attitude_covariance(&self) -> Matrix3<f64> {
        let s = &self.settings;
        self.err.propagated_attitude_cov(
            &self.s_sum,
            self.t_sum,
            s.gyro_noise_density_rad_s_sqrt_hz.powi(2),
            s.gyro_bias_random_walk_rad_s_sqrt_s.powi(2),
        )
    }

    /// The state flags.
    pub fn flags(&self) -> Flags {
        self.flags
    }

    /// The measurement counters.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// The settings the filter runs with.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The learnt magnetic reference (norm in the input's unit, dip in rad), if any.
    pub fn magnetic_reference(&self) -> Option<(f64, f64)> {
        self.mag_ref.reference()
    }
}
