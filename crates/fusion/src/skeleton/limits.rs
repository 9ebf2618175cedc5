//! Joint ranges of motion as configuration. The thesis' values (§4.1.4): shoulder cone
//! [−π/2, −π/16], twist [−π/2, π/2], plane [−π/4, 7π/8]; elbow twist [−π/2, π/2],
//! flexion [0, π]; wrist hinge [−π/2, π/2] ([`JointLimits::thesis`]).
//!
//! The thesis measures every angle "relative to the initial reference" of its Fig. 4.3,
//! one angle about each of three axes. Rapier's impulse-joint limits are exactly that:
//! axis i of the joint frame carries the angle `2·atan2(q_i, q_w)` of the relative
//! rotation q from the reference (the rotation's Rodrigues vector, component by
//! component: the three limits bound a box of tan(θ/2)·axis). So a joint's limits here
//! are its [`JointLimits::reference`] (the distal segment's orientation in the proximal
//! segment's frame at which every angle is 0) plus one range per axis of the joint
//! frame (right arm):
//! - **twist** about X, the distal long axis pointing distally (segment −y), internal
//!   rotation positive for the humerus, pronation for the forearm;
//! - **cone** about Y, the antero-posterior axis (segment +z): swing of the long axis
//!   sideways, negative raising the right arm away from the body (abduction);
//! - **plane** (shoulder) and **flexion** (elbow, and the wrist's hinge) about Z, the
//!   mediolateral axis to the right (ISB Z, segment −x), positive anteriorly.
//!
//! Each angle is exact for a rotation about its own axis; for combined rotations the box
//! is the documented approximation (the axes interact as the Rodrigues components do).
//!
//! # The defaults ([`JointLimits::defaults`])
//! With the thesis' hanging-arm reference the thesis' shoulder ranges exclude the
//! hanging arm itself (cone −π/16 is 11° of abduction). With a reference chosen for it,
//! the simulator's fastball still leaves them: over every rotation of the simulated
//! pitch, swing and arm roll (rest poses included) the best reference still leaves the
//! pitch's twist (about 182° needed against the thesis' 180°) and cone (87° against
//! 78.75°) ranges, by 4° at best, and pitch, swing and arm roll together by 15°; the
//! plane's 202.5° holds them. The defaults therefore keep the thesis' plane range, widen
//! the twist and the cone by 30° on each side (twist ±120°, cone [−120°, 18.75°]), and
//! take the reference that leaves the largest margin to every range over those gestures
//! (10.4°, found by a random search over rotations refined by pattern search;
//! `tests/ragdoll_limits.rs` checks every simulated pose against the joints Rapier
//! gets, whose margin is smaller on other seeds of the simulator's variability). The
//! elbow's and wrist's thesis ranges hold every simulated pose with the neutral
//! reference (10° margin, the straight rest arm's flexion) and are kept as they are.
//!
//! A left arm is the mirror image across the sagittal plane: the same reference and
//! ranges mirrored ([`JointLimits::mirrored`]), so equal numbers mean equal anatomy.
//! How the limits become Rapier joints is in `ragdoll::world`.

use super::JointKind;
use core::f64::consts::PI;
use inkine_frames::Orientation;
use nalgebra::{Matrix3, Rotation3, Vector3};

/// The default shoulder reference as a rotation vector (segment axes, rad): the humerus
/// abducted and flexed between the rest pose and the throwing pose (see the module
/// docs for how it was chosen).
const SHOULDER_REFERENCE_ROTVEC_RAD: [f64; 3] = [-0.604_994_48, -0.669_130_35, 0.104_476_49];

/// A closed range of an angle, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleRange {
    /// Lowest angle, rad.
    pub min_rad: f64,
    /// Highest angle, rad.
    pub max_rad: f64,
}

impl AngleRange {
    /// `[min, max]`, rad.
    pub const fn new(min_rad: f64, max_rad: f64) -> Self {
        Self { min_rad, max_rad }
    }

    /// The middle of the range, rad.
    pub fn centre_rad(&self) -> f64 {
        0.5 * (self.min_rad + self.max_rad)
    }

    /// Half its width, rad.
    pub fn half_width_rad(&self) -> f64 {
        0.5 * (self.max_rad - self.min_rad)
    }

    /// Whether `angle_rad` lies inside, with a tolerance.
    pub fn contains(&self, angle_rad: f64, tolerance_rad: f64) -> bool {
        angle_rad >= self.min_rad - tolerance_rad && angle_rad <= self.max_rad + tolerance_rad
    }
}

/// The shoulder's three ranges (all in the joint axes of the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShoulderLimits {
    /// Swing about the antero-posterior axis (abduction negative for the right arm).
    pub cone: AngleRange,
    /// Axial rotation of the humerus.
    pub twist: AngleRange,
    /// Plane of elevation about the chest's vertical axis.
    pub plane: AngleRange,
}

/// A joint's range of motion; `None` leaves an axis free. `enabled = false` switches
/// every limit of the joint off without forgetting the values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Whether the free ragdoll enforces these limits.
    pub enabled: bool,
    /// The distal segment's orientation in the proximal segment's frame at which every
    /// angle is zero (the thesis' "initial reference", its Fig. 4.3).
    pub reference: Orientation,
    /// Axial rotation of the distal segment.
    pub twist: Option<AngleRange>,
    /// Flexion (hinge angle for a hinge joint).
    pub flexion: Option<AngleRange>,
    /// Asymmetric swing about the antero-posterior axis (built on Rapier's cone).
    pub cone: Option<AngleRange>,
    /// Rotation about the proximal vertical axis.
    pub plane: Option<AngleRange>,
}

impl JointLimits {
    /// No limits at all.
    pub fn none() -> Self {
        Self {
            enabled: false,
            reference: Orientation::identity(),
            twist: None,
            flexion: None,
            cone: None,
            plane: None,
        }
    }

    /// The thesis' limits (§4.1.4) for a joint, enabled, about the neutral pose (the
    /// hanging arm). For the right arm.
    pub fn thesis(joint: JointKind) -> Self {
        let half = PI / 2.0;
        let reference = Orientation::identity();
        match joint {
            JointKind::Shoulder => Self {
                enabled: true,
                reference,
                cone: Some(AngleRange::new(-half, -PI / 16.0)),
                twist: Some(AngleRange::new(-half, half)),
                plane: Some(AngleRange::new(-PI / 4.0, 7.0 * PI / 8.0)),
                flexion: None,
            },
            JointKind::Elbow => Self {
                enabled: true,
                reference,
                twist: Some(AngleRange::new(-half, half)),
                flexion: Some(AngleRange::new(0.0, PI)),
                cone: None,
                plane: None,
            },
            JointKind::Wrist => Self {
                enabled: true,
                reference,
                flexion: Some(AngleRange::new(-half, half)),
                twist: None,
                cone: None,
                plane: None,
            },
            JointKind::WaistGround | JointKind::Trunk | JointKind::Grip => Self::none(),
        }
    }

    /// The default limits of a joint, enabled, for the right arm: the thesis' ranges,
    /// with the shoulder's twist and cone widened and its reference moved so that the
    /// simulated pitch, swing and arm roll lie inside (module docs).
    pub fn defaults(joint: JointKind) -> Self {
        let thesis = Self::thesis(joint);
        match joint {
            JointKind::Shoulder => {
                let widen = |r: Option<AngleRange>, deg: f64| {
                    r.map(|r| {
                        AngleRange::new(r.min_rad - deg.to_radians(), r.max_rad + deg.to_radians())
                    })
                };
                let [x, y, z] = SHOULDER_REFERENCE_ROTVEC_RAD;
                Self {
                    reference: Orientation::from_scaled_axis(Vector3::new(x, y, z)),
                    twist: widen(thesis.twist, 30.0),
                    cone: widen(thesis.cone, 30.0),
                    ..thesis
                }
            }
            _ => thesis,
        }
    }

    /// The same limits for the mirror-image (left) arm: the reference reflected across
    /// the sagittal plane, and the twist and cone ranges negated (a reflection turns the
    /// rotations about the long and antero-posterior axes the other way and keeps those
    /// about the mediolateral axis).
    pub fn mirrored(&self) -> Self {
        let s = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
        let r = self.reference.to_rotation_matrix().into_inner();
        let flip = |a: Option<AngleRange>| a.map(|a| AngleRange::new(-a.max_rad, -a.min_rad));
        Self {
            reference: Orientation::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                s * r * s,
            )),
            twist: flip(self.twist),
            cone: flip(self.cone),
            ..*self
        }
    }

    /// The shoulder's three ranges, if all are set.
    pub fn shoulder(&self) -> Option<ShoulderLimits> {
        Some(ShoulderLimits {
            cone: self.cone?,
            twist: self.twist?,
            plane: self.plane?,
        })
    }

    /// Whether any limit is both set and enabled.
    pub fn is_active(&self) -> bool {
        self.enabled
            && (self.twist.is_some()
                || self.flexion.is_some()
                || self.cone.is_some()
                || self.plane.is_some())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_shoulder_values() {
        let s = JointLimits::thesis(JointKind::Shoulder).shoulder().unwrap();
        assert_eq!(s.cone.min_rad, -PI / 2.0);
        assert_eq!(s.cone.max_rad, -PI / 16.0);
        assert_eq!(s.plane.max_rad, 7.0 * PI / 8.0);
        assert!((s.cone.centre_rad() + 9.0 * PI / 32.0).abs() < 1e-15);
        assert!((s.cone.half_width_rad() - 7.0 * PI / 32.0).abs() < 1e-15);
    }

    #[test]
    fn mirroring_twice_is_the_identity() {
        let d = JointLimits::defaults(JointKind::Shoulder);
        let back = d.mirrored().mirrored();
        assert!(back.reference.angle_to(&d.reference) < 1e-12);
        assert_eq!(back.cone, d.cone);
        let m = d.mirrored().cone.unwrap();
        assert_eq!(
            (m.min_rad, m.max_rad),
            (-d.cone.unwrap().max_rad, -d.cone.unwrap().min_rad)
        );
        assert_eq!(d.mirrored().plane, d.plane);
    }

    #[test]
    fn switching_off_keeps_the_values() {
        let mut l = JointLimits::thesis(JointKind::Elbow);
        l.enabled = false;
        assert!(!l.is_active());
        assert_eq!(l.flexion, Some(AngleRange::new(0.0, PI)));
    }
}
