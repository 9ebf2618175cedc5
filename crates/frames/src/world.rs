//! The world frame, the segment frames and the node frame, as directions.
//!
//! - **World**: right-handed, origin on the ground, +y up (against gravity), +x to the
//!   athlete's left, +z forward (the direction the athlete faces at the start of a
//!   session, and magnetic north unless a session gives a heading offset, see
//!   [`crate::compass`]). Gravity is `−9.81 ĵ` m/s², so an accelerometer at rest reads
//!   specific force `+9.81` along world +y.
//! - **Segment** (waist, chest, upper arm, forearm, hand, bat): fixed to the bone; in the
//!   anatomical neutral pose (standing, facing +z, arms hanging, palms forward) every
//!   segment frame is parallel to the world: x to the athlete's left (lateral for the
//!   left side, medial for the right), y along the long axis toward proximal/up, z
//!   anterior. The ISB recommendations use X anterior, Y proximal, Z to the right;
//!   [`isb_from_segment`] converts.
//! - **Node**: the sensor board's axes, gyro channels pitch/roll/yaw about node x/y/z
//!   and accelerometer x/y/z along them. How a node sits on its segment is calibration
//!   data (a node-to-segment quaternion), never a hard-coded mapping.
//!
//! Every orientation is the rotation from the frame it is attached to into the world,
//! so `q_segment = q_node * q_segment_to_node` style compositions read right to left.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY_M_S2: f64 = 9.806_65;

/// World up (+y): the direction of the specific force an accelerometer at rest reads.
pub fn up() -> Vector3<f64> {
    Vector3::y()
}

/// World forward (+z).
pub fn forward() -> Vector3<f64> {
    Vector3::z()
}

/// The athlete's left (+x).
pub fn left() -> Vector3<f64> {
    Vector3::x()
}

/// Gravitational acceleration in the world frame, m/s² (`−g ĵ`).
pub fn gravity_world_m_s2() -> Vector3<f64> {
    Vector3::new(0.0, -STANDARD_GRAVITY_M_S2, 0.0)
}

/// The rotation whose matrix turns segment coordinates into ISB coordinates
/// (X anterior = segment z, Y proximal = segment y, Z right = segment −x).
/// With `r` this rotation, an ISB-frame orientation is `r · q_segment · r⁻¹`
/// when both the body and the world axes are to be read the ISB way.
pub fn isb_from_segment() -> UnitQuaternion<f64> {
    #[rustfmt::skip]
    let m = Matrix3::new(
        0.0, 0.0, 1.0,
        0.0, 1.0, 0.0,
        -1.0, 0.0, 0.0,
    );
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// A node's measured mounting as the skeleton's `segment_to_node` (segment
/// frame to node frame): the nodes' axes as worn are the segment's ISB axes
/// (X anterior, Y proximal, Z right), then the node's mounting `isb_to_node`
/// (the inverse of the alignment's `segment_from_node`, which is measured in
/// ISB axes). The one place this frame change is composed.
pub fn segment_to_node(isb_to_node: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    isb_to_node * isb_from_segment()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_is_right_handed() {
        assert_eq!(left().cross(&up()), forward());
    }

    #[test]
    fn isb_axes() {
        let r = isb_from_segment();
        assert!(
            (r * forward() - Vector3::x()).norm() < 1e-15,
            "anterior is ISB X"
        );
        assert!(
            (r * up() - Vector3::y()).norm() < 1e-15,
            "proximal is ISB Y"
        );
        assert!(
            (r * -left() - Vector3::z()).norm() < 1e-15,
            "right is ISB Z"
        );
    }

    #[test]
    fn gravity_points_down() {
        assert!(gravity_world_m_s2().dot(&up()) < 0.0);
    }
}
