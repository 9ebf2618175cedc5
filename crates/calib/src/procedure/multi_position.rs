//! The full 3×3 model fitted from multi-position data (beyond the thesis):
//! the node rests (or spins) in several known attitudes, each giving a
//! known physical vector in the node frame (gravity's specific force for an
//! accelerometer, a turntable rate for a gyroscope) and the three channels'
//! mean counts. For each channel `counts_i = o_i + M_i · v` is linear in
//! four unknowns; with at least four references that are not coplanar
//! (e.g. the six faces of a cube) least squares gives offset, scale and the
//! cross-axis terms of daughter boards that are not orthogonal.

use super::line_fit::Verdict;
use super::samples::{SteadyLimits, check_steady};
use crate::error::FitError;
use crate::full_model::FullModel;
use crate::model::AXIS_NAMES;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// One known attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position<'a> {
    /// The true physical vector, node frame, SI.
    pub reference_si: Vector3<f64>,
    /// The three channels' counts, one `[x, y, z]` per sample.
    pub counts: &'a [[u16; 3]],
}

/// What a multi-position fit accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultiPositionSettings {
    /// Limits on each channel in each position.
    pub position: SteadyLimits,
    /// Largest residual vector norm, SI.
    pub max_residual_si: f64,
}

/// A fitted full model and how well it fits.
#[derive(Debug, Clone, PartialEq)]
pub struct FullFit {
    /// The model.
    pub model: FullModel,
    /// Per position: model's reading of the mean counts minus the
    /// reference, SI, node frame.
    pub residuals_si: Vec<Vector3<f64>>,
    /// Largest residual norm, SI.
    pub worst_residual_si: f64,
    /// The verdict against the threshold.
    pub verdict: Verdict,
}

/// Fits a full 3×3 model from at least four positions.
pub fn fit_full_model(
    what: &str,
    positions: &[Position<'_>],
    settings: &MultiPositionSettings,
) -> Result<FullFit, FitError> {
    if positions.len() < 4 {
        return Err(FitError::TooFewPoints {
            what: what.to_owned(),
            count: positions.len(),
            needed: 4,
        });
    }
    let mut means = Vec::with_capacity(positions.len());
    for (i, p) in positions.iter().enumerate() {
        if !p.reference_si.iter().all(|v| v.is_finite()) {
            return Err(FitError::NonFinite {
                what: format!("{what}, position {i} reference"),
            });
        }
        let mut m = Vector3::zeros();
        for (axis, name) in AXIS_NAMES.iter().enumerate() {
            let ch: Vec<u16> = p.counts.iter().map(|s| s[axis]).collect();
            let label = format!("{what}, position {i}, axis {name}");
            m[axis] = check_steady(&label, &ch, &settings.position)?.mean_counts;
        }
        means.push(m);
    }
    let n = positions.len();
    let mut a = DMatrix::zeros(n, 4);
    for (r, p) in positions.iter().enumerate() {
        a[(r, 0)] = 1.0;
        for c in 0..3 {
            a[(r, c + 1)] = p.reference_si[c];
        }
    }
    let svd = a.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if smin <= 1e-9 * smax {
        return Err(FitError::Degenerate {
            what: what.to_owned(),
            why: "the reference vectors are coplanar (need four attitudes spanning space)",
        });
    }
    let mut sensitivity = Matrix3::zeros();
    let mut offset = Vector3::zeros();
    for ch in 0..3 {
        let b = DVector::from_iterator(n, means.iter().map(|m| m[ch]));
        let x = svd.solve(&b, 1e-12).map_err(|_| FitError::Degenerate {
            what: what.to_owned(),
            why: "least squares failed",
        })?;
        offset[ch] = x[0];
        for c in 0..3 {
            sensitivity[(ch, c)] = x[c + 1];
        }
    }
    let model = FullModel::new(sensitivity, offset).map_err(|_| FitError::Degenerate {
        what: what.to_owned(),
        why: "the fitted sensitivity matrix is singular",
    })?;
    let residuals_si: Vec<Vector3<f64>> = positions
        .iter()
        .zip(&means)
        .map(|(p, m)| model.to_si(*m) - p.reference_si)
        .collect();
    let worst = residuals_si
        .iter()
        .map(|r| r.norm())
        .fold(0.0_f64, f64::max);
    if worst > settings.max_residual_si {
        return Err(FitError::ResidualsTooLarge {
            what: what.to_owned(),
            worst,
            limit: settings.max_residual_si,
            unit: "SI",
        });
    }
    Ok(FullFit {
        model,
        residuals_si,
        worst_residual_si: worst,
        verdict: if worst <= 0.5 * settings.max_residual_si {
            Verdict::Good
        } else {
            Verdict::Marginal
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedure::samples::RunAverage;

    #[test]
    fn recovers_cross_axis_terms() {
        let g = 9.80665;
        let m = Matrix3::new(8.0, 0.12, -0.05, 0.2, -8.2, 0.03, -0.1, 0.15, 8.4);
        let truth = FullModel::new(m, Vector3::new(510.0, 512.0, 515.0)).unwrap();
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let refs = [
            Vector3::new(g, 0.0, 0.0),
            Vector3::new(-g, 0.0, 0.0),
            Vector3::new(0.0, g, 0.0),
            Vector3::new(0.0, -g, 0.0),
            Vector3::new(0.0, 0.0, g),
            Vector3::new(0.0, 0.0, -g),
            Vector3::new(s * g, s * g, 0.0),
            Vector3::new(0.0, s * g, -s * g),
        ];
        let data: Vec<Vec<[u16; 3]>> = refs
            .iter()
            .map(|v| {
                (0..600)
                    .map(|i| {
                        let c = truth.to_counts(v);
                        let d = ((i % 5) as f64 - 2.0) * 0.45;
                        [0, 1, 2].map(|k| (c[k] + d + 0.1 * k as f64).round() as u16)
                    })
                    .collect()
            })
            .collect();
        let positions: Vec<Position> = refs
            .iter()
            .zip(&data)
            .map(|(r, c)| Position {
                reference_si: *r,
                counts: c,
            })
            .collect();
        let settings = MultiPositionSettings {
            position: SteadyLimits {
                min_samples: 100,
                max_sigma_counts: 3.0,
                max_drift_counts: 0.5,
                average: RunAverage::Mean,
            },
            max_residual_si: 0.1,
        };
        let fit = fit_full_model("low acc", &positions, &settings).unwrap();
        let dm = fit.model.sensitivity_counts_per_si() - m;
        assert!(dm.abs().max() < 0.02, "{dm}");
        assert!(
            (fit.model.offset_counts() - truth.offset_counts())
                .abs()
                .max()
                < 0.5
        );

        let coplanar: Vec<Position> = positions
            .iter()
            .filter(|p| p.reference_si.z == 0.0)
            .copied()
            .collect();
        assert!(matches!(
            fit_full_model("low acc", &coplanar, &settings),
            Err(FitError::Degenerate { .. })
        ));
    }
}
