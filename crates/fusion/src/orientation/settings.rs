//! The orientation filter's settings: noise models, gates and modes, with documented
//! defaults chosen for the inkine node (10-bit ADC, ±300 °/s / ±6 g low range) at 1 kHz.

use inkine_frames::CompassFrame;

/// Which sensor supplies the heading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeadingSource {
    /// 9-axis: the raw magnetometer (HMC6343 command 0x45), tilt-compensated by this
    /// filter's own attitude, with magnetic-disturbance rejection. The default.
    #[default]
    Magnetometer,
    /// The HMC6343's own heading/pitch/roll, used only while the node is quasi-static
    /// (its tilt comes from its own accelerometer, wrong during motion; thesis 6.1).
    /// Only its heading is fused: the node's accelerometer, averaged at 1 kHz, gives
    /// the tilt at least as well.
    Compass,
    /// 6-axis: no heading reference; heading drifts with the residual gyro bias.
    None,
}

/// Every tunable of [`crate::orientation::OrientationFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Heading reference. Default [`HeadingSource::Magnetometer`].
    pub heading_source: HeadingSource,
    /// Where magnetic north lies in the world. Default: world +z.
    pub compass_frame: CompassFrame,
    /// Integrate the gyro treating samples as instantaneous rates (what calibration
    /// delivers): the parabola through the last three samples, Simpson's rule and
    /// the two-sample coning correction ([`super::interval_increment`]; the trapezoid
    /// with its coning term for the first interval or after an uneven step). The
    /// thesis' rectangle rule `θ = ω_k·Δt` lags by half a step, 3.5° at 7000 °/s and
    /// 1 kHz. Set false for samples that are interval-average rates. Default true.
    pub trapezoidal_gyro: bool,
    /// Gyroscope white-noise density, rad/s/√Hz. Default 0.002 rad/s/√Hz, about the
    /// quantisation plus white noise of the low-range gyro at 1 kHz (0.06 rad/s per
    /// sample).
    pub gyro_noise_density_rad_s_sqrt_hz: f64,
    /// Gyroscope bias random walk, rad/s/√s. Default 1e-4 rad/s/√s.
    pub gyro_bias_random_walk_rad_s_sqrt_s: f64,
    /// Prior standard deviation of the gyro bias, rad/s. Default 0.05 rad/s (≈ 3 °/s,
    /// a fraction of one LSB of the high-range gyro).
    pub gyro_bias_prior_rad_s: f64,
    /// Accelerometer white noise, m/s² per sample. Default 0.15 m/s² (a bit more than
    /// one LSB of the low-range accelerometer).
    pub acc_noise_m_s2: f64,
    /// Time over which accelerometer samples are averaged (in the world frame) before
    /// one gravity update, s. Default 0.01 s.
    pub acc_window_s: f64,
    /// A window is used for gravity correction only if every sample's |f| is within
    /// this fraction of g. Default 0.05 (the high-g rejection gate).
    pub gravity_gate: f64,
    /// A window is used for gravity correction only if the node turned slower than
    /// this throughout, rad/s: centripetal and tangential acceleration at a sensor a
    /// few decimetres from the joint can keep |f| near g while tilting it. Default
    /// 1.5 rad/s.
    pub gravity_max_rate_rad_s: f64,
    /// Extra direction noise, rad, added to a gravity update per unit of relative
    /// |f| − g deviation of the window mean, to discount slow dynamic acceleration.
    /// Default 2.0 rad (a 1 % deviation adds 0.02 rad ≈ 1.1°).
    pub gravity_dynamic_noise_rad: f64,
    /// During motion, a gravity window whose tilt residual exceeds this χ² (2 degrees
    /// of freedom, against the attitude covariance plus the window's noise) is
    /// refused: slow horizontal acceleration, which the |f| gate cannot see, treated
    /// as the outlier it is. At rest (the rest detector's last window) every window
    /// passes, so the filter's own tilt error is always corrected there. Zero disables
    /// the gate. Default 9 (p ≈ 1 %).
    pub gravity_innovation_gate: f64,
    /// Floor of the gravity direction noise, rad: the slow sway and vibration no
    /// averaging removes. Default 0.01 rad (0.57°).
    pub gravity_noise_floor_rad: f64,
    /// Heading noise of one magnetometer or compass sample, rad. Default 0.02 rad (≈ 1°).
    pub heading_noise_rad: f64,
    /// How old a heading sample may be when it is logged, s: the HMC6343 answers from
    /// its last internal update (10 Hz), so a reading can be up to 0.1 s stale. The
    /// heading noise grows by (largest rate since the previous heading sample × this)
    /// and the sample is refused when that exceeds [`Settings::max_heading_blur_rad`].
    /// Default 0.1 s.
    pub heading_latency_s: f64,
    /// See [`Settings::heading_latency_s`]. Default 0.05 rad (2.9°).
    pub max_heading_blur_rad: f64,
    /// The compass is used only while the node turns slower than this, rad/s, and the
    /// last accelerometer window passed the gravity gate (its tilt, and so its
    /// tilt-compensated heading, is only right when the node is quasi-static).
    /// Default 0.5 rad/s.
    pub compass_max_rate_rad_s: f64,
    /// Magnetometer samples whose norm differs from the reference by more than this
    /// fraction are rejected as disturbed. Default 0.1.
    pub mag_norm_gate: f64,
    /// ... or whose dip angle differs from the reference by more than this, rad.
    /// Default 10° (0.1745 rad).
    pub mag_dip_gate_rad: f64,
    /// After this long with every magnetometer sample rejected, the reference is reset
    /// to the current field (the environment changed, not a transient). Default 20 s.
    pub mag_reject_timeout_s: f64,
    /// Offline smoothing only: the accelerometer corrects tilt only where the node is
    /// quasi-static over a window of this length centred on the sample, s (mean raw
    /// rate below [`Settings::rest_max_rate_rad_s`], per-axis spreads of the gyro and
    /// accelerometer below [`Settings::rest_gyro_std_rad_s`] and
    /// [`Settings::rest_acc_std_m_s2`]). Between such stretches both passes run on the
    /// gyro and the heading reference: a 1 % horizontal acceleration, which the |f|
    /// gate cannot see (|f| grows only by its square), tilts the measured gravity by
    /// 0.6°; a window long enough to see such a push start and stop catches it.
    /// Zero keeps the online filter's gates alone. Default 0.3 s.
    pub smoother_static_window_s: f64,
    /// Rest detection: window length, s. Default 0.5 s.
    pub rest_window_s: f64,
    /// Rest detection: the mean raw gyro must be below this, rad/s. Default 0.15 rad/s
    /// (8.6 °/s, above any plausible bias).
    pub rest_max_rate_rad_s: f64,
    /// Rest detection: per-axis gyro standard deviation below this, rad/s. Default
    /// 0.02 rad/s (a few times the low-range gyro's noise).
    pub rest_gyro_std_rad_s: f64,
    /// Rest detection: per-axis accelerometer standard deviation below this, m/s².
    /// Default 0.3 m/s².
    pub rest_acc_std_m_s2: f64,
    /// Estimate the gyro bias from rest windows (zero-rate updates). Default true.
    pub rest_bias_estimation: bool,
    /// Estimate the gyro bias online from the gravity and heading updates. Default true.
    pub motion_bias_estimation: bool,
    /// The filter reports [`crate::orientation::Flags::initialising`] until the
    /// attitude standard deviation (tilt, and heading when a heading source exists) is
    /// below this, rad. Default 0.05 rad (2.9°).
    pub initialised_std_rad: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            heading_source: HeadingSource::Magnetometer,
            compass_frame: CompassFrame::default(),
            trapezoidal_gyro: true,
            gyro_noise_density_rad_s_sqrt_hz: 0.002,
            gyro_bias_random_walk_rad_s_sqrt_s: 1e-4,
            gyro_bias_prior_rad_s: 0.05,
            acc_noise_m_s2: 0.15,
            acc_window_s: 0.01,
            gravity_gate: 0.05,
            gravity_max_rate_rad_s: 1.5,
            gravity_dynamic_noise_rad: 2.0,
            gravity_innovation_gate: 9.0,
            gravity_noise_floor_rad: 0.01,
            heading_noise_rad: 0.02,
            heading_latency_s: 0.1,
            max_heading_blur_rad: 0.05,
            compass_max_rate_rad_s: 0.5,
            mag_norm_gate: 0.1,
            mag_dip_gate_rad: 10f64.to_radians(),
            mag_reject_timeout_s: 20.0,
            smoother_static_window_s: 0.3,
            rest_window_s: 0.5,
            rest_max_rate_rad_s: 0.15,
            rest_gyro_std_rad_s: 0.02,
            rest_acc_std_m_s2: 0.3,
            rest_bias_estimation: true,
            motion_bias_estimation: true,
            initialised_std_rad: 0.05,
        }
    }
}

impl Settings {
    /// The 6-axis configuration (gyro and accelerometer only).
    pub fn six_axis() -> Self {
        Self {
            heading_source: HeadingSource::None,
            ..Self::default()
        }
    }

    /// The compass configuration (gyro, accelerometer and the HMC6343's angles).
    pub fn compass() -> Self {
        Self {
            heading_source: HeadingSource::Compass,
            ..Self::default()
        }
    }
}
