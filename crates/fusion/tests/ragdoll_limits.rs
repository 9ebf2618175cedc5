//! The free ragdoll's joints and limits regularise impossible data: an elbow driven
//! past full extension stops at its limit, an arm driven past the shoulder's twist
//! range stops there, a hinge wrist does not follow an off-axis gyro, and with the
//! limits switched off the same data go through. And the default limits, as Rapier
//! measures them, hold every pose of the simulator's pitch, swing and arm roll.

use core::f64::consts::FRAC_PI_2;

use inkine_frames::Orientation;
use inkine_fusion::angles::joint_angles;
use inkine_fusion::kinetics::{GestureInput, NodeStream};
use inkine_fusion::ragdoll::{Ragdoll, RagdollSettings, rapier_joint};
use inkine_fusion::skeleton::{
    Anthropometrics, BodyTable, Handedness, JointKind, SegmentKind, SessionPlacement, Skeleton,
};
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use inkine_sim::sensor::SensorErrors;
use nalgebra::{UnitQuaternion, Vector3};
use rapier3d_f64::prelude::JointAxesMask;

const DT: f64 = 1e-3;

/// The default pitcher, every default limit on.
fn skeleton() -> Skeleton {
    Skeleton::pitcher(
        &Anthropometrics::default(),
        BodyTable::DeLeva,
        &SessionPlacement::default(),
    )
    .expect("valid")
}

/// Rapier's limited angles of one joint (as its solver measures them) at a relative
/// rotation `rel` of the distal segment in the proximal one, with their ranges:
/// (angle, min, max) per limited angular axis.
fn rapier_angles(
    s: &Skeleton,
    joint: JointKind,
    rel: &UnitQuaternion<f64>,
) -> Vec<(f64, f64, f64)> {
    let j = s.joint_index(joint).expect("joint");
    let g = rapier_joint(&s.joints[j], &Vector3::zeros());
    let (f1, f2) = (g.local_frame1.rotation, g.local_frame2.rotation);
    let r = rapier3d_f64::math::Rotation::from_xyzw(rel.i, rel.j, rel.k, rel.w);
    let mut q = f1.inverse() * r * f2;
    if q.w < 0.0 {
        q = -q;
    }
    let v = [q.x, q.y, q.z];
    let axes = [
        JointAxesMask::ANG_X,
        JointAxesMask::ANG_Y,
        JointAxesMask::ANG_Z,
    ];
    (0..3)
        .filter(|&i| g.limit_axes.contains(axes[i]))
        .map(|i| {
            let l = &g.limits[3 + i];
            (2.0 * v[i].atan2(q.w), l.min, l.max)
        })
        .collect()
}

/// The smallest margin of every shoulder and elbow pose of a simulated gesture to the
/// skeleton's Rapier limits; panics at a pose outside them.
fn smallest_margin(s: &Skeleton, kind: GestureKind, hand: Handedness) -> f64 {
    let iso = inkine_frames::world::isb_from_segment();
    let sim_hand = match hand {
        Handedness::Right => inkine_sim::skeleton::Handedness::Right,
        Handedness::Left => inkine_sim::skeleton::Handedness::Left,
    };
    let session = Scenario {
        gestures: vec![kind],
        hand: sim_hand,
        errors: SensorErrors::none(),
        lead_in_s: 0.5,
        rest_s: 0.5,
        ..Scenario::default()
    }
    .build();
    let truth = &session.truth[0];
    let (t0, t1) = truth.span_s();
    let mut worst: f64 = f64::INFINITY;
    let mut t = t0;
    while t < t1 {
        let sample = truth.at(t);
        let q =
            |i: usize| inkine_frames::from_wxyz(sample.segments[i].quat_wxyz).expect("unit") * iso;
        for (joint, p, d) in [(JointKind::Shoulder, 1, 2), (JointKind::Elbow, 2, 3)] {
            let rel = q(p).inverse() * q(d);
            for (a, lo, hi) in rapier_angles(s, joint, &rel) {
                worst = worst.min(a - lo).min(hi - a);
                assert!(
                    a >= lo && a <= hi,
                    "{hand:?} {kind:?} at {t:.3} s: {joint:?} angle {:.1}° outside [{:.1}°, {:.1}°]",
                    a.to_degrees(),
                    lo.to_degrees(),
                    hi.to_degrees()
                );
            }
        }
        t += 0.002;
    }
    worst
}

#[test]
fn default_limits_hold_every_simulated_pose() {
    for hand in [Handedness::Right, Handedness::Left] {
        let s = Skeleton::pitcher(
            &Anthropometrics {
                handedness: hand,
                ..Anthropometrics::default()
            },
            BodyTable::DeLeva,
            &SessionPlacement::default(),
        )
        .expect("valid");
        for kind in [GestureKind::Pitch, GestureKind::Swing, GestureKind::ArmRoll] {
            let worst = smallest_margin(&s, kind, hand);
            eprintln!(
                "{hand:?} {kind:?}: smallest margin to a limit {:.2}°",
                worst.to_degrees()
            );
        }
    }
    let s = skeleton();
    // The thesis' own shoulder ranges about the hanging arm exclude the hanging arm.
    let mut thesis = s.clone();
    let sh = thesis.joint_index(JointKind::Shoulder).expect("shoulder");
    thesis.joints[sh].limits = inkine_fusion::skeleton::JointLimits::thesis(JointKind::Shoulder);
    let outside = rapier_angles(&thesis, JointKind::Shoulder, &UnitQuaternion::identity())
        .iter()
        .any(|(a, lo, hi)| a < lo || a > hi);
    assert!(outside);
}

/// Everything at rest in the neutral pose except the segments from `first_moving` on,
/// whose gyros read `omega_node` for `n` samples; accelerometers read gravity only.
fn input(s: &Skeleton, first_moving: usize, omega_node: Vector3<f64>, n: usize) -> GestureInput {
    let rest = -s.gravity_world_m_s2;
    let nodes = (0..s.len())
        .map(|i| NodeStream {
            specific_force_node_m_s2: vec![rest; n],
            omega_node_rad_s: vec![
                if i >= first_moving {
                    omega_node
                } else {
                    Vector3::zeros()
                };
                n
            ],
            orientation: vec![Orientation::identity(); n],
        })
        .collect();
    GestureInput {
        sample_period_s: DT,
        nodes,
        correction_samples: vec![0],
        release_sample: None,
    }
}

fn final_angles(s: &Skeleton, input: &GestureInput) -> inkine_fusion::angles::JointAngles {
    let mut ragdoll = Ragdoll::new(s.clone(), RagdollSettings::default(), DT).expect("builds");
    ragdoll.fuse(input).expect("fuses");
    joint_angles(s, &ragdoll.orientations(), Handedness::Right)
}

#[test]
fn elbow_stops_at_full_extension() {
    let s = skeleton();
    let elbow = s.index_of(SegmentKind::Forearm).expect("forearm");
    // Forearm and hand turning about +x: extension for a right arm, 5 rad/s for 0.3 s.
    let data = input(&s, elbow, Vector3::new(5.0, 0.0, 0.0), 300);
    let limited = final_angles(&s, &data);
    assert!(
        limited.elbow_flexion_rad > -0.05,
        "hyperextended to {:.1}°",
        limited.elbow_flexion_rad.to_degrees()
    );
    let mut free = s.clone();
    free.set_limits_enabled(false);
    let unlimited = final_angles(&free, &data);
    assert!(
        unlimited.elbow_flexion_rad < -1.2,
        "without limits it extends to {:.1}°",
        unlimited.elbow_flexion_rad.to_degrees()
    );
}

#[test]
fn hinge_wrist_ignores_an_off_axis_gyro() {
    let s = skeleton();
    let hand = s.index_of(SegmentKind::Hand).expect("hand");
    // The hand's gyro says it twists about its long axis (which the hinge forbids).
    let data = input(&s, hand, Vector3::new(0.0, 3.0, 0.0), 200);
    let a = final_angles(&s, &data);
    let off_axis = a.wrist_zxy_rad[1].abs().max(a.wrist_zxy_rad[2].abs());
    assert!(
        off_axis < 1f64.to_radians(),
        "wrist twisted {:.2}°",
        off_axis.to_degrees()
    );
    assert!(a.wrist_zxy_rad[0].abs() < FRAC_PI_2);
}

#[test]
fn shoulder_stops_at_its_twist_limit() {
    let s = skeleton();
    let arm = s.index_of(SegmentKind::UpperArm).expect("upper arm");
    // The whole arm turning about its long axis (node +y, up the humerus) at 10 rad/s
    // for 0.25 s: 143° of axial rotation from the hanging arm.
    let data = input(&s, arm, Vector3::new(0.0, 10.0, 0.0), 250);
    let humerus_in_chest = |run: &Skeleton| {
        let mut ragdoll =
            Ragdoll::new(run.clone(), RagdollSettings::default(), DT).expect("builds");
        ragdoll.fuse(&data).expect("fuses");
        let q = ragdoll.orientations();
        q[arm - 1].inverse() * q[arm]
    };
    let limited = rapier_angles(&s, JointKind::Shoulder, &humerus_in_chest(&s));
    let mut open = s.clone();
    open.set_limits_enabled(false);
    let free = rapier_angles(&s, JointKind::Shoulder, &humerus_in_chest(&open));
    eprintln!("limited {limited:?}, free {free:?}");
    for (a, lo, hi) in &limited {
        assert!(
            *a >= lo - 0.02 && *a <= hi + 0.02,
            "angle {:.1}° outside [{:.1}°, {:.1}°]",
            a.to_degrees(),
            lo.to_degrees(),
            hi.to_degrees()
        );
    }
    assert!(
        free.iter()
            .any(|(a, lo, hi)| *a < lo - 0.3 || *a > hi + 0.3),
        "without limits the arm turns on: {free:?}"
    );
}
