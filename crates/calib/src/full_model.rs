//! The full 3×3 sensor model: `counts = offset + M · value_si`, where the
//! diagonal of `M` is each axis' scale and the off-diagonal terms are the
//! cross-axis sensitivity of daughter boards that are not quite orthogonal.
//! Fitted by [`crate::procedure::multi_position`]; replaces the per-axis
//! lines of a [`crate::SensorCal`] when present.

use crate::error::ModelError;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Scale, misalignment and offset of one three-axis sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FullModelRepr", into = "FullModelRepr")]
pub struct FullModel {
    sensitivity: Matrix3<f64>,
    offset_counts: Vector3<f64>,
    inverse: Matrix3<f64>,
}

/// The stored form: the inverse is recomputed when read back.
#[derive(Serialize, Deserialize)]
struct FullModelRepr {
    sensitivity_counts_per_si: Matrix3<f64>,
    offset_counts: Vector3<f64>,
}

impl TryFrom<FullModelRepr> for FullModel {
    type Error = ModelError;
    fn try_from(r: FullModelRepr) -> Result<Self, ModelError> {
        FullModel::new(r.sensitivity_counts_per_si, r.offset_counts)
    }
}

impl From<FullModel> for FullModelRepr {
    fn from(m: FullModel) -> Self {
        Self {
            sensitivity_counts_per_si: m.sensitivity,
            offset_counts: m.offset_counts,
        }
    }
}

impl FullModel {
    /// A model from its sensitivity matrix (row = channel, column = node
    /// axis, counts per SI unit) and offsets; fails if `M` is singular.
    pub fn new(
        sensitivity_counts_per_si: Matrix3<f64>,
        offset_counts: Vector3<f64>,
    ) -> Result<Self, ModelError> {
        let singular = || ModelError::SingularMatrix {
            what: "full model".to_owned(),
        };
        if !sensitivity_counts_per_si.iter().all(|v| v.is_finite())
            || !offset_counts.iter().all(|v| v.is_finite())
        {
            return Err(singular());
        }
        let inverse = sensitivity_counts_per_si
            .try_inverse()
            .ok_or_else(singular)?;
        Ok(Self {
            sensitivity: sensitivity_counts_per_si,
            offset_counts,
            inverse,
        })
    }

    /// The sensitivity matrix, counts per SI unit.
    pub fn sensitivity_counts_per_si(&self) -> &Matrix3<f64> {
        &self.sensitivity
    }

    /// The offsets, counts.
    pub fn offset_counts(&self) -> &Vector3<f64> {
        &self.offset_counts
    }

    /// Physical vector for counts.
    #[inline]
    pub fn to_si(&self, counts: Vector3<f64>) -> Vector3<f64> {
        self.inverse * (counts - self.offset_counts)
    }

    /// Exact counts for a physical vector.
    pub fn to_counts(&self, value_si: &Vector3<f64>) -> Vector3<f64> {
        self.offset_counts + self.sensitivity * value_si
    }

    /// Largest cross-axis term relative to its row's diagonal: how far the
    /// axes are from orthogonal, as a fraction.
    pub fn worst_cross_axis_ratio(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for r in 0..3 {
            for c in 0..3 {
                if r != c {
                    worst = worst.max((self.sensitivity[(r, c)] / self.sensitivity[(r, r)]).abs());
                }
            }
        }
        worst
    }

    /// Checks the model is usable.
    pub fn check(&self, what: &str) -> Result<(), ModelError> {
        if self.inverse.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(ModelError::SingularMatrix {
                what: what.to_owned(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverts_its_own_counts() {
        let m = Matrix3::new(8.0, 0.1, -0.05, 0.2, -8.2, 0.0, 0.0, 0.15, 8.4);
        let f = FullModel::new(m, Vector3::new(510.0, 512.0, 515.0)).unwrap();
        let v = Vector3::new(3.0, -9.0, 1.5);
        assert!((f.to_si(f.to_counts(&v)) - v).norm() < 1e-12);
        assert!((f.worst_cross_axis_ratio() - 0.2 / 8.2).abs() < 1e-12);
    }

    #[test]
    fn singular_is_refused() {
        assert!(FullModel::new(Matrix3::zeros(), Vector3::zeros()).is_err());
    }
}
