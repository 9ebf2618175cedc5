//! Where the sensor nodes sit on their segments: the session's SESSION_DATA distances
//! (thesis §3.2.3) turned into node positions and node-to-segment rotations.

use inkine_frames::Orientation;
use nalgebra::Vector3;

/// One node on its segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodePlacement {
    /// The accelerometer's point in the segment frame, m.
    pub position_m: Vector3<f64>,
    /// The rotation from segment to node coordinates (`v_node = q · v_segment`), so that
    /// `q_segment_to_world = q_node_to_world · segment_to_node` (`inkine-frames`).
    pub segment_to_node: Orientation,
}

impl NodePlacement {
    /// A node at `position_m` with its axes along the segment's.
    pub fn aligned(position_m: Vector3<f64>) -> Self {
        Self {
            position_m,
            segment_to_node: Orientation::identity(),
        }
    }
}

/// The SESSION_DATA node distances of a session, m, plus how far the nodes stand off
/// the bone (the table stores only distances along the segments).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SessionPlacement {
    /// Shoulder joint centre to the upper-arm node, along the humerus.
    pub upper_arm_to_node_m: f64,
    /// Elbow joint centre to the forearm node, along the forearm.
    pub forearm_to_node_m: f64,
    /// Wrist joint centre to the hand node, along the hand.
    pub wrist_to_node_m: f64,
    /// Suprasternal notch down to the chest node.
    pub sternum_to_node_m: f64,
    /// Chest node down to the waist node.
    pub chest_node_to_waist_node_m: f64,
    /// Distance of each node from the bone's axis (skin and soft tissue), m.
    pub standoff_m: f64,
}

impl Default for SessionPlacement {
    fn default() -> Self {
        Self {
            upper_arm_to_node_m: 0.18,
            forearm_to_node_m: 0.17,
            wrist_to_node_m: 0.05,
            sternum_to_node_m: 0.08,
            chest_node_to_waist_node_m: 0.35,
            standoff_m: 0.04,
        }
    }
}

impl SessionPlacement {
    /// Upper-arm node on the lateral side (`side` = −1 for the right arm).
    pub(crate) fn upper_arm_node(&self, side: f64) -> NodePlacement {
        NodePlacement::aligned(Vector3::new(
            side * self.standoff_m,
            -self.upper_arm_to_node_m,
            0.0,
        ))
    }

    /// Forearm node on the dorsal side (posterior in the neutral pose).
    pub(crate) fn forearm_node(&self) -> NodePlacement {
        NodePlacement::aligned(Vector3::new(0.0, -self.forearm_to_node_m, -self.standoff_m))
    }

    /// Hand node on the back of the hand.
    pub(crate) fn hand_node(&self) -> NodePlacement {
        NodePlacement::aligned(Vector3::new(
            0.0,
            -self.wrist_to_node_m,
            -0.5 * self.standoff_m,
        ))
    }

    /// Chest node on the sternum, below the notch (the chest's top end).
    pub(crate) fn chest_node(&self, chest_length_m: f64) -> NodePlacement {
        NodePlacement::aligned(Vector3::new(
            0.0,
            chest_length_m - self.sternum_to_node_m,
            2.5 * self.standoff_m,
        ))
    }

    /// Waist node on the front of the waist, below the chest node.
    pub(crate) fn waist_node(&self, waist_length_m: f64, chest_length_m: f64) -> NodePlacement {
        let y = waist_length_m + chest_length_m
            - self.sternum_to_node_m
            - self.chest_node_to_waist_node_m;
        NodePlacement::aligned(Vector3::new(0.0, y, 3.0 * self.standoff_m))
    }
}
