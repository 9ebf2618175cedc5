//! The Gaussian-versus-kernel-density check of thesis Fig. 2.9: is the
//! at-rest noise of a channel Gaussian enough that its mean and sigma
//! describe it? A Gaussian kernel density estimate (bandwidth as MATLAB's
//! `ksdensity`: σ̂·(4/3n)^⅕ with σ̂ = MAD/0.6745) is compared with the normal
//! density of the sample mean and sigma; the sigma that makes the normal
//! curve fit the estimate best, over the sample sigma, is the *sigma ratio*
//! (the thesis found 1.7 with an unchanged expected value).

use super::samples::mean_sigma;
use crate::error::FitError;
use std::f64::consts::PI;

/// Points on the evaluation grid.
const GRID: usize = 256;

/// The outcome of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct DensityCheck {
    /// Sample mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub sigma: f64,
    /// Kernel bandwidth used.
    pub bandwidth: f64,
    /// Where the kernel density peaks.
    pub kde_mode: f64,
    /// The kernel density's own mean minus the sample mean (zero up to
    /// rounding: a Gaussian kernel preserves the mean; reported as the
    /// thesis' "the expected value is the same").
    pub kde_mean_minus_mean: f64,
    /// Best-fitting normal sigma over the sample sigma.
    pub sigma_ratio: f64,
    /// RMS difference between the best normal curve and the estimate,
    /// relative to the estimate's peak.
    pub fit_rms_relative: f64,
}

fn normal(x: f64, mean: f64, sigma: f64) -> f64 {
    (-(x - mean).powi(2) / (2.0 * sigma * sigma)).exp() / (sigma * (2.0 * PI).sqrt())
}

/// Compares the sample's normal approximation with its kernel density.
pub fn gaussian_vs_kde(what: &str, data: &[f64]) -> Result<DensityCheck, FitError> {
    if data.len() < 10 {
        return Err(FitError::TooFewPoints {
            what: what.to_owned(),
            count: data.len(),
            needed: 10,
        });
    }
    if data.iter().any(|v| !v.is_finite()) {
        return Err(FitError::NonFinite {
            what: what.to_owned(),
        });
    }
    let (mean, sigma) = mean_sigma(data);
    if sigma <= 0.0 {
        return Err(FitError::Degenerate {
            what: what.to_owned(),
            why: "every sample has the same value",
        });
    }
    // Distinct values with weights: ADC data has few, so the estimate costs
    // grid × distinct rather than grid × samples.
    let mut sorted = data.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let mut dev: Vec<f64> = sorted.iter().map(|v| (v - median).abs()).collect();
    dev.sort_by(f64::total_cmp);
    let mad = dev[dev.len() / 2];
    let sig_hat = if mad > 0.0 { mad / 0.6745 } else { sigma };
    let n = data.len() as f64;
    let bandwidth = sig_hat * (4.0 / (3.0 * n)).powf(0.2);
    let mut weighted: Vec<(f64, f64)> = Vec::new();
    for &v in &sorted {
        match weighted.last_mut() {
            Some((last, w)) if *last == v => *w += 1.0,
            _ => weighted.push((v, 1.0)),
        }
    }
    let lo = sorted[0] - 4.0 * bandwidth.max(sigma);
    let hi = sorted[sorted.len() - 1] + 4.0 * bandwidth.max(sigma);
    let step = (hi - lo) / (GRID - 1) as f64;
    let xs: Vec<f64> = (0..GRID).map(|i| lo + step * i as f64).collect();
    let kde: Vec<f64> = xs
        .iter()
        .map(|&x| {
            weighted
                .iter()
                .map(|&(v, w)| w * normal(x, v, bandwidth))
                .sum::<f64>()
                / n
        })
        .collect();
    let (imax, peak) =
        kde.iter().enumerate().fold(
            (0, 0.0_f64),
            |acc, (i, &f)| if f > acc.1 { (i, f) } else { acc },
        );
    let kde_mass: f64 = kde.iter().sum::<f64>() * step;
    let kde_mean = xs.iter().zip(&kde).map(|(x, f)| x * f).sum::<f64>() * step / kde_mass;
    let err = |ln_k: f64| -> f64 {
        let s = sigma * ln_k.exp();
        xs.iter()
            .zip(&kde)
            .map(|(&x, &f)| (normal(x, mean, s) - f).powi(2))
            .sum()
    };
    // Golden-section search of ln k over [ln 0.05, ln 20].
    let (mut a, mut b) = (0.05f64.ln(), 20f64.ln());
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (err(c), err(d));
    for _ in 0..80 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = err(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = err(d);
        }
    }
    let ln_k = 0.5 * (a + b);
    let fit_rms_relative = (err(ln_k) / GRID as f64).sqrt() / peak;
    Ok(DensityCheck {
        mean,
        sigma,
        bandwidth,
        kde_mode: xs[imax],
        kde_mean_minus_mean: kde_mean - mean,
        sigma_ratio: ln_k.exp(),
        fit_rms_relative,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic standard normals (Box–Muller over a Weyl sequence).
    fn normals(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let u1 = ((i as f64 + 0.5) * 0.618_033_988_75).fract().max(1e-12);
                let u2 = ((i as f64 + 0.5) * 0.414_213_562_37).fract();
                (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
            })
            .collect()
    }

    #[test]
    fn gaussian_data_has_ratio_near_one() {
        let d: Vec<f64> = normals(4000).iter().map(|z| 512.0 + 3.0 * z).collect();
        let c = gaussian_vs_kde("x", &d).unwrap();
        assert!((c.sigma_ratio - 1.0).abs() < 0.1, "{}", c.sigma_ratio);
        assert!(c.kde_mean_minus_mean.abs() < 0.05);
        assert!(c.fit_rms_relative < 0.05);
    }

    #[test]
    fn heavy_tails_pull_the_ratio_below_one() {
        // 90 % narrow, 10 % wide: the sample sigma is inflated by the tails,
        // so the best normal curve is narrower than it.
        let z = normals(4000);
        let d: Vec<f64> = z
            .iter()
            .enumerate()
            .map(|(i, z)| if i % 10 == 0 { 20.0 * z } else { 2.0 * z })
            .collect();
        let c = gaussian_vs_kde("x", &d).unwrap();
        assert!(c.sigma_ratio < 0.7, "{}", c.sigma_ratio);
    }

    #[test]
    fn constant_data_is_degenerate() {
        assert!(matches!(
            gaussian_vs_kde("x", &[3.0; 20]),
            Err(FitError::Degenerate { .. })
        ));
    }
}
