//! The HMC6343 compass: its axes on the node, its heading/pitch/roll, and their
//! conversion to and from project orientations.
//!
//! The chip sits on the node with chip forward = node +z, chip right = node −x and chip
//! down = node −y. It reports, in tenths of a degree:
//! - **heading** ψ: azimuth of chip-forward, clockwise seen from above, from magnetic
//!   north (world +z, or the session's [`CompassFrame::north_azimuth_rad`]) toward east
//!   (world −x when the offset is 0); 0..3600;
//! - **pitch** θ: elevation of chip-forward above the horizontal, nose up positive;
//! - **roll** φ: rotation about chip-forward, right side (node −x) down positive.
//!
//! These are the aerospace yaw–pitch–roll (z–y′–x″) angles of the chip's
//! forward-right-down axes in a north-east-down earth frame. Both pairs of axes relate to
//! the project's by the same fixed rotation `M` (forward/north = +z, right/east = −x,
//! down = −y), so `R_node→world = Mᵀ · R_z(ψ) R_y(θ) R_x(φ) · M`.
//!
//! The chip computes tilt from its own accelerometer, so during motion its pitch and
//! roll are wrong; that is the filter's problem, not this module's.

use core::f64::consts::{PI, TAU};

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::Orientation;

/// The rotation `M` whose matrix turns node coordinates into chip forward-right-down
/// coordinates (and, identically, y-up world coordinates into north-east-down).
pub fn chip_from_node() -> UnitQuaternion<f64> {
    #[rustfmt::skip]
    let m = Matrix3::new(
        0.0, 0.0, 1.0,
        -1.0, 0.0, 0.0,
        0.0, -1.0, 0.0,
    );
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// A vector in chip axes (forward, right, down), e.g. the raw magnetometer of command
/// 0x45, in node axes.
pub fn chip_to_node(v_chip: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-v_chip.y, -v_chip.z, v_chip.x)
}

/// A node-axes vector in chip axes (forward, right, down).
pub fn node_to_chip(v_node: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v_node.z, -v_node.x, -v_node.y)
}

/// Heading, pitch and roll in radians, HMC6343 meaning (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeadingPitchRoll {
    /// Heading ψ, rad, clockwise from magnetic north seen from above, in [0, 2π).
    pub heading_rad: f64,
    /// Pitch θ, rad, nose up positive, in [−π/2, π/2].
    pub pitch_rad: f64,
    /// Roll φ, rad, right side down positive, in (−π, π].
    pub roll_rad: f64,
}

/// Tenths of a degree per radian.
const DECIDEG_PER_RAD: f64 = 1800.0 / PI;

impl HeadingPitchRoll {
    /// From the chip's tenths of a degree. Any integer is accepted; the heading is not
    /// wrapped (use [`HeadingPitchRoll::to_decideg`] for canonical values).
    pub fn from_decideg(heading: u16, pitch: i16, roll: i16) -> Self {
        Self {
            heading_rad: f64::from(heading) / DECIDEG_PER_RAD,
            pitch_rad: f64::from(pitch) / DECIDEG_PER_RAD,
            roll_rad: f64::from(roll) / DECIDEG_PER_RAD,
        }
    }

    /// The chip's representation, rounded to tenths of a degree: heading in 0..3600,
    /// pitch in −900..=900, roll in −1800..=1800 (the chip itself only reports
    /// −900..=900 for roll; clamping is the caller's choice).
    pub fn to_decideg(&self) -> (u16, i16, i16) {
        let h = (self.heading_rad * DECIDEG_PER_RAD)
            .round()
            .rem_euclid(3600.0);
        let p = (self.pitch_rad * DECIDEG_PER_RAD)
            .round()
            .clamp(-900.0, 900.0);
        let r = (wrap_pi(self.roll_rad) * DECIDEG_PER_RAD)
            .round()
            .clamp(-1800.0, 1800.0);
        // All three are finite and clamped into range above, so the casts are exact.
        (h as u16 % 3600, p as i16, r as i16)
    }
}

/// An angle wrapped into (−π, π].
fn wrap_pi(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Where magnetic north lies in the world, and the conversions that depend on it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CompassFrame {
    /// Azimuth of magnetic north in the world, rad, clockwise seen from above from
    /// world +z (toward −x). 0 (the default) means magnetic north is world +z. A node
    /// reading heading ψ points at world azimuth ψ + this.
    pub north_azimuth_rad: f64,
}

impl CompassFrame {
    /// Magnetic north = world +z.
    pub fn new() -> Self {
        Self::default()
    }

    /// Magnetic north at the given world azimuth (see the field docs).
    pub fn with_north_azimuth(north_azimuth_rad: f64) -> Self {
        Self { north_azimuth_rad }
    }

    /// The rotation about world +y that takes a magnetic-north-aligned frame (heading
    /// 0 = +z) into the world. Clockwise seen from above is a negative rotation about
    /// +y.
    fn north_rotation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -self.north_azimuth_rad)
    }

    /// The horizontal unit vector pointing to magnetic north, world frame.
    pub fn north_world(&self) -> Vector3<f64> {
        self.north_rotation() * Vector3::z()
    }

    /// The node-to-world orientation a compass reading describes.
    pub fn to_orientation(&self, hpr: &HeadingPitchRoll) -> Orientation {
        let m = chip_from_node();
        let ned = UnitQuaternion::from_euler_angles(hpr.roll_rad, hpr.pitch_rad, hpr.heading_rad);
        self.north_rotation() * m.inverse() * ned * m
    }

    /// The heading, pitch and roll the chip reports for a node-to-world orientation
    /// (exact, noise-free; near pitch ±90° heading and roll share one degree of freedom
    /// and the split is arbitrary).
    pub fn to_heading_pitch_roll(&self, q_node_to_world: &Orientation) -> HeadingPitchRoll {
        let m = chip_from_node();
        let ned = m * self.north_rotation().inverse() * q_node_to_world * m.inverse();
        let r = ned.to_rotation_matrix().into_inner();
        let heading = r[(1, 0)].atan2(r[(0, 0)]);
        let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
        let roll = r[(2, 1)].atan2(r[(2, 2)]);
        HeadingPitchRoll {
            heading_rad: heading.rem_euclid(TAU),
            pitch_rad: pitch,
            roll_rad: wrap_pi(roll),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quat::tests::any_orientation;
    use crate::{angle_between, world};
    use core::f64::consts::FRAC_PI_2;
    use proptest::prelude::*;

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    fn hpr(h: f64, p: f64, r: f64) -> HeadingPitchRoll {
        HeadingPitchRoll {
            heading_rad: deg(h),
            pitch_rad: deg(p),
            roll_rad: deg(r),
        }
    }

    fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn level_node_facing_north_is_identity() {
        let q = CompassFrame::new().to_orientation(&hpr(0.0, 0.0, 0.0));
        assert!(angle_between(&q, &UnitQuaternion::identity()) < 1e-12);
    }

    #[test]
    fn heading_east_points_node_z_to_world_minus_x() {
        let q = CompassFrame::new().to_orientation(&hpr(90.0, 0.0, 0.0));
        assert!(close(q * Vector3::z(), -world::left()));
        assert!(close(q * Vector3::y(), world::up()));
    }

    #[test]
    fn pitch_up_raises_node_z() {
        let q = CompassFrame::new().to_orientation(&hpr(0.0, 30.0, 0.0));
        let fwd = q * Vector3::z();
        assert!((fwd.y - deg(30.0).sin()).abs() < 1e-12);
        assert!(fwd.x.abs() < 1e-12);
    }

    #[test]
    fn roll_right_side_down_lowers_node_minus_x() {
        let q = CompassFrame::new().to_orientation(&hpr(0.0, 0.0, 20.0));
        let right = q * -Vector3::x();
        assert!((right.y + deg(20.0).sin()).abs() < 1e-12);
        assert!(close(q * Vector3::z(), world::forward()));
    }

    #[test]
    fn heading_offset_rotates_clockwise() {
        // Magnetic north at 90° clockwise from +z = world −x.
        let cf = CompassFrame::with_north_azimuth(FRAC_PI_2);
        assert!(close(cf.north_world(), -world::left()));
        let q = cf.to_orientation(&hpr(0.0, 0.0, 0.0));
        assert!(close(q * Vector3::z(), -world::left()));
        let back = cf.to_heading_pitch_roll(&q);
        assert!(back.heading_rad.abs() < 1e-12 || (back.heading_rad - TAU).abs() < 1e-12);
    }

    #[test]
    fn chip_axes() {
        let v = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(chip_to_node(&node_to_chip(&v)), v);
        // forward, right, down of the chip in node axes.
        assert_eq!(chip_to_node(&Vector3::x()), Vector3::z());
        assert_eq!(chip_to_node(&Vector3::y()), -Vector3::x());
        assert_eq!(chip_to_node(&Vector3::z()), -Vector3::y());
        assert!(close(chip_from_node() * v, node_to_chip(&v)));
    }

    #[test]
    fn decideg_conversions() {
        let a = HeadingPitchRoll::from_decideg(3599, -900, 455);
        assert_eq!(a.to_decideg(), (3599, -900, 455));
        let wrap = HeadingPitchRoll {
            heading_rad: deg(359.99),
            pitch_rad: 0.0,
            roll_rad: deg(-180.0),
        };
        assert_eq!(wrap.to_decideg(), (0, 0, 1800));
        let nan = HeadingPitchRoll {
            heading_rad: f64::NAN,
            pitch_rad: f64::INFINITY,
            roll_rad: 0.0,
        };
        // Garbage in does not panic; the values are saturated casts.
        let _ = nan.to_decideg();
    }

    proptest! {
        #[test]
        fn angles_round_trip(
            h in 0.0f64..359.9, p in -85.0f64..85.0, r in -179.9f64..179.9, n in -180.0f64..180.0
        ) {
            let cf = CompassFrame::with_north_azimuth(deg(n));
            let a = hpr(h, p, r);
            let back = cf.to_heading_pitch_roll(&cf.to_orientation(&a));
            let dh = wrap_pi(back.heading_rad - a.heading_rad);
            prop_assert!(dh.abs() < 1e-9, "heading {} vs {}", back.heading_rad, a.heading_rad);
            prop_assert!((back.pitch_rad - a.pitch_rad).abs() < 1e-9);
            prop_assert!(wrap_pi(back.roll_rad - a.roll_rad).abs() < 1e-9);
        }

        #[test]
        fn orientation_round_trip(q in any_orientation(), n in -180.0f64..180.0) {
            let cf = CompassFrame::with_north_azimuth(deg(n));
            let a = cf.to_heading_pitch_roll(&q);
            prop_assert!((0.0..TAU).contains(&a.heading_rad));
            prop_assert!(a.pitch_rad.abs() <= FRAC_PI_2);
            // Away from the pitch singularity the angles determine the orientation.
            prop_assume!(a.pitch_rad.abs() < deg(89.0));
            prop_assert!(angle_between(&cf.to_orientation(&a), &q) < 1e-7);
        }

        #[test]
        fn angles_mean_what_the_convention_says(q in any_orientation()) {
            let a = CompassFrame::new().to_heading_pitch_roll(&q);
            let fwd = q * Vector3::z();
            prop_assume!(fwd.y.abs() < 0.99);
            // Pitch is the elevation of node +z, heading its azimuth from +z toward −x.
            prop_assert!((a.pitch_rad - fwd.y.asin()).abs() < 1e-9);
            let az = (-fwd.x).atan2(fwd.z).rem_euclid(TAU);
            prop_assert!(wrap_pi(a.heading_rad - az).abs() < 1e-9);
            // Roll: the chip's right axis (node −x) drops below the horizontal by
            // asin(sin φ cos θ).
            let right = q * -Vector3::x();
            let expected = -(a.roll_rad.sin() * a.pitch_rad.cos());
            prop_assert!((right.y - expected).abs() < 1e-9);
        }
    }
}
