//! The quaternion convention in code: storage order, validation, sign, and the small
//! helpers every stage needs (rotation vectors, angles between orientations, matrices).
//!
//! An orientation is a Hamilton unit quaternion that rotates node (body) coordinates into
//! world coordinates: `v_world = q * v_body`. nalgebra's `UnitQuaternion<f64>` is that
//! type in memory (its internal order is i, j, k, w), so everything outside memory —
//! files, the store, exports, the CLI — uses the `[w, x, y, z]` order of [`to_wxyz`].

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

use crate::FrameError;

/// The orientation type of the whole project: body-to-world, Hamilton, unit.
pub type Orientation = UnitQuaternion<f64>;

/// How far from 1 a stored quaternion's norm may be before [`from_wxyz`] refuses it.
/// Loose enough for values written as `f32`, tight enough to catch a wrong field.
pub const UNIT_NORM_TOLERANCE: f64 = 1e-3;

/// Tolerance of [`from_rotation_matrix`] on ‖MᵀM − I‖ (Frobenius norm).
pub const ORTHOGONALITY_TOLERANCE: f64 = 1e-6;

/// The stored form of an orientation: `[w, x, y, z]`.
pub fn to_wxyz(q: &Orientation) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Reads a stored `[w, x, y, z]` quaternion, renormalising it.
///
/// # Errors
/// [`FrameError::NotFinite`] for NaN/infinite components, [`FrameError::NotUnit`] when
/// the norm differs from 1 by more than [`UNIT_NORM_TOLERANCE`].
pub fn from_wxyz(wxyz: [f64; 4]) -> Result<Orientation, FrameError> {
    if wxyz.iter().any(|c| !c.is_finite()) {
        return Err(FrameError::NotFinite);
    }
    let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    let norm = q.norm();
    if (norm - 1.0).abs() > UNIT_NORM_TOLERANCE {
        return Err(FrameError::NotUnit { norm });
    }
    Ok(UnitQuaternion::new_unchecked(q / norm))
}

/// The canonical sign of an orientation: q and −q are the same rotation, and this picks
/// the one with w > 0 (on the w = 0 boundary, the first non-zero of x, y, z positive),
/// so that stored and compared quaternions are unique.
pub fn canonical(q: &Orientation) -> Orientation {
    let c = q.quaternion();
    let first_nonzero = [c.w, c.i, c.j, c.k]
        .into_iter()
        .find(|v| *v != 0.0)
        .unwrap_or(1.0);
    if first_nonzero < 0.0 {
        UnitQuaternion::new_unchecked(-c)
    } else {
        *q
    }
}

/// The sign of `q` (q or −q) closest to `reference` (non-negative 4-D dot product).
///
/// A filter that blends quaternions as 4-vectors (a Kalman update, an average, an
/// interpolation) must do this first, or it blends a rotation with its own antipode.
pub fn closest_sign(q: &Orientation, reference: &Orientation) -> Orientation {
    if q.quaternion().dot(reference.quaternion()) < 0.0 {
        UnitQuaternion::new_unchecked(-q.quaternion())
    } else {
        *q
    }
}

/// The rotation of angle |v| (rad) about the axis v/|v|; the identity for v = 0.
pub fn from_rotation_vector(rotation_vector_rad: &Vector3<f64>) -> Orientation {
    let angle = rotation_vector_rad.norm();
    let half = 0.5 * angle;
    // sin(θ/2)/θ with its series near 0, so that tiny rotations keep full precision.
    let k = if angle < 1e-4 {
        0.5 - angle * angle / 48.0
    } else {
        half.sin() / angle
    };
    UnitQuaternion::new_unchecked(Quaternion::from_parts(half.cos(), rotation_vector_rad * k))
}

/// The rotation vector (axis × angle, rad) of an orientation, angle in [0, π].
pub fn to_rotation_vector(q: &Orientation) -> Vector3<f64> {
    let c = canonical(q);
    let v = c.imag();
    let s = v.norm();
    let angle = 2.0 * s.atan2(c.w);
    if s < 1e-12 {
        // θ ≈ 2·s/w: the limit of v/s·θ as s → 0.
        v * (2.0 / c.w)
    } else {
        v * (angle / s)
    }
}

/// The angle (rad, in [0, π]) of the rotation that takes orientation `a` to `b`: the
/// orientation error metric used in every accuracy figure of the project. Independent
/// of the signs of `a` and `b`.
pub fn angle_between(a: &Orientation, b: &Orientation) -> f64 {
    let d = a.inverse() * b;
    let v = d.imag().norm();
    2.0 * v.atan2(d.w.abs())
}

/// The rotation matrix R with `v_world = R · v_body`.
pub fn rotation_matrix(q: &Orientation) -> Matrix3<f64> {
    q.to_rotation_matrix().into_inner()
}

/// The orientation of a rotation matrix (`v_world = R · v_body`).
///
/// # Errors
/// [`FrameError::NotFinite`], or [`FrameError::NotRotation`] when R is not orthonormal
/// within [`ORTHOGONALITY_TOLERANCE`] or is a reflection.
pub fn from_rotation_matrix(r: &Matrix3<f64>) -> Result<Orientation, FrameError> {
    if r.iter().any(|c| !c.is_finite()) {
        return Err(FrameError::NotFinite);
    }
    let orthogonality_error = (r.transpose() * r - Matrix3::identity()).norm();
    let determinant = r.determinant();
    if orthogonality_error > ORTHOGONALITY_TOLERANCE || determinant <= 0.0 {
        return Err(FrameError::NotRotation {
            orthogonality_error,
            determinant,
        });
    }
    Ok(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(*r),
    ))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use core::f64::consts::{FRAC_PI_2, PI};
    use proptest::prelude::*;

    /// Any unit quaternion, uniformly enough for property tests.
    pub(crate) fn any_orientation() -> impl Strategy<Value = Orientation> {
        prop::array::uniform4(-1.0f64..1.0)
            .prop_filter("norm away from 0", |c| {
                c.iter().map(|v| v * v).sum::<f64>() > 1e-3
            })
            .prop_map(|c| UnitQuaternion::from_quaternion(Quaternion::new(c[0], c[1], c[2], c[3])))
    }

    #[test]
    fn wxyz_order_is_w_first() {
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
        let s = to_wxyz(&q);
        assert!((s[0] - (FRAC_PI_2 / 2.0).cos()).abs() < 1e-15);
        assert!((s[1] - (FRAC_PI_2 / 2.0).sin()).abs() < 1e-15);
        assert_eq!((s[2], s[3]), (0.0, 0.0));
    }

    #[test]
    fn from_wxyz_refuses_bad_values() {
        assert_eq!(
            from_wxyz([f64::NAN, 0.0, 0.0, 0.0]),
            Err(FrameError::NotFinite)
        );
        assert!(matches!(
            from_wxyz([2.0, 0.0, 0.0, 0.0]),
            Err(FrameError::NotUnit { norm }) if (norm - 2.0).abs() < 1e-12
        ));
        assert!(from_wxyz([0.0, 0.0, 0.0, 1.0005]).is_ok());
    }

    #[test]
    fn canonical_on_the_boundary() {
        let q = UnitQuaternion::new_unchecked(Quaternion::new(0.0, 0.0, -1.0, 0.0));
        assert_eq!(to_wxyz(&canonical(&q)), [0.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn small_and_half_turn_rotation_vectors() {
        let v = Vector3::new(1e-9, -2e-9, 3e-9);
        assert!((to_rotation_vector(&from_rotation_vector(&v)) - v).norm() < 1e-22);
        let half_turn = Vector3::new(0.0, PI, 0.0);
        let back = to_rotation_vector(&from_rotation_vector(&half_turn));
        assert!((back.norm() - PI).abs() < 1e-12);
        assert!(back.cross(&half_turn).norm() < 1e-9);
    }

    #[test]
    fn rotation_matrix_acts_body_to_world() {
        // A quarter turn about world y (up) takes body +z (forward) to world +x (left).
        let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2);
        let r = rotation_matrix(&q);
        assert!((r * Vector3::z() - Vector3::x()).norm() < 1e-15);
        assert!((q * Vector3::z() - Vector3::x()).norm() < 1e-15);
    }

    #[test]
    fn reflections_and_garbage_are_not_rotations() {
        let reflect = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        assert!(matches!(
            from_rotation_matrix(&reflect),
            Err(FrameError::NotRotation { .. })
        ));
        assert!(from_rotation_matrix(&(Matrix3::identity() * 1.1)).is_err());
        let mut nan = Matrix3::identity();
        nan[(0, 1)] = f64::NAN;
        assert_eq!(from_rotation_matrix(&nan), Err(FrameError::NotFinite));
    }

    proptest! {
        #[test]
        fn wxyz_round_trip(q in any_orientation()) {
            let back = from_wxyz(to_wxyz(&q)).unwrap();
            prop_assert!(angle_between(&q, &back) < 1e-12);
            prop_assert!((back.quaternion() - q.quaternion()).norm() < 1e-12);
        }

        #[test]
        fn canonical_is_same_rotation_unique_sign(q in any_orientation()) {
            let c = canonical(&q);
            let c_neg = canonical(&UnitQuaternion::new_unchecked(-q.quaternion()));
            prop_assert!(c.w >= 0.0);
            prop_assert!((c.quaternion() - c_neg.quaternion()).norm() < 1e-15);
            prop_assert!(angle_between(&q, &c) < 1e-7);
        }

        #[test]
        fn closest_sign_has_non_negative_dot(q in any_orientation(), r in any_orientation()) {
            let s = closest_sign(&q, &r);
            prop_assert!(s.quaternion().dot(r.quaternion()) >= 0.0);
            prop_assert!(angle_between(&q, &s) < 1e-7);
        }

        #[test]
        fn rotation_vector_round_trip(q in any_orientation()) {
            let v = to_rotation_vector(&q);
            prop_assert!(v.norm() <= PI + 1e-12);
            prop_assert!(angle_between(&from_rotation_vector(&v), &q) < 1e-9);
        }

        #[test]
        fn rotation_vector_matches_nalgebra(v in prop::array::uniform3(-3.0f64..3.0)) {
            let v = Vector3::from(v);
            let ours = from_rotation_vector(&v);
            let theirs = UnitQuaternion::from_scaled_axis(v);
            prop_assert!(angle_between(&ours, &theirs) < 1e-12);
            prop_assert!((ours.quaternion().norm() - 1.0).abs() < 1e-14);
        }

        #[test]
        fn angle_between_is_a_metric(a in any_orientation(), b in any_orientation(), c in any_orientation()) {
            let ab = angle_between(&a, &b);
            prop_assert!((0.0..=PI + 1e-12).contains(&ab));
            prop_assert!((ab - angle_between(&b, &a)).abs() < 1e-9);
            prop_assert!(angle_between(&a, &a) < 1e-7);
            prop_assert!(ab <= angle_between(&a, &c) + angle_between(&c, &b) + 1e-9);
            let neg = UnitQuaternion::new_unchecked(-b.quaternion());
            prop_assert!((ab - angle_between(&a, &neg)).abs() < 1e-9);
            // Left-invariance: a common world rotation does not change the error.
            prop_assert!((ab - angle_between(&(c * a), &(c * b))).abs() < 1e-7);
        }

        #[test]
        fn matrix_round_trip(q in any_orientation(), v in prop::array::uniform3(-10.0f64..10.0)) {
            let v = Vector3::from(v);
            let r = rotation_matrix(&q);
            prop_assert!((r * v - q * v).norm() < 1e-12);
            let back = from_rotation_matrix(&r).unwrap();
            prop_assert!(angle_between(&q, &back) < 1e-9);
        }
    }
}
