//! The free ragdoll's joints and limits regularise impossible data: an elbow driven
//! past full extension stops at its limit, a hinge wrist does not follow an off-axis
//! gyro, and with the limits switched off the same data go through.

use core::f64::consts::FRAC_PI_2;

use inkine_frames::Orientation;
use inkine_fusion::angles::joint_angles;
use inkine_fusion::kinetics::{GestureInput, NodeStream};
use inkine_fusion::ragdoll::{Ragdoll, RagdollSettings};
use inkine_fusion::skeleton::{
    Anthropometrics, BodyTable, Handedness, JointKind, SessionPlacement, Skeleton,
};
use nalgebra::Vector3;

const DT: f64 = 1e-3;

fn skeleton() -> Skeleton {
    let mut s = Skeleton::pitcher(
        &Anthropometrics::default(),
        BodyTable::DeLeva,
        &SessionPlacement::default(),
    )
    .expect("valid");
    // The thesis' shoulder cone excludes the hanging arm of this start pose.
    let shoulder = s.joint_index(JointKind::Shoulder).expect("shoulder");
    s.joints[shoulder].limits.enabled = false;
    s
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
    let elbow = s
        .index_of(inkine_fusion::skeleton::SegmentKind::Forearm)
        .expect("forearm");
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
    let hand = s
        .index_of(inkine_fusion::skeleton::SegmentKind::Hand)
        .expect("hand");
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
