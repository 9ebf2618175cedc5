//! Orientation from gravity and a heading reference at rest: the filter's first
//! estimate and the initial orientation of a framed gesture.

use inkine_frames::{CompassFrame, Orientation, world};
use nalgebra::{UnitQuaternion, Vector3};

/// What fixes the heading of an orientation at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeadingInput {
    /// The raw magnetic field in node axes (any unit).
    Magnetometer(Vector3<f64>),
    /// The node-to-world orientation an HMC6343 reading describes
    /// ([`inkine_frames::CompassFrame::to_orientation`], or calib's stream). Only its
    /// heading is used here: the tilt comes from the node's own, better, accelerometer.
    Compass(Orientation),
}

/// The smallest world rotation taking the unit vector `from` onto `to`; the identity
/// when either is zero, a half turn about a perpendicular axis when they are opposite.
pub fn shortest_arc(from: &Vector3<f64>, to: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(from, to).unwrap_or_else(|| {
        if from.dot(to) < 0.0 {
            let perp = from.cross(&Vector3::x());
            let perp = if perp.norm() > 1e-6 {
                perp
            } else {
                from.cross(&Vector3::z())
            };
            UnitQuaternion::from_scaled_axis(perp.normalize() * core::f64::consts::PI)
        } else {
            UnitQuaternion::identity()
        }
    })
}

/// The heading error about world up (rad) that a heading input shows for orientation
/// `q`: rotating `q` by this about +y makes it agree with the reference. `None` when
/// the reference has no horizontal component.
pub fn heading_residual(
    q: &Orientation,
    heading: &HeadingInput,
    compass_frame: &CompassFrame,
) -> Option<f64> {
    let up = world::up();
    let north = compass_frame.north_world();
    match heading {
        HeadingInput::Magnetometer(m_node) => {
            let m = q * m_node;
            let m_h = m - up * m.dot(&up);
            if m_h.norm() < 1e-9 * m.norm().max(1e-300) || !m_h.iter().all(|v| v.is_finite()) {
                return None;
            }
            Some(m_h.cross(&north).dot(&up).atan2(m_h.dot(&north)))
        }
        HeadingInput::Compass(qc) => {
            // Compare the azimuths of node forward (or node up, when forward is
            // vertical) under the compass orientation and under q.
            let axis = if (qc * Vector3::z()).dot(&up).abs() < 0.9 {
                Vector3::z()
            } else {
                Vector3::y()
            };
            let a = q * axis;
            let b = qc * axis;
            let a_h = a - up * a.dot(&up);
            let b_h = b - up * b.dot(&up);
            if a_h.norm() < 1e-6 || b_h.norm() < 1e-6 {
                return None;
            }
            Some(a_h.cross(&b_h).dot(&up).atan2(a_h.dot(&b_h)))
        }
    }
}

/// The node-to-world orientation of a node at rest: tilt from the mean specific force
/// (which points up at rest), heading from the reference, or heading such that node
/// forward stays in its shortest-arc position when there is none.
///
/// Returns `None` if the specific force is zero or not finite.
pub fn orientation_at_rest(
    mean_specific_force_node_m_s2: &Vector3<f64>,
    heading: Option<&HeadingInput>,
    compass_frame: &CompassFrame,
) -> Option<Orientation> {
    let f = mean_specific_force_node_m_s2;
    if !(f.iter().all(|v| v.is_finite()) && f.norm() > 1e-6) {
        return None;
    }
    let tilt = shortest_arc(&f.normalize(), &world::up());
    let Some(h) = heading else {
        return Some(tilt);
    };
    let psi = heading_residual(&tilt, h, compass_frame).unwrap_or(0.0);
    Some(UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), psi) * tilt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::orientation::tests_support::any_orientation;
    use inkine_frames::angle_between;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn gravity_and_magnetometer_recover_any_orientation(
            q in any_orientation(), dip in -1.2f64..1.2, north in -3.0f64..3.0
        ) {
            let cf = CompassFrame::with_north_azimuth(north);
            let field_world = (cf.north_world() * dip.cos() - world::up() * dip.sin()) * 48.0;
            let f_node = q.inverse() * (world::up() * 9.81);
            let m_node = q.inverse() * field_world;
            let est = orientation_at_rest(&f_node, Some(&HeadingInput::Magnetometer(m_node)), &cf).unwrap();
            prop_assert!(angle_between(&est, &q) < 1e-9);
        }

        #[test]
        fn gravity_and_compass_recover_any_orientation(q in any_orientation()) {
            let cf = CompassFrame::default();
            let hpr = cf.to_heading_pitch_roll(&q);
            prop_assume!(hpr.pitch_rad.abs() < 1.5);
            let f_node = q.inverse() * (world::up() * 9.81);
            let est = orientation_at_rest(&f_node, Some(&HeadingInput::Compass(cf.to_orientation(&hpr))), &cf).unwrap();
            prop_assert!(angle_between(&est, &q) < 1e-7);
        }

        #[test]
        fn gravity_alone_recovers_tilt(q in any_orientation()) {
            let f_node = q.inverse() * (world::up() * 9.81);
            let est = orientation_at_rest(&f_node, None, &CompassFrame::default()).unwrap();
            prop_assert!(((est * f_node).normalize() - world::up()).norm() < 1e-9);
        }
    }

    #[test]
    fn refuses_free_fall_and_garbage() {
        let cf = CompassFrame::default();
        assert!(orientation_at_rest(&Vector3::zeros(), None, &cf).is_none());
        assert!(orientation_at_rest(&Vector3::new(f64::NAN, 9.8, 0.0), None, &cf).is_none());
        // Upside down still works (opposite vectors).
        let q = orientation_at_rest(&Vector3::new(0.0, -9.81, 0.0), None, &cf).unwrap();
        assert!(((q * Vector3::new(0.0, -1.0, 0.0)) - world::up()).norm() < 1e-9);
    }
}
