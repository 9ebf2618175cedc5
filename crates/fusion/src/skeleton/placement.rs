//! Where the sensor nodes sit on their segments: the session's SESSION_DATA distances
//! (thesis §3.2.3) plus each node's stand-off and face, turned into node positions and
//! node-to-segment rotations.
//!
//! The thesis' SESSION_DATA holds one distance per node, measured with a tape along the
//! segment from a landmark: shoulder to the upper-arm node, elbow to the forearm node,
//! wrist to the hand node, suprasternal notch down to the chest node, and chest node down
//! to the waist node. It does not say how far off the bone a node sits or on which side,
//! yet at 120 rad/s one centimetre of node position is about 144 m/s² in the transfer to
//! the centre of mass, so [`NodeSite`] carries both: the distance along the bone, the
//! stand-off from the bone's axis (skin, soft tissue and half the node's height) and the
//! face of the segment the node is strapped to.

use inkine_frames::Orientation;
use nalgebra::Vector3;

use super::{Anthropometrics, SkeletonError};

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

/// The face of a segment a node is strapped to, named in the anatomical position (standing,
/// arms at the sides, palms forward): the back of the hand and the dorsal forearm are
/// posterior, the outside of the upper arm is lateral. On the trunk, lateral is the
/// throwing side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Face {
    /// Front (segment +z).
    Anterior,
    /// Back (segment −z).
    Posterior,
    /// Away from the body's midline (the throwing side's outside).
    Lateral,
    /// Toward the midline.
    Medial,
}

impl Face {
    /// Every face.
    pub const ALL: [Face; 4] = [Face::Anterior, Face::Posterior, Face::Lateral, Face::Medial];

    /// Lower-case name (the database's and the command line's spelling).
    pub fn name(self) -> &'static str {
        match self {
            Self::Anterior => "anterior",
            Self::Posterior => "posterior",
            Self::Lateral => "lateral",
            Self::Medial => "medial",
        }
    }

    /// The outward unit normal of this face in segment axes; `side` is the throwing
    /// side's x sign (−1 for a right arm, world −x being the athlete's right).
    pub fn normal_segment(self, side: f64) -> Vector3<f64> {
        match self {
            Self::Anterior => Vector3::z(),
            Self::Posterior => -Vector3::z(),
            Self::Lateral => Vector3::x() * side,
            Self::Medial => -Vector3::x() * side,
        }
    }
}

/// Where one node sits, as measured on the athlete.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeSite {
    /// Distance along the segment's long axis from the node's landmark (see the field of
    /// [`SessionPlacement`] it is in), what a tape held parallel to the bone reads, m.
    pub along_m: f64,
    /// Distance of the node's accelerometer from the segment's long axis (the line
    /// through its joint centres), m.
    pub standoff_m: f64,
    /// The face the node is strapped to.
    pub face: Face,
}

impl NodeSite {
    /// A site from its three measurements.
    pub fn new(along_m: f64, standoff_m: f64, face: Face) -> Self {
        Self {
            along_m,
            standoff_m,
            face,
        }
    }

    /// The node's point in segment axes: `axis_point_m` on the long axis plus the
    /// stand-off along the face's normal.
    fn position(&self, axis_point_m: Vector3<f64>, side: f64) -> Vector3<f64> {
        axis_point_m + self.face.normal_segment(side) * self.standoff_m
    }
}

/// The node placement of a session: SESSION_DATA's five distances, each with its
/// node's stand-off and face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SessionPlacement {
    /// Upper-arm node; `along_m` from the shoulder joint centre down the humerus.
    pub upper_arm: NodeSite,
    /// Forearm node; `along_m` from the elbow joint centre toward the wrist.
    pub forearm: NodeSite,
    /// Hand node; `along_m` from the wrist joint centre toward the fingers.
    pub hand: NodeSite,
    /// Chest node; `along_m` from the suprasternal notch down the sternum.
    pub chest: NodeSite,
    /// Waist node; `along_m` is the vertical distance from the chest node down to it in
    /// the standing pose (SESSION_DATA's "chest node to waist node").
    pub waist: NodeSite,
}

/// Typical sites as fractions of the segment lengths, with stand-offs in metres: the
/// thesis' Fig. 2.2 (hand, forearm, upper arm, sternum, waist) at the places body-worn
/// IMU systems usually strap them, where little muscle slides under the node: the
/// upper arm's outside half-way down, the dorsal forearm three quarters of the way to
/// the wrist (above the watch strap), the back of the hand over the proximal
/// metacarpals, the sternum's body a quarter of the chest's length below the notch, and
/// the waist node on the lower back (a belt pouch over the sacrum, which neither the
/// throwing arm nor a belt buckle reaches). These are also the simulator's nominal
/// placement, so a session without measurements is fused where the virtual athlete
/// wears its nodes.
mod typical {
    /// Upper-arm node from the shoulder, of the upper arm's length.
    pub const UPPER_ARM_ALONG: f64 = 0.5;
    /// Its stand-off (deltoid and biceps tissue), m.
    pub const UPPER_ARM_STANDOFF_M: f64 = 0.045;
    /// Forearm node from the elbow, of the forearm's length.
    pub const FOREARM_ALONG: f64 = 0.75;
    /// Its stand-off, m.
    pub const FOREARM_STANDOFF_M: f64 = 0.03;
    /// Hand node from the wrist, of the hand's length (wrist to third knuckle).
    pub const HAND_ALONG: f64 = 0.35;
    /// Its stand-off, m.
    pub const HAND_STANDOFF_M: f64 = 0.02;
    /// Chest node below the notch, of the chest's length.
    pub const CHEST_ALONG: f64 = 0.25;
    /// Its stand-off in front of the trunk's axis, m.
    pub const CHEST_STANDOFF_M: f64 = 0.11;
    /// Waist node height above the hip-joint midpoint, of the waist's length.
    pub const WAIST_HEIGHT: f64 = 0.6;
    /// Its stand-off behind the trunk's axis, m.
    pub const WAIST_STANDOFF_M: f64 = 0.12;
}

impl SessionPlacement {
    /// The typical placement on an athlete (see the sources above), from the lengths of
    /// the segments [`super::Skeleton::pitcher`] builds for them.
    pub fn typical(anthro: &Anthropometrics) -> Self {
        use typical::*;
        let lengths = super::anthropometry::trunk_and_hand_lengths(anthro.height_m);
        Self {
            upper_arm: NodeSite::new(
                UPPER_ARM_ALONG * anthro.upper_arm_m,
                UPPER_ARM_STANDOFF_M,
                Face::Lateral,
            ),
            forearm: NodeSite::new(
                FOREARM_ALONG * anthro.forearm_m,
                FOREARM_STANDOFF_M,
                Face::Posterior,
            ),
            hand: NodeSite::new(
                HAND_ALONG * lengths.hand_m,
                HAND_STANDOFF_M,
                Face::Posterior,
            ),
            chest: NodeSite::new(
                CHEST_ALONG * lengths.chest_m,
                CHEST_STANDOFF_M,
                Face::Anterior,
            ),
            waist: NodeSite::new(
                (1.0 - WAIST_HEIGHT) * lengths.waist_m + (1.0 - CHEST_ALONG) * lengths.chest_m,
                WAIST_STANDOFF_M,
                Face::Posterior,
            ),
        }
    }

    /// Checks that every distance is finite, along the bone within 0–1 m and off it
    /// within 0–0.3 m.
    ///
    /// # Errors
    /// [`SkeletonError::Placement`] naming the first site out of range.
    pub fn validate(&self) -> Result<(), SkeletonError> {
        for (node, site) in self.sites() {
            for (what, value, max) in [
                ("along_m", site.along_m, 1.0),
                ("standoff_m", site.standoff_m, 0.3),
            ] {
                if !(value.is_finite() && (0.0..=max).contains(&value)) {
                    return Err(SkeletonError::Placement {
                        node,
                        what,
                        value,
                        min: 0.0,
                        max,
                    });
                }
            }
        }
        Ok(())
    }

    /// Every site with its name, proximal to distal (waist first).
    pub fn sites(&self) -> [(&'static str, &NodeSite); 5] {
        [
            ("waist", &self.waist),
            ("chest", &self.chest),
            ("upper_arm", &self.upper_arm),
            ("forearm", &self.forearm),
            ("hand", &self.hand),
        ]
    }

    /// Upper-arm node (`side` = −1 for the right arm).
    pub(crate) fn upper_arm_node(&self, side: f64) -> NodePlacement {
        let s = &self.upper_arm;
        NodePlacement::aligned(s.position(Vector3::new(0.0, -s.along_m, 0.0), side))
    }

    /// Forearm node.
    pub(crate) fn forearm_node(&self, side: f64) -> NodePlacement {
        let s = &self.forearm;
        NodePlacement::aligned(s.position(Vector3::new(0.0, -s.along_m, 0.0), side))
    }

    /// Hand node.
    pub(crate) fn hand_node(&self, side: f64) -> NodePlacement {
        let s = &self.hand;
        NodePlacement::aligned(s.position(Vector3::new(0.0, -s.along_m, 0.0), side))
    }

    /// Chest node below the notch (the chest's top end).
    pub(crate) fn chest_node(&self, chest_length_m: f64, side: f64) -> NodePlacement {
        let s = &self.chest;
        NodePlacement::aligned(s.position(Vector3::new(0.0, chest_length_m - s.along_m, 0.0), side))
    }

    /// Waist node below the chest node.
    pub(crate) fn waist_node(
        &self,
        waist_length_m: f64,
        chest_length_m: f64,
        side: f64,
    ) -> NodePlacement {
        let y = waist_length_m + chest_length_m - self.chest.along_m - self.waist.along_m;
        NodePlacement::aligned(self.waist.position(Vector3::new(0.0, y, 0.0), side))
    }
}

impl SessionPlacement {
    /// The placement the fusion assumed before SESSION_DATA carried stand-offs and
    /// faces: upper-arm node 0.18 m down the humerus and 4 cm lateral, forearm node
    /// 0.17 m from the elbow and 4 cm dorsal, hand node 5 cm from the wrist and 2 cm
    /// dorsal, chest node 8 cm below the notch and 10 cm in front, waist node 0.35 m
    /// below it and 12 cm in front. Kept for comparisons: on the simulator's pitch it
    /// puts the arm's peak loads 16–22 % off.
    pub fn legacy() -> Self {
        Self {
            upper_arm: NodeSite::new(0.18, 0.04, Face::Lateral),
            forearm: NodeSite::new(0.17, 0.04, Face::Posterior),
            hand: NodeSite::new(0.05, 0.02, Face::Posterior),
            chest: NodeSite::new(0.08, 0.10, Face::Anterior),
            waist: NodeSite::new(0.35, 0.12, Face::Anterior),
        }
    }
}

impl Default for SessionPlacement {
    /// The typical placement on the default athlete ([`Anthropometrics::default`]).
    fn default() -> Self {
        Self::typical(&Anthropometrics::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{BodyTable, Handedness, Skeleton};

    #[test]
    fn typical_sites_land_where_their_sources_say() {
        let a = Anthropometrics::default();
        let s = Skeleton::pitcher(&a, BodyTable::DeLeva, &SessionPlacement::typical(&a)).unwrap();
        let [waist, chest, upper, fore, hand] = [0, 1, 2, 3, 4].map(|i| &s.segments[i]);
        // upper arm: half-way down, on the outside of the right arm (−x)
        assert!((upper.node.position_m - Vector3::new(-0.045, -0.15, 0.0)).norm() < 1e-12);
        // forearm: 3/4 of the way to the wrist, dorsal (posterior)
        assert!((fore.node.position_m - Vector3::new(0.0, -0.2145, -0.03)).norm() < 1e-12);
        assert!(hand.node.position_m.z < 0.0 && hand.node.position_m.y < 0.0);
        // chest node in front, waist node behind, at 0.6 of the waist's height
        assert!((chest.node.position_m.z - 0.11).abs() < 1e-12);
        assert!((chest.node.position_m.y - 0.75 * chest.length_m).abs() < 1e-12);
        assert!((waist.node.position_m.z + 0.12).abs() < 1e-12);
        assert!((waist.node.position_m.y - 0.6 * waist.length_m).abs() < 1e-12);
    }

    #[test]
    fn impossible_sites_are_refused() {
        let mut p = SessionPlacement::default();
        p.hand.standoff_m = f64::NAN;
        assert!(matches!(
            Skeleton::pitcher(&Anthropometrics::default(), BodyTable::DeLeva, &p),
            Err(SkeletonError::Placement {
                node: "hand",
                what: "standoff_m",
                ..
            })
        ));
        p = SessionPlacement::default();
        p.waist.along_m = -0.1;
        assert!(p.validate().is_err());
    }

    #[test]
    fn lateral_follows_the_throwing_arm() {
        let a = Anthropometrics {
            handedness: Handedness::Left,
            ..Anthropometrics::default()
        };
        let s = Skeleton::pitcher(&a, BodyTable::DeLeva, &SessionPlacement::typical(&a)).unwrap();
        assert!(
            s.segments[2].node.position_m.x > 0.04,
            "left arm's outside is +x"
        );
        assert_eq!(Face::Medial.normal_segment(-1.0), Vector3::x());
    }

    #[test]
    fn measured_sites_move_the_nodes() {
        let typical = SessionPlacement::default();
        let p = SessionPlacement {
            forearm: NodeSite::new(0.20, 0.025, Face::Anterior),
            waist: NodeSite {
                face: Face::Anterior,
                ..typical.waist
            },
            ..typical
        };
        let s = Skeleton::pitcher(&Anthropometrics::default(), BodyTable::DeLeva, &p).unwrap();
        assert!((s.segments[3].node.position_m - Vector3::new(0.0, -0.2, 0.025)).norm() < 1e-12);
        assert!(s.segments[0].node.position_m.z > 0.0);
    }
}
