//! Rest detection over fixed windows, for the zero-rate (gyro bias) update.
//!
//! A window is "rest" when the raw gyro is small and steady on every axis and the
//! accelerometer is steady. The gyro test uses the raw reading, not the bias-corrected
//! one, bounded by a rate well above any plausible bias, so that a wrong bias estimate
//! cannot talk the detector into or out of rest; a node turning at a constant rate
//! faster than that bound (a turntable) is never mistaken for one at rest.

use nalgebra::Vector3;

/// Running sums of one window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Moments {
    n: u32,
    sum: Vector3<f64>,
    sum_sq: Vector3<f64>,
}

impl Moments {
    #[inline(always)]
    fn add(&mut self, v: &Vector3<f64>) {
        self.n += 1;
        self.sum += v;
        self.sum_sq += v.component_mul(v);
    }

    fn mean(&self) -> Vector3<f64> {
        self.sum / f64::from(self.n.max(1))
    }

    /// Largest per-axis standard deviation (population).
    fn max_std(&self) -> f64 {
        let m = self.mean();
        let var = self.sum_sq / f64::from(self.n.max(1)) - m.component_mul(&m);
        var.max().max(0.0).sqrt()
    }
}

/// What a completed rest window found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestWindow {
    /// Mean raw gyro over the window, rad/s: the bias, if the node was at rest.
    pub mean_gyro_rad_s: Vector3<f64>,
    /// Per-sample variance of the gyro (largest axis), rad²/s².
    pub gyro_var: f64,
    /// Gyro samples in the window.
    pub samples: u32,
}

/// Fixed-window rest detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestDetector {
    window_s: f64,
    max_rate_rad_s: f64,
    gyro_std_rad_s: f64,
    acc_std_m_s2: f64,
    elapsed_s: f64,
    /// When the next half-window event is due (`elapsed_s` reaching it), s.
    next_event_s: f64,
    gyro: Moments,
    /// The gyro moments of the window's first half, for the trend test.
    gyro_first_half: Option<Moments>,
    acc: Moments,
    at_rest: bool,
}

impl RestDetector {
    /// A detector with the given window and thresholds (see [`super::Settings`]).
    pub fn new(window_s: f64, max_rate_rad_s: f64, gyro_std_rad_s: f64, acc_std_m_s2: f64) -> Self {
        Self {
            window_s,
            max_rate_rad_s,
            gyro_std_rad_s,
            acc_std_m_s2,
            elapsed_s: 0.0,
            next_event_s: 0.5 * window_s,
            gyro: Moments::default(),
            gyro_first_half: None,
            acc: Moments::default(),
            at_rest: false,
        }
    }

    /// Whether the last completed window was rest.
    pub fn at_rest(&self) -> bool {
        self.at_rest
    }

    /// Adds an accelerometer sample to the current window.
    #[inline]
    pub fn add_acc(&mut self, acc_m_s2: &Vector3<f64>) {
        self.acc.add(acc_m_s2);
    }

    /// Adds a gyro sample; returns the window's statistics when it completes as rest.
    #[inline]
    pub fn add_gyro(&mut self, gyro_rad_s: &Vector3<f64>, dt_s: f64) -> Option<RestWindow> {
        self.gyro.add(gyro_rad_s);
        self.elapsed_s += dt_s;
        if self.elapsed_s < self.next_event_s {
            return None;
        }
        self.event()
    }

    /// The window's half time (the first half's moments are kept) or its end (the
    /// verdict): twice per window, out of the per-sample path.
    #[cold]
    #[inline(never)]
    fn event(&mut self) -> Option<RestWindow> {
        if self.gyro_first_half.is_none() {
            self.gyro_first_half = Some(self.gyro);
            self.next_event_s = self.window_s;
            if self.elapsed_s < self.window_s {
                return None;
            }
        }
        let g_std = self.gyro.max_std();
        // The trend test: the two halves' means agree within the noise. A window where
        // motion starts or stops (a rate growing from zero) fails it even while its
        // mean and spread are small, and would otherwise teach the bias that motion.
        let trend_ok = self.gyro_first_half.is_some_and(|h| {
            let n1 = f64::from(h.n.max(1));
            let n2 = f64::from((self.gyro.n - h.n).max(1));
            let m1 = h.sum / n1;
            let m2 = (self.gyro.sum - h.sum) / n2;
            let tol = 4.0 * g_std.max(1e-4) * (1.0 / n1 + 1.0 / n2).sqrt();
            (m1 - m2).amax() <= tol
        });
        let rest = trend_ok
            && self.gyro.n >= 3
            && self.acc.n >= 3
            && self.gyro.mean().norm() < self.max_rate_rad_s
            && g_std < self.gyro_std_rad_s
            && self.acc.max_std() < self.acc_std_m_s2;
        let out = RestWindow {
            mean_gyro_rad_s: self.gyro.mean(),
            gyro_var: g_std * g_std,
            samples: self.gyro.n,
        };
        self.at_rest = rest;
        self.elapsed_s = 0.0;
        self.gyro = Moments::default();
        self.gyro_first_half = None;
        self.next_event_s = 0.5 * self.window_s;
        self.acc = Moments::default();
        rest.then_some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detector() -> RestDetector {
        RestDetector::new(0.1, 0.15, 0.05, 0.3)
    }

    #[test]
    fn steady_biased_node_is_at_rest_and_turntable_is_not() {
        let mut d = detector();
        let bias = Vector3::new(0.02, -0.03, 0.01);
        let mut found = None;
        for k in 0..100 {
            d.add_acc(&Vector3::new(0.0, 9.81, 0.0));
            let wiggle = if k % 2 == 0 { 0.001 } else { -0.001 };
            found = found.or(d.add_gyro(&(bias + Vector3::repeat(wiggle)), 0.001));
        }
        let w = found.expect("rest window");
        assert!((w.mean_gyro_rad_s - bias).norm() < 1e-9);
        assert!(d.at_rest());
        let mut t = detector();
        let mut any = false;
        for _ in 0..300 {
            t.add_acc(&Vector3::new(0.0, 9.81, 0.0));
            any |= t.add_gyro(&Vector3::new(0.0, 3.5, 0.0), 0.001).is_some();
        }
        assert!(!any && !t.at_rest());
        // A rate creeping up from zero (the start of a gesture) is not rest.
        let mut o = detector();
        let mut onset = false;
        for k in 0..100 {
            o.add_acc(&Vector3::new(0.0, 9.81, 0.0));
            let u = k as f64 / 100.0;
            onset |= o
                .add_gyro(&Vector3::new(0.0, 0.0, 0.1 * u.powi(3)), 0.001)
                .is_some();
        }
        assert!(!onset);
    }
}
