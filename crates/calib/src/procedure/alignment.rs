//! Node-to-segment alignment (thesis 5.4.1, proposed there and never
//! built): while the athlete holds a pose in which each segment's
//! orientation is known (arm hanging flat against a wall, or lying with the
//! hands flat on the floor), each node's orientation in the world follows
//! from gravity and the compass heading, and the rotation between the two
//! is the node's placement offset.
//!
//! Tilt comes from the calibrated low-range accelerometer (at rest it
//! measures the specific force +g·up), which is finer than the compass's
//! own tilt; the heading comes from the compass: the TRIAD construction
//! keeps the accelerometer's up direction exactly and takes the azimuth of
//! the node axis most nearly horizontal from the compass orientation.

use super::samples::check_spread;
use crate::error::FitError;
use crate::merge::RangeSource;
use crate::stream::StreamSample;
use inkine_frames::{Orientation, angle_between, closest_sign, world};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// What an alignment pose must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignmentSettings {
    /// Fewest 1 kHz samples in the pose.
    pub min_samples: usize,
    /// Fewest compass readings in the pose.
    pub min_compass: usize,
    /// Largest standard deviation of each specific-force axis, m/s².
    pub max_force_sigma_m_s2: f64,
    /// Largest mean angular rate, rad/s.
    pub max_rate_rad_s: f64,
    /// Largest relative difference between |mean specific force| and g.
    pub max_gravity_error: f64,
    /// Largest angle of any compass reading from their mean, rad.
    pub max_compass_spread_rad: f64,
    /// Gravity, m/s².
    pub gravity_m_s2: f64,
}

impl Default for AlignmentSettings {
    fn default() -> Self {
        Self {
            min_samples: 500,
            min_compass: 3,
            max_force_sigma_m_s2: 0.3,
            max_rate_rad_s: 0.05,
            max_gravity_error: 0.05,
            max_compass_spread_rad: 3f64.to_radians(),
            gravity_m_s2: world::STANDARD_GRAVITY_M_S2,
        }
    }
}

/// A node's measured placement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// Rotation taking node-frame vectors into the segment frame: store it
    /// as `Mounting::measured_segment_from_node`.
    pub segment_from_node: Orientation,
    /// The node's orientation during the pose (node-to-world).
    pub world_from_node: Orientation,
    /// Angle between the accelerometer's up and the compass's up, rad: how
    /// far the compass's own tilt disagreed.
    pub tilt_disagreement_rad: f64,
    /// Largest angle of a compass reading from their mean, rad.
    pub compass_spread_rad: f64,
    /// Samples averaged.
    pub samples: usize,
}

/// The node's placement from a static pose: `samples` is the node's
/// stream during the pose, `world_from_segment` the segment's known
/// orientation (segment-to-world).
pub fn align_node(
    what: &str,
    samples: &[StreamSample],
    world_from_segment: &Orientation,
    settings: &AlignmentSettings,
) -> Result<Alignment, FitError> {
    if samples.len() < settings.min_samples.max(2) {
        return Err(FitError::TooFewPoints {
            what: format!("{what} (samples)"),
            count: samples.len(),
            needed: settings.min_samples.max(2),
        });
    }
    let saturated = samples.iter().filter(|s| s.flags.any_saturated()).count();
    if saturated > 0 {
        return Err(FitError::Saturated {
            what: what.to_owned(),
            count: saturated,
            total: samples.len(),
        });
    }
    let off_low = samples
        .iter()
        .filter(|s| s.flags.acc.iter().any(|f| f.source != RangeSource::Low))
        .count();
    if off_low * 10 > samples.len() {
        return Err(FitError::NotStatic {
            what: format!("{what} (accelerometer beyond the low range or missing)"),
            spread: off_low as f64 / samples.len() as f64,
            limit: 0.1,
            unit: "of samples",
        });
    }
    if samples.iter().any(|s| {
        !s.specific_force_m_s2
            .iter()
            .chain(s.angular_rate_rad_s.iter())
            .all(|v| v.is_finite())
    }) {
        return Err(FitError::NonFinite {
            what: what.to_owned(),
        });
    }
    let n = samples.len() as f64;
    let mean_f: Vector3<f64> = samples
        .iter()
        .map(|s| s.specific_force_m_s2)
        .sum::<Vector3<f64>>()
        / n;
    let sigma_f = samples
        .iter()
        .map(|s| (s.specific_force_m_s2 - mean_f).map(|d| d * d))
        .sum::<Vector3<f64>>()
        .map(|v| (v / n).sqrt())
        .max();
    check_spread(
        what,
        "specific force",
        sigma_f,
        settings.max_force_sigma_m_s2,
        "m/s²",
    )?;
    let mean_w: Vector3<f64> = samples
        .iter()
        .map(|s| s.angular_rate_rad_s)
        .sum::<Vector3<f64>>()
        / n;
    check_spread(
        what,
        "angular rate",
        mean_w.norm(),
        settings.max_rate_rad_s,
        "rad/s",
    )?;
    let g_err = (mean_f.norm() / settings.gravity_m_s2 - 1.0).abs();
    check_spread(
        what,
        "|specific force| is not g",
        g_err,
        settings.max_gravity_error,
        "relative",
    )?;

    let compass: Vec<Orientation> = samples
        .iter()
        .filter_map(|s| s.compass_orientation)
        .collect();
    if compass.len() < settings.min_compass.max(1) {
        return Err(FitError::TooFewPoints {
            what: format!("{what} (compass readings)"),
            count: compass.len(),
            needed: settings.min_compass.max(1),
        });
    }
    let reference = compass[0];
    let sum = compass
        .iter()
        .map(|q| closest_sign(q, &reference).into_inner().coords)
        .sum::<nalgebra::Vector4<f64>>();
    let q_compass = UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(sum));
    let spread = compass
        .iter()
        .map(|q| angle_between(q, &q_compass))
        .fold(0.0_f64, f64::max);
    if spread > settings.max_compass_spread_rad {
        return Err(FitError::NotStatic {
            what: format!("{what} (compass readings)"),
            spread: spread.to_degrees(),
            limit: settings.max_compass_spread_rad.to_degrees(),
            unit: "°",
        });
    }

    let up_node = mean_f.normalize();
    // The node axis least aligned with up carries the heading best.
    let axis = (0..3)
        .min_by(|&a, &b| up_node[a].abs().total_cmp(&up_node[b].abs()))
        .unwrap_or(2);
    let h_node = Vector3::ith(axis, 1.0);
    let h_world = q_compass * h_node;
    let triad = |up: Vector3<f64>, h: Vector3<f64>| -> Option<Matrix3<f64>> {
        let t2 = up.cross(&h).try_normalize(1e-9)?;
        let t3 = up.cross(&t2);
        Some(Matrix3::from_columns(&[up, t2, t3]))
    };
    let degenerate = || FitError::Degenerate {
        what: what.to_owned(),
        why: "the compass axis is vertical",
    };
    let node_triad = triad(up_node, h_node).ok_or_else(degenerate)?;
    let world_triad = triad(world::up(), h_world).ok_or_else(degenerate)?;
    let r = world_triad * node_triad.transpose();
    let world_from_node =
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let segment_from_node = world_from_segment.inverse() * world_from_node;
    let compass_up_node = q_compass.inverse() * world::up();
    Ok(Alignment {
        segment_from_node,
        world_from_node,
        tilt_disagreement_rad: compass_up_node.angle(&up_node),
        compass_spread_rad: spread,
        samples: samples.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::SampleFlags;
    use inkine_frames::{CompassFrame, HeadingPitchRoll};

    fn pose(
        world_from_node: &Orientation,
        compass_error: &Orientation,
        n: usize,
    ) -> Vec<StreamSample> {
        let f_node = world_from_node.inverse() * (world::up() * world::STANDARD_GRAVITY_M_S2);
        let frame = CompassFrame::new();
        // What the chip reports, rounded to its 0.1°.
        let hpr = frame.to_heading_pitch_roll(&(compass_error * world_from_node));
        let (h, p, r) = hpr.to_decideg();
        let q_c = frame.to_orientation(&HeadingPitchRoll::from_decideg(h, p, r));
        (0..n)
            .map(|i| StreamSample {
                time_ms: i as u64,
                specific_force_m_s2: f_node
                    + Vector3::new(0.01, -0.02, 0.015) * ((i % 3) as f64 - 1.0),
                angular_rate_rad_s: Vector3::zeros(),
                compass_orientation: (i % 150 == 0).then_some(q_c),
                magnetic_field_node_ut: None,
                flags: SampleFlags::default(),
            })
            .collect()
    }

    #[test]
    fn recovers_a_placement_offset() {
        // The arm hangs: segment frame = world frame (neutral pose).
        let world_from_segment = UnitQuaternion::identity();
        let truth = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
        // The compass's tilt is off by 4° (dynamic residue); heading exact.
        let tilt_err = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 4f64.to_radians());
        let s = pose(&(world_from_segment * truth), &tilt_err, 1000);
        let a = align_node(
            "node 2",
            &s,
            &world_from_segment,
            &AlignmentSettings::default(),
        )
        .unwrap();
        let err = angle_between(&a.segment_from_node, &truth).to_degrees();
        assert!(err < 1.0, "{err}°");
        assert!(a.tilt_disagreement_rad.to_degrees() > 3.0);
    }

    #[test]
    fn moving_pose_is_refused() {
        let truth = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
        let mut s = pose(&truth, &UnitQuaternion::identity(), 1000);
        for x in s.iter_mut().take(500) {
            x.angular_rate_rad_s = Vector3::new(0.0, 0.3, 0.0);
        }
        let e = align_node(
            "node 2",
            &s,
            &UnitQuaternion::identity(),
            &AlignmentSettings::default(),
        )
        .unwrap_err();
        assert!(matches!(e, FitError::NotStatic { .. }), "{e}");
        let e = align_node(
            "node 2",
            &s[..100],
            &UnitQuaternion::identity(),
            &AlignmentSettings::default(),
        )
        .unwrap_err();
        assert!(matches!(e, FitError::TooFewPoints { .. }), "{e}");
    }
}
