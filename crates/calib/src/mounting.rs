//! How a node sits on its body segment: the nominal axis mapping from the
//! node frame to the segment convention (the thesis hard-coded one for arm
//! nodes and another for upper-body nodes; here it is data), and the
//! measured offset from the alignment procedure (thesis 5.4.1) that
//! replaces it once known.
//!
//! Rotations are named `a_from_b`: they take a vector expressed in frame b
//! to frame a (for the world, this is the project's body-to-world
//! quaternion).

use crate::error::ModelError;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// One node axis with a sign: `+x`, `−z`, ...
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct SignedAxis {
    /// Node axis index: 0 = x, 1 = y, 2 = z.
    pub axis: u8,
    /// Whether the segment axis points along the node axis' negative side.
    pub negated: bool,
}

impl SignedAxis {
    /// `+axis`.
    pub const fn pos(axis: u8) -> Self {
        Self {
            axis,
            negated: false,
        }
    }

    /// `−axis`.
    pub const fn neg(axis: u8) -> Self {
        Self {
            axis,
            negated: true,
        }
    }
}

/// Segment axis `i` is the node's signed axis `rows[i]`: a signed
/// permutation that must be a proper rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "[SignedAxis; 3]", into = "[SignedAxis; 3]")]
pub struct AxisMap {
    rows: [SignedAxis; 3],
}

impl TryFrom<[SignedAxis; 3]> for AxisMap {
    type Error = ModelError;
    fn try_from(rows: [SignedAxis; 3]) -> Result<Self, ModelError> {
        Self::new(rows)
    }
}

impl From<AxisMap> for [SignedAxis; 3] {
    fn from(m: AxisMap) -> Self {
        m.rows
    }
}

impl Default for AxisMap {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl AxisMap {
    /// Segment axes = node axes.
    pub const IDENTITY: Self = Self {
        rows: [SignedAxis::pos(0), SignedAxis::pos(1), SignedAxis::pos(2)],
    };

    /// A map from its rows; fails unless it is a proper rotation.
    pub fn new(rows: [SignedAxis; 3]) -> Result<Self, ModelError> {
        let m = Self { rows };
        let bad = || ModelError::BadAxisMap(format!("{rows:?}"));
        if rows.iter().any(|r| r.axis > 2) {
            return Err(bad());
        }
        let det = m.matrix().determinant();
        if (det - 1.0).abs() > 1e-9 {
            return Err(bad());
        }
        Ok(m)
    }

    /// The rows.
    pub fn rows(&self) -> [SignedAxis; 3] {
        self.rows
    }

    fn matrix(&self) -> Matrix3<f64> {
        let mut m = Matrix3::zeros();
        for (i, r) in self.rows.iter().enumerate() {
            m[(i, usize::from(r.axis.min(2)))] = if r.negated { -1.0 } else { 1.0 };
        }
        m
    }

    /// The rotation taking node-frame vectors to the segment frame.
    pub fn segment_from_node(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.matrix()))
    }
}

/// The node's placement on its segment.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Mounting {
    /// Nominal mapping for this kind of placement.
    pub axis_map: AxisMap,
    /// Measured rotation from the alignment procedure, node frame to
    /// segment frame; replaces `axis_map` when present.
    pub measured_segment_from_node: Option<UnitQuaternion<f64>>,
}

/// How far from 1 a measured mounting's norm may be. JSON keeps 17 digits,
/// so a stored one is a unit quaternion to 1e-15; a typed one with four
/// decimals is within 1e-4. Serde reads a `UnitQuaternion` as its four
/// components without normalizing, so this is checked, not assumed.
pub const UNIT_NORM_TOLERANCE: f64 = 1e-3;

impl Mounting {
    /// Checks that a measured rotation is a finite unit quaternion: a zero
    /// or scaled one would scale every vector it rotates (the loads with it).
    pub fn check(&self) -> Result<(), crate::ModelError> {
        if let Some(q) = &self.measured_segment_from_node {
            let q = q.quaternion();
            let wxyz = [q.w, q.i, q.j, q.k];
            let norm = q.norm();
            if !wxyz.iter().all(|c| c.is_finite()) || (norm - 1.0).abs() > UNIT_NORM_TOLERANCE {
                return Err(crate::ModelError::BadMounting { wxyz, norm });
            }
        }
        Ok(())
    }

    /// The best known rotation from node frame to segment frame.
    pub fn segment_from_node(&self) -> UnitQuaternion<f64> {
        self.measured_segment_from_node
            .unwrap_or_else(|| self.axis_map.segment_from_node())
    }

    /// How far, in radians, the measured placement is from the nominal map
    /// (`None` before alignment): a large angle means the wrong map or a
    /// node strapped on upside down.
    pub fn deviation_from_nominal_rad(&self) -> Option<f64> {
        self.measured_segment_from_node
            .map(|m| m.angle_to(&self.axis_map.segment_from_node()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn a_measured_mounting_from_json_must_be_a_unit_quaternion() {
        // serde takes a UnitQuaternion's components as they are
        let read = |q: &str| -> Mounting {
            let axis = |a: u8| format!(r#"{{"axis": {a}, "negated": false}}"#);
            let text = format!(
                r#"{{"axis_map": [{}, {}, {}], "measured_segment_from_node": {q}}}"#,
                axis(0),
                axis(1),
                axis(2)
            );
            serde_json::from_str(&text).expect("parses")
        };
        assert!(read("[0.0, 0.0, 0.0, 1.0]").check().is_ok());
        assert!(read("[0.7071, 0.0, 0.0, 0.7071]").check().is_ok());
        assert!(read("null").check().is_ok());
        for bad in [
            "[0.0, 0.0, 0.0, 0.0]",
            "[0.0, 0.0, 0.0, 2.0]",
            "[0.0, 0.0, 0.5, 0.5]",
        ] {
            assert!(read(bad).check().is_err(), "{bad}");
        }
    }

    #[test]
    fn thesis_low_range_map_is_a_rotation() {
        // Lo_X = z, Lo_Y = y, Lo_Z = −x (thesis 4.4 listing).
        let m = AxisMap::new([SignedAxis::pos(2), SignedAxis::pos(1), SignedAxis::neg(0)]).unwrap();
        let v = m.segment_from_node() * Vector3::new(1.0, 2.0, 3.0);
        assert!((v - Vector3::new(3.0, 2.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn mirror_and_repeat_are_refused() {
        assert!(
            AxisMap::new([SignedAxis::neg(0), SignedAxis::pos(1), SignedAxis::pos(2)]).is_err()
        );
        assert!(
            AxisMap::new([SignedAxis::pos(0), SignedAxis::pos(0), SignedAxis::pos(2)]).is_err()
        );
    }
}
