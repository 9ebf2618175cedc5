//! Butterworth low-pass filters run forward and backward (zero phase), as
//! optical labs process marker data, and central differences.

/// One second-order section, direct form II transposed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    fn run(&self, x: &mut [f64]) {
        let (mut z1, mut z2) = (0.0, 0.0);
        // Start in the steady state of the first value so a constant input
        // passes unchanged (no start-up transient).
        if let Some(&x0) = x.first() {
            let gain = (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1]);
            let y0 = gain * x0;
            z1 = y0 - self.b[0] * x0;
            z2 = self.b[2] * x0 - self.a[1] * y0;
        }
        for v in x.iter_mut() {
            let xi = *v;
            let y = self.b[0] * xi + z1;
            z1 = self.b[1] * xi - self.a[0] * y + z2;
            z2 = self.b[2] * xi - self.a[1] * y;
            *v = y;
        }
    }
}

/// A Butterworth low-pass of even order as cascaded biquads (bilinear
/// transform, pre-warped cut-off).
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    sections: Vec<Biquad>,
}

impl Butterworth {
    /// Designs a low-pass of `order` (rounded up to even, at least 2) with
    /// cut-off `fc_hz` at sample rate `fs_hz`.
    pub fn lowpass(order: usize, fc_hz: f64, fs_hz: f64) -> Self {
        let n = order.max(2).div_ceil(2) * 2;
        let k = (std::f64::consts::PI * (fc_hz / fs_hz).min(0.499)).tan();
        let sections = (0..n / 2)
            .map(|i| {
                let inv_q =
                    2.0 * ((2 * i + 1) as f64 * std::f64::consts::PI / (2 * n) as f64).sin();
                let norm = 1.0 / (1.0 + k * inv_q + k * k);
                let b0 = k * k * norm;
                Biquad {
                    b: [b0, 2.0 * b0, b0],
                    a: [2.0 * (k * k - 1.0) * norm, (1.0 - k * inv_q + k * k) * norm],
                }
            })
            .collect();
        Self { sections }
    }

    /// Causal filtering in place.
    pub fn apply(&self, x: &mut [f64]) {
        for s in &self.sections {
            s.run(x);
        }
    }

    /// Zero-phase filtering: forward, then backward (the squared magnitude
    /// response; a 2nd-order design run this way is the labs' "4th-order
    /// zero-lag Butterworth").
    pub fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        self.apply(&mut y);
        y.reverse();
        self.apply(&mut y);
        y.reverse();
        y
    }
}

/// Central differences of a uniformly sampled series (one-sided at the
/// ends).
pub fn derivative(x: &[f64], dt_s: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return vec![0.0; n];
    }
    (0..n)
        .map(|i| {
            if i == 0 {
                (x[1] - x[0]) / dt_s
            } else if i == n - 1 {
                (x[n - 1] - x[n - 2]) / dt_s
            } else {
                (x[i + 1] - x[i - 1]) / (2.0 * dt_s)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn amplitude_after(f_hz: f64, order: usize) -> f64 {
        let fs = 1000.0;
        let x: Vec<f64> = (0..4000)
            .map(|i| (std::f64::consts::TAU * f_hz * i as f64 / fs).sin())
            .collect();
        let y = Butterworth::lowpass(order, 20.0, fs).filtfilt(&x);
        y[1000..3000].iter().fold(0.0f64, |a, v| a.max(v.abs()))
    }

    #[test]
    fn cutoff_is_minus_6_db_zero_phase() {
        // Forward-backward squares the response: |H(fc)|² = ½.
        assert!((amplitude_after(20.0, 2) - 0.5).abs() < 0.01);
        assert!(amplitude_after(2.0, 2) > 0.999);
        assert!(amplitude_after(100.0, 2) < 0.002);
        assert!((amplitude_after(20.0, 4) - 0.5).abs() < 0.01);
    }

    #[test]
    fn constant_passes_unchanged_and_derivative_is_exact_on_quadratics() {
        let y = Butterworth::lowpass(4, 20.0, 400.0).filtfilt(&[3.0; 50]);
        assert!(y.iter().all(|v| (v - 3.0).abs() < 1e-9));
        let x: Vec<f64> = (0..10).map(|i| (i as f64 * 0.1).powi(2)).collect();
        let d = derivative(&x, 0.1);
        assert!((d[5] - 1.0).abs() < 1e-9);
    }
}
