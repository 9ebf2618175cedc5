//! The athlete as the fusion models them: the player's skeleton sized from
//! the stored body (measured lengths, else the default pitcher's scaled by
//! height), the session's node sites, the chain order of segments and their
//! nodes, and the one frame change from a node's measured mounting to the
//! skeleton's segment axes (`inkine_frames::world::segment_to_node`).

use crate::error::{PipelineError, Result};
use inkine_fusion::skeleton::{Anthropometrics, BodyTable, Handedness, SegmentKind, Skeleton};
use inkine_store::{NodeFace, NodePlacement, Store};

pub use inkine_fusion::frames::world::segment_to_node;

/// The skeleton segments in chain order, with the store's name for each.
pub const CHAIN: [(SegmentKind, inkine_store::Segment); 5] = [
    (SegmentKind::Waist, inkine_store::Segment::Hip),
    (SegmentKind::Chest, inkine_store::Segment::Chest),
    (SegmentKind::UpperArm, inkine_store::Segment::UpperArm),
    (SegmentKind::Forearm, inkine_store::Segment::Forearm),
    (SegmentKind::Hand, inkine_store::Segment::Hand),
];

/// The player's skeleton with the session's node placement.
pub fn skeleton_of(
    store: &Store,
    session: &inkine_store::Session,
) -> Result<(Skeleton, Handedness)> {
    let player = store.player(session.info.player)?;
    let p = &player.info;
    let default = Anthropometrics::default();
    // without measured lengths, the default pitcher's scaled by height
    let scale = p.height_m / default.height_m;
    let anthro = Anthropometrics {
        height_m: p.height_m,
        mass_kg: p.mass_kg,
        upper_arm_m: p
            .anthropometrics
            .map_or(default.upper_arm_m * scale, |a| a.upper_arm_length_m),
        forearm_m: p
            .anthropometrics
            .map_or(default.forearm_m * scale, |a| a.forearm_length_m),
        sternum_to_shoulder_m: p
            .anthropometrics
            .map_or(default.sternum_to_shoulder_m * scale, |a| {
                a.sternum_to_shoulder_m
            }),
        handedness: match p.pitching_hand {
            inkine_store::Hand::Left => Handedness::Left,
            inkine_store::Hand::Right => Handedness::Right,
        },
        ..default
    };
    // SESSION_DATA's measured node sites, the typical ones on this athlete for the rest
    let placement = fusion_placement(&session.info.placement, &anthro);
    let skeleton = Skeleton::pitcher(&anthro, BodyTable::DeLeva, &placement).map_err(|source| {
        PipelineError::Skeleton {
            session: session.id,
            source,
        }
    })?;
    Ok((skeleton, anthro.handedness))
}

/// The node the session places on each segment of the chain, in chain
/// order; refuses a gesture without samples of one of them (`nodes`, the
/// nodes it has samples of).
pub fn chain_nodes(
    nodes: &[u8],
    session: &inkine_store::Session,
) -> Result<Vec<(SegmentKind, inkine_store::Segment, u8)>> {
    let placed = session.info.placement.nodes();
    CHAIN
        .iter()
        .map(|&(kind, segment)| {
            let node = placed
                .iter()
                .find(|(s, _)| *s == segment)
                .map(|&(_, n)| n)
                .ok_or(PipelineError::NoNodeOn { segment })?;
            if !nodes.contains(&node) {
                return Err(PipelineError::MissingNode { node, segment });
            }
            Ok((kind, segment, node))
        })
        .collect()
}

/// A session's SESSION_DATA node placement as the fusion's node sites: what was
/// measured, and the fusion's default site ([`SessionPlacement::default`]) for the
/// rest. An unmeasured waist node keeps its default height when the chest node was
/// measured.
///
/// [`SessionPlacement::default`]: inkine_fusion::skeleton::SessionPlacement::default
pub fn fusion_placement(
    p: &NodePlacement,
    anthro: &inkine_fusion::skeleton::Anthropometrics,
) -> inkine_fusion::skeleton::SessionPlacement {
    use inkine_fusion::skeleton::{Face, NodeSite, SessionPlacement};
    let face = |f: NodeFace| match f {
        NodeFace::Anterior => Face::Anterior,
        NodeFace::Posterior => Face::Posterior,
        NodeFace::Lateral => Face::Lateral,
        NodeFace::Medial => Face::Medial,
    };
    let site = |typical: NodeSite,
                along: Option<f64>,
                standoff: Option<f64>,
                f: Option<NodeFace>| NodeSite {
        along_m: along.unwrap_or(typical.along_m),
        standoff_m: standoff.unwrap_or(typical.standoff_m),
        face: f.map_or(typical.face, face),
    };
    // the typical sites scaled to this athlete's segments
    let t = SessionPlacement::typical(anthro);
    let chest = site(
        t.chest,
        p.dist_sternum_to_node_m,
        p.standoff_chest_node_m,
        p.face_chest_node,
    );
    let typical_waist_along = t.waist.along_m + t.chest.along_m - chest.along_m;
    SessionPlacement {
        upper_arm: site(
            t.upper_arm,
            p.dist_upper_arm_to_node_m,
            p.standoff_upper_arm_node_m,
            p.face_upper_arm_node,
        ),
        forearm: site(
            t.forearm,
            p.dist_forearm_to_node_m,
            p.standoff_forearm_node_m,
            p.face_forearm_node,
        ),
        hand: site(
            t.hand,
            p.dist_wrist_to_node_m,
            p.standoff_hand_node_m,
            p.face_hand_node,
        ),
        waist: site(
            NodeSite {
                along_m: typical_waist_along.max(0.0),
                ..t.waist
            },
            p.dist_chest_node_to_waist_node_m,
            p.standoff_waist_node_m,
            p.face_waist_node,
        ),
        chest,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use inkine_fusion::skeleton::{Anthropometrics, Face, SessionPlacement};

    #[test]
    fn unmeasured_sites_scale_with_the_athlete() {
        let default = Anthropometrics::default();
        let long_arms = Anthropometrics {
            upper_arm_m: default.upper_arm_m * 1.1,
            forearm_m: default.forearm_m * 1.1,
            ..default
        };
        let typical = fusion_placement(&NodePlacement::default(), &default);
        let scaled = fusion_placement(&NodePlacement::default(), &long_arms);
        assert!((scaled.upper_arm.along_m - 1.1 * typical.upper_arm.along_m).abs() < 1e-12);
        assert!((scaled.forearm.along_m - 1.1 * typical.forearm.along_m).abs() < 1e-12);
        assert_eq!(scaled.upper_arm.standoff_m, typical.upper_arm.standoff_m);
    }

    #[test]
    fn unmeasured_sites_are_the_default_and_measured_ones_win() {
        let typical = SessionPlacement::default();
        let athlete = Anthropometrics::default();
        assert_eq!(
            fusion_placement(&NodePlacement::default(), &athlete),
            typical
        );
        let measured = NodePlacement {
            dist_forearm_to_node_m: Some(0.2),
            standoff_waist_node_m: Some(0.09),
            face_waist_node: Some(NodeFace::Anterior),
            dist_sternum_to_node_m: Some(typical.chest.along_m + 0.02),
            ..NodePlacement::default()
        };
        let f = fusion_placement(&measured, &athlete);
        assert_eq!(f.forearm.along_m, 0.2);
        assert_eq!(f.forearm.face, typical.forearm.face);
        assert_eq!((f.waist.standoff_m, f.waist.face), (0.09, Face::Anterior));
        // the waist node stays at its typical height below a lower chest node
        assert!((f.waist.along_m - (typical.waist.along_m - 0.02)).abs() < 1e-12);
    }
}
