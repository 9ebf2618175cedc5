//! Joint angles from segment orientations, in the conventions of the simulator's truth
//! (ISB, Wu et al. 2005, and the clinical pitching angles), computed independently.
//!
//! Segment orientations here follow `inkine-frames` (x left, y proximal, z anterior);
//! ISB axes are X anterior, Y proximal, Z right, so a relative rotation R between two
//! segments reads `Q R Qᵀ` in ISB axes with `Q` = [`inkine_frames::world::isb_from_segment`].
//! Sequences are intrinsic, distal relative to proximal:
//! - trunk (chest in waist), elbow (forearm in upper arm), wrist (hand in forearm):
//!   Cardan Z–X′–Y″ (flexion, ab/adduction or carrying/deviation, axial rotation);
//! - shoulder (humerus in chest): proper Euler Y–X′–Y″ (plane of elevation, elevation
//!   with β in [0, π], axial rotation);
//! - clinical: shoulder external rotation (0 with the forearm forward when the arm is
//!   abducted, 90° forearm up, layback beyond; in (−90°, 270°]), abduction (humerus from
//!   the chest's down axis), horizontal abduction (0 humerus lateral, + backward) and
//!   elbow flexion.
//!
//! Angles are for a right arm; a left arm is mirrored (ISB Z → −Z) first, so that equal
//! numbers mean equal anatomical motion.

use core::f64::consts::{FRAC_PI_2, PI, TAU};

use inkine_frames::Orientation;
use nalgebra::{Matrix3, Vector3};

use crate::kinetics::FusionOutput;
use crate::skeleton::{Handedness, SegmentKind, Skeleton};

/// Angles of one instant, rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointAngles {
    /// Chest relative to waist, Z–X–Y.
    pub trunk_zxy_rad: [f64; 3],
    /// Humerus relative to chest, Y–X–Y.
    pub shoulder_yxy_rad: [f64; 3],
    /// Forearm relative to humerus, Z–X–Y.
    pub elbow_zxy_rad: [f64; 3],
    /// Hand relative to forearm, Z–X–Y.
    pub wrist_zxy_rad: [f64; 3],
    /// Clinical shoulder external rotation.
    pub shoulder_external_rotation_rad: f64,
    /// Clinical shoulder abduction.
    pub shoulder_abduction_rad: f64,
    /// Clinical horizontal abduction.
    pub shoulder_horizontal_abduction_rad: f64,
    /// Elbow flexion (0 straight).
    pub elbow_flexion_rad: f64,
}

/// Wraps an angle into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let x = (a + PI).rem_euclid(TAU) - PI;
    if x == -PI { PI } else { x }
}

fn rot(axis: usize, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    match axis {
        0 => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

/// The matrix of an intrinsic Z–X′–Y″ sequence: R = R_z(a)·R_x(b)·R_y(c).
pub fn from_zxy(a: [f64; 3]) -> Matrix3<f64> {
    rot(2, a[0]) * rot(0, a[1]) * rot(1, a[2])
}

/// The matrix of an intrinsic Y–X′–Y″ sequence: R = R_y(a)·R_x(b)·R_y(c).
pub fn from_yxy(a: [f64; 3]) -> Matrix3<f64> {
    rot(1, a[0]) * rot(0, a[1]) * rot(1, a[2])
}

/// Z–X′–Y″ Cardan angles of R (b in [−π/2, π/2]); at gimbal lock the third is 0.
pub fn zxy(r: &Matrix3<f64>) -> [f64; 3] {
    // R = Rz(a) Rx(b) Ry(c): r21 = sin b, r01 = −sin a cos b, r11 = cos a cos b,
    // r20 = −cos b sin c, r22 = cos b cos c.
    let b = r[(2, 1)].clamp(-1.0, 1.0).asin();
    if b.cos() < 1e-9 {
        // Only a + c (or a − c) is defined.
        return [r[(1, 0)].atan2(r[(0, 0)]), b, 0.0];
    }
    [
        (-r[(0, 1)]).atan2(r[(1, 1)]),
        b,
        (-r[(2, 0)]).atan2(r[(2, 2)]),
    ]
}

/// Y–X′–Y″ proper Euler angles of R (b in [0, π]); at gimbal lock the third is 0.
pub fn yxy(r: &Matrix3<f64>) -> [f64; 3] {
    // R = Ry(a) Rx(b) Ry(c): r11 = cos b, r01 = sin a sin b, r21 = cos a sin b,
    // r10 = sin b sin c, r12 = −sin b cos c.
    let b = r[(1, 1)].clamp(-1.0, 1.0).acos();
    if b.sin() < 1e-9 {
        // R = Ry(a ± c) (·Rx(π)): report it all as a.
        return [r[(0, 2)].atan2(r[(0, 0)]), b, 0.0];
    }
    [r[(0, 1)].atan2(r[(2, 1)]), b, r[(1, 0)].atan2(-r[(1, 2)])]
}

/// Clinical (external rotation, abduction, horizontal abduction) of a humerus-in-chest
/// rotation given in ISB axes (right arm).
pub fn clinical_shoulder(r_isb: &Matrix3<f64>) -> (f64, f64, f64) {
    let down = -Vector3::y();
    let d = r_isb * down;
    let abduction = d.dot(&down).clamp(-1.0, 1.0).acos();
    let horizontal = (-d.x).atan2(d.z);
    let reference = Vector3::x() - d * d.x;
    let external = if reference.norm() < 1e-9 {
        0.0
    } else {
        let r0 = reference.normalize();
        let up = d.cross(&r0);
        let x_h = r_isb * Vector3::x();
        let mut er = x_h.dot(&up).atan2(x_h.dot(&r0));
        if er <= -FRAC_PI_2 {
            er += TAU;
        }
        er
    };
    (external, abduction, horizontal)
}

/// The relative rotation of `distal` in `proximal`, in ISB axes, mirrored for a left arm.
pub fn relative_isb(
    proximal: &Orientation,
    distal: &Orientation,
    handedness: Handedness,
) -> Matrix3<f64> {
    let q = inkine_frames::world::isb_from_segment()
        .to_rotation_matrix()
        .into_inner();
    let rel = (proximal.inverse() * distal)
        .to_rotation_matrix()
        .into_inner();
    let r = q * rel * q.transpose();
    match handedness {
        Handedness::Right => r,
        Handedness::Left => {
            let s = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
            s * r * s
        }
    }
}

/// Angles of one instant from the chain's segment orientations (chain order of
/// `skeleton`); missing segments leave their angles at 0.
pub fn joint_angles(
    skeleton: &Skeleton,
    orientations: &[Orientation],
    handedness: Handedness,
) -> JointAngles {
    let get = |k: SegmentKind| skeleton.index_of(k).and_then(|i| orientations.get(i));
    let pair = |a: SegmentKind, b: SegmentKind| match (get(a), get(b)) {
        (Some(p), Some(d)) => Some(relative_isb(p, d, handedness)),
        _ => None,
    };
    let mut out = JointAngles::default();
    if let Some(r) = pair(SegmentKind::Waist, SegmentKind::Chest) {
        out.trunk_zxy_rad = zxy(&r);
    }
    if let Some(r) = pair(SegmentKind::Chest, SegmentKind::UpperArm) {
        out.shoulder_yxy_rad = yxy(&r);
        let (er, abd, hab) = clinical_shoulder(&r);
        out.shoulder_external_rotation_rad = er;
        out.shoulder_abduction_rad = abd;
        out.shoulder_horizontal_abduction_rad = hab;
    }
    if let Some(r) = pair(SegmentKind::UpperArm, SegmentKind::Forearm) {
        out.elbow_zxy_rad = zxy(&r);
        out.elbow_flexion_rad = out.elbow_zxy_rad[0];
    }
    if let Some(r) = pair(SegmentKind::Forearm, SegmentKind::Hand) {
        out.wrist_zxy_rad = zxy(&r);
    }
    out
}

/// The member of `angle_rad + n·2π` nearest `previous_rad`: the branch that keeps a
/// series continuous.
pub fn nearest_branch(angle_rad: f64, previous_rad: f64) -> f64 {
    previous_rad + wrap_pi(angle_rad - previous_rad)
}

/// Makes a series of angles continuous in place: every sample after the first takes
/// the branch nearest its predecessor, so that a rotation through the edge of the
/// principal range (the clinical external rotation's −90°, a Cardan angle's ±180°)
/// neither jumps by 2π nor shows as a spurious rate. The first sample keeps its range.
pub fn unwrap_series(angles_rad: &mut [f64]) {
    for k in 1..angles_rad.len() {
        angles_rad[k] = nearest_branch(angles_rad[k], angles_rad[k - 1]);
    }
}

/// Abduction differences below this are ties when the unwrap's anchor is chosen, rad.
const ABDUCTION_TIE_RAD: f64 = 1e-9;

/// Angles at every sample of a fused gesture. Per instant they are those of
/// [`joint_angles`]; over the series the clinical shoulder external rotation is made
/// continuous ([`unwrap_series`]): it is the angle pitchers' rates are taken from, and
/// an internal rotation past −90° (or a layback past 270°) would otherwise wrap by 360°.
pub fn angle_series(
    skeleton: &Skeleton,
    output: &FusionOutput,
    handedness: Handedness,
) -> Vec<JointAngles> {
    let mut q = Vec::with_capacity(output.segments.len());
    let mut out: Vec<JointAngles> = (0..output.len())
        .map(|k| {
            q.clear();
            q.extend(output.segments.iter().map(|s| {
                s.orientation
                    .get(k)
                    .copied()
                    .unwrap_or_else(Orientation::identity)
            }));
            joint_angles(skeleton, &q, handedness)
        })
        .collect();
    // Unwrap outward from the most abducted sample: with the arm hanging (abduction
    // near 0) the rotation about the humerus is ill-defined and its noise would
    // otherwise carry whole turns into the throw; at the arm's highest it is well
    // defined and keeps its principal value.
    // (The first of equally abducted samples, so that a series at constant abduction
    // keeps the branch it starts on.)
    let anchor = out
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(best, best_abd), (k, a)| {
            if a.shoulder_abduction_rad > best_abd + ABDUCTION_TIE_RAD {
                (k, a.shoulder_abduction_rad)
            } else {
                (best, best_abd)
            }
        })
        .0;
    for k in anchor + 1..out.len() {
        let previous = out[k - 1].shoulder_external_rotation_rad;
        let a = &mut out[k].shoulder_external_rotation_rad;
        *a = nearest_branch(*a, previous);
    }
    for k in (0..anchor).rev() {
        let next = out[k + 1].shoulder_external_rotation_rad;
        let a = &mut out[k].shoulder_external_rotation_rad;
        *a = nearest_branch(*a, next);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn zxy_round_trips(a in -3.1f64..3.1, b in -1.5f64..1.5, c in -3.1f64..3.1) {
            let back = zxy(&from_zxy([a, b, c]));
            prop_assert!((from_zxy(back) - from_zxy([a, b, c])).norm() < 1e-9);
            prop_assert!((back[1] - b).abs() < 1e-9);
        }

        #[test]
        fn yxy_round_trips(a in -3.1f64..3.1, b in 0.01f64..3.13, c in -3.1f64..3.1) {
            let back = yxy(&from_yxy([a, b, c]));
            prop_assert!((from_yxy(back) - from_yxy([a, b, c])).norm() < 1e-9);
            prop_assert!((wrap_pi(back[0] - a)).abs() < 1e-7 && (wrap_pi(back[2] - c)).abs() < 1e-7);
        }
    }

    #[test]
    fn elbow_flexion_is_positive_forward() {
        let s = Skeleton::pitcher(&Default::default(), Default::default(), &Default::default())
            .unwrap();
        let mut q = vec![Orientation::identity(); s.len()];
        // Forearm and hand turned 90° about the right-pointing axis (−x): forearm forward.
        let flex = Orientation::from_axis_angle(&-Vector3::x_axis(), FRAC_PI_2);
        q[3] = flex;
        q[4] = flex;
        let a = joint_angles(&s, &q, Handedness::Right);
        assert!((a.elbow_flexion_rad - FRAC_PI_2).abs() < 1e-12);
        assert!(a.wrist_zxy_rad.iter().all(|v| v.abs() < 1e-12));
        // Forearm tip points forward (+z).
        assert!(((flex * Vector3::new(0.0, -1.0, 0.0)) - Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn unwrapping_takes_the_nearest_branch() {
        let mut a = [3.0, -3.0, -2.5, 2.9, 0.1];
        unwrap_series(&mut a);
        let expected = [3.0, TAU - 3.0, TAU - 2.5, 2.9, 0.1];
        for (x, e) in a.iter().zip(expected) {
            assert!((x - e).abs() < 1e-12, "{a:?}");
        }
    }

    #[test]
    fn abducted_arm_with_forearm_up_is_90_degrees_external_rotation() {
        // Humerus abducted 90° (pointing right, ISB +Z), forearm... expressed via the
        // humerus X axis pointing up.
        let d = Vector3::z();
        let x_h = Vector3::y();
        let y_h = -d;
        let z_h = x_h.cross(&y_h);
        let r = Matrix3::from_columns(&[x_h, y_h, z_h]);
        let (er, abd, hab) = clinical_shoulder(&r);
        assert!((er - FRAC_PI_2).abs() < 1e-12, "er {er}");
        assert!((abd - FRAC_PI_2).abs() < 1e-12);
        assert!(hab.abs() < 1e-12);
    }
}
