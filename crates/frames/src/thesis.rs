//! The thesis' Euler angles: heading, attitude and bank (equations 4.27–4.29).
//!
//! The thesis took them from the Havok/euclideanspace convention for a y-up world:
//! heading is a rotation about +y, attitude about +z, bank about +x, applied
//! `R = R_y(heading) · R_z(attitude) · R_x(bank)`. In this project's world a positive
//! heading turns +z toward +x (the athlete's left), counter-clockwise seen from above,
//! so for a level node with magnetic north at +z it is minus the compass heading; these
//! angles exist to read and reproduce the thesis' figures, and nothing else should use
//! them.

use nalgebra::{Quaternion, UnitQuaternion};

use crate::Orientation;

/// The thesis' angles, radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeadingAttitudeBank {
    /// Rotation about +y, (−π, π].
    pub heading_rad: f64,
    /// Rotation about the once-rotated +z, [−π/2, π/2].
    pub attitude_rad: f64,
    /// Rotation about the twice-rotated +x, (−π, π].
    pub bank_rad: f64,
}

impl HeadingAttitudeBank {
    /// Equations 4.27–4.29, with the asin argument clamped so that rounding near the
    /// ±90° attitude singularity does not produce NaN.
    pub fn from_orientation(q: &Orientation) -> Self {
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        Self {
            heading_rad: (2.0 * y * w - 2.0 * x * z).atan2(1.0 - 2.0 * y * y - 2.0 * z * z),
            attitude_rad: (2.0 * x * y + 2.0 * z * w).clamp(-1.0, 1.0).asin(),
            bank_rad: (2.0 * x * w - 2.0 * y * z).atan2(1.0 - 2.0 * x * x - 2.0 * z * z),
        }
    }

    /// The inverse of [`HeadingAttitudeBank::from_orientation`]:
    /// `R_y(heading) · R_z(attitude) · R_x(bank)`.
    pub fn to_orientation(&self) -> Orientation {
        let (s1, c1) = (0.5 * self.heading_rad).sin_cos();
        let (s2, c2) = (0.5 * self.attitude_rad).sin_cos();
        let (s3, c3) = (0.5 * self.bank_rad).sin_cos();
        UnitQuaternion::new_normalize(Quaternion::new(
            c1 * c2 * c3 - s1 * s2 * s3,
            s1 * s2 * c3 + c1 * c2 * s3,
            s1 * c2 * c3 + c1 * s2 * s3,
            c1 * s2 * c3 - s1 * c2 * s3,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compass::CompassFrame;
    use crate::quat::tests::any_orientation;
    use crate::{HeadingPitchRoll, angle_between};
    use core::f64::consts::PI;
    use nalgebra::Vector3;
    use proptest::prelude::*;

    fn composed(h: f64, a: f64, b: f64) -> Orientation {
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), h)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), b)
    }

    #[test]
    fn heading_is_minus_compass_heading_when_level() {
        let cf = CompassFrame::new();
        let q = cf.to_orientation(&HeadingPitchRoll {
            heading_rad: 0.3,
            pitch_rad: 0.0,
            roll_rad: 0.0,
        });
        let hab = HeadingAttitudeBank::from_orientation(&q);
        assert!((hab.heading_rad + 0.3).abs() < 1e-12);
        assert!(hab.attitude_rad.abs() < 1e-12 && hab.bank_rad.abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn formulas_invert_the_composition(
            h in -3.1f64..3.1, a in -1.5f64..1.5, b in -3.1f64..3.1
        ) {
            let q = composed(h, a, b);
            let hab = HeadingAttitudeBank::from_orientation(&q);
            prop_assert!((hab.heading_rad - h).abs() < 1e-9);
            prop_assert!((hab.attitude_rad - a).abs() < 1e-9);
            prop_assert!((hab.bank_rad - b).abs() < 1e-9);
            prop_assert!(angle_between(&hab.to_orientation(), &q) < 1e-9);
        }

        #[test]
        fn any_orientation_round_trips(q in any_orientation()) {
            let hab = HeadingAttitudeBank::from_orientation(&q);
            prop_assert!(hab.attitude_rad.abs() <= PI / 2.0);
            prop_assume!(hab.attitude_rad.abs() < 1.55);
            prop_assert!(angle_between(&hab.to_orientation(), &q) < 1e-7);
        }
    }
}
