//! Conversions between the project's nalgebra types and Rapier's glam types, at the
//! engine boundary only.

use inkine_frames::Orientation;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};

/// nalgebra vector → Rapier vector.
pub fn to_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// Rapier vector → nalgebra vector.
pub fn from_vector(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Orientation → Rapier rotation.
pub fn to_rotation(q: &Orientation) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// Rapier rotation → orientation (renormalised).
pub fn from_rotation(r: Rotation) -> Orientation {
    UnitQuaternion::from_quaternion(Quaternion::new(r.w, r.x, r.y, r.z))
}

/// Translation and orientation → Rapier pose.
pub fn to_pose(translation: &Vector3<f64>, q: &Orientation) -> Pose {
    Pose::from_parts(to_vector(translation), to_rotation(q))
}

/// nalgebra 3×3 matrix → Rapier matrix.
pub fn to_matrix(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        to_vector(&m.column(0).into_owned()),
        to_vector(&m.column(1).into_owned()),
        to_vector(&m.column(2).into_owned()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations_round_trip_and_act_alike() {
        let q = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
        let v = Vector3::new(0.2, -0.7, 1.3);
        let r = to_rotation(&q);
        assert!((from_vector(r * to_vector(&v)) - q * v).norm() < 1e-14);
        assert!(inkine_frames::angle_between(&from_rotation(r), &q) < 1e-12);
        let m = Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
        assert!((from_vector(to_matrix(&m) * to_vector(&v)) - m * v).norm() < 1e-12);
    }
}
