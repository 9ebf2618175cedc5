//! What the kinetics tests (and the ragdoll bench) share: the simulator's segments and
//! nodes in the fusion's names, its frames in the fusion's, and the simulated athlete's
//! own skeleton (anthropometrics and node placements) for the fusion.

use inkine_frames::Orientation;
use inkine_fusion::skeleton::{
    BatModel, Handedness, HeldMass, JointDofs, JointKind, JointLimits, JointModel, NodePlacement,
    RootMount, SegmentKind, SegmentModel, Skeleton,
};
use inkine_sim::body::Segment;
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Session;
use inkine_sim::sensor::NodeId;
use inkine_sim::skeleton::{BALL_MASS_KG, BALL_RADIUS_M};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Segment coordinates → ISB coordinates (`v_isb = Q v_segment`).
pub fn q_isb() -> Matrix3<f64> {
    inkine_frames::world::isb_from_segment()
        .to_rotation_matrix()
        .into_inner()
}

/// The node the simulator puts on a segment.
pub fn node_of(segment: Segment) -> NodeId {
    match segment {
        Segment::Pelvis => NodeId::Waist,
        Segment::Thorax => NodeId::Sternum,
        Segment::UpperArm => NodeId::UpperArm,
        Segment::Forearm => NodeId::Forearm,
        Segment::Hand => NodeId::Hand,
    }
}

/// The fusion's name for a simulator segment.
pub fn kind_of(segment: Segment) -> SegmentKind {
    match segment {
        Segment::Pelvis => SegmentKind::Waist,
        Segment::Thorax => SegmentKind::Chest,
        Segment::UpperArm => SegmentKind::UpperArm,
        Segment::Forearm => SegmentKind::Forearm,
        Segment::Hand => SegmentKind::Hand,
    }
}

/// A rotation matrix as an orientation.
pub fn orientation(m: &Matrix3<f64>) -> Orientation {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m))
}

/// A truth sample's vector.
pub fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// The fusion skeleton with the simulated athlete's own parameters (the athlete's
/// measured anthropometrics, in the fusion's segment frames), the default joint limits
/// (on: the free ragdoll enforces them), a free root (the pitcher strides) and the ball
/// in the hand, or for a swing the fusion's default bat. `aligned` uses each node's
/// true orientation on its segment (after node-to-segment alignment), else the nominal
/// one (node axes along the segment's). A left-handed athlete's segments are mirrored.
pub fn skeleton_of(session: &Session, aligned: bool) -> Skeleton {
    let q = q_isb();
    let model = &session.truth[0].model;
    let body = &model.body;
    let left = model.hand == inkine_sim::skeleton::Handedness::Left;
    // A left-hander's chain is the right-hander's body mirrored across the sagittal
    // plane (the simulator's z), as `inkine_sim::skeleton::athlete_chain` builds it.
    let s = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, if left { -1.0 } else { 1.0 }));
    let segments = Segment::ALL
        .iter()
        .map(|&seg| {
            let p = body.segment(seg);
            let placement = session.node(node_of(seg)).expect("node").placement;
            let n2s = if aligned {
                *placement.node_to_segment.matrix()
            } else {
                Matrix3::identity()
            };
            SegmentModel {
                kind: kind_of(seg),
                length_m: p.length_m,
                mass_kg: p.mass_kg,
                com_m: q.transpose() * s * p.com_m,
                inertia_com_kg_m2: q.transpose() * s * p.inertia_com_kg_m2 * s * q,
                distal_joint_m: q.transpose() * s * p.distal_joint_m,
                node: NodePlacement {
                    position_m: q.transpose() * placement.position_m,
                    segment_to_node: orientation(&(n2s.transpose() * q)),
                },
            }
        })
        .collect();
    let flexion = JointDofs::Hinge {
        axis_segment: -Vector3::x(),
    };
    let joint = |kind, dofs| JointModel {
        kind,
        dofs,
        limits: JointLimits::defaults(kind),
    };
    let hand = body.segment(Segment::Hand);
    let ball_i = 2.0 / 5.0 * BALL_MASS_KG * BALL_RADIUS_M * BALL_RADIUS_M;
    let held = if session.truth[0].kind() == GestureKind::Swing {
        HeldMass::bat(
            &BatModel::default(),
            4,
            hand.length_m,
            if left {
                Handedness::Left
            } else {
                Handedness::Right
            },
        )
    } else {
        HeldMass {
            segment: 4,
            mass_kg: BALL_MASS_KG,
            // the simulator's own grip, in the fusion's frame
            position_m: q.transpose()
                * inkine_sim::skeleton::ball_payload(body, model.hand)
                    .props
                    .com_m,
            inertia_kg_m2: Matrix3::identity() * ball_i,
        }
    };
    Skeleton {
        segments,
        joints: vec![
            joint(JointKind::WaistGround, JointDofs::Ball),
            joint(JointKind::Trunk, JointDofs::Ball),
            joint(JointKind::Shoulder, JointDofs::Ball),
            joint(JointKind::Elbow, JointDofs::Ball),
            joint(JointKind::Wrist, flexion),
        ],
        ground_pivot_world_m: Vector3::new(0.0, body.hip_height_m, 0.0),
        gravity_world_m_s2: model.gravity_m_s2,
        held: Some(held),
        root: RootMount::Free,
    }
}
