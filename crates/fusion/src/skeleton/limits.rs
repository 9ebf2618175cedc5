//! Joint ranges of motion as configuration, with the thesis' values as defaults
//! (§4.1.4): shoulder cone [−π/2, −π/16], twist [−π/2, π/2], plane [−π/4, 7π/8]; elbow
//! twist [−π/2, π/2], flexion [0, π]; wrist hinge [−π/2, π/2].
//!
//! The angles are measured in the joint's own axes, for the right arm:
//! - **twist**: rotation of the distal segment about its long axis (pointing distally,
//!   segment −y), internal rotation positive for the humerus;
//! - **flexion**: rotation about the mediolateral axis pointing right (ISB Z, segment
//!   −x), positive anteriorly (elbow flexion, wrist flexion);
//! - **cone**: swing of the distal long axis about the proximal antero-posterior axis
//!   (segment +z); negative values raise the right arm sideways (abduction), so the
//!   thesis' cone [−π/2, −π/16] is 11.25°–90° of abduction;
//! - **plane**: rotation about the proximal vertical axis (segment +y), the plane of
//!   elevation, [−π/4, 7π/8] from 45° behind to 157.5° across the front.
//!
//! How these map onto Rapier (which has only a *symmetric* cone, `coupled_axes`, plus
//! per-axis limits that are exact one axis at a time) is documented in
//! `ragdoll::world`.

use super::JointKind;
use core::f64::consts::PI;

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
    pub const fn none() -> Self {
        Self {
            enabled: false,
            twist: None,
            flexion: None,
            cone: None,
            plane: None,
        }
    }

    /// The thesis' limits (§4.1.4) for a joint, enabled.
    pub fn thesis(joint: JointKind) -> Self {
        let half = PI / 2.0;
        match joint {
            JointKind::Shoulder => Self {
                enabled: true,
                cone: Some(AngleRange::new(-half, -PI / 16.0)),
                twist: Some(AngleRange::new(-half, half)),
                plane: Some(AngleRange::new(-PI / 4.0, 7.0 * PI / 8.0)),
                flexion: None,
            },
            JointKind::Elbow => Self {
                enabled: true,
                twist: Some(AngleRange::new(-half, half)),
                flexion: Some(AngleRange::new(0.0, PI)),
                cone: None,
                plane: None,
            },
            JointKind::Wrist => Self {
                enabled: true,
                flexion: Some(AngleRange::new(-half, half)),
                twist: None,
                cone: None,
                plane: None,
            },
            JointKind::WaistGround | JointKind::Trunk | JointKind::Grip => Self::none(),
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
    fn switching_off_keeps_the_values() {
        let mut l = JointLimits::thesis(JointKind::Elbow);
        l.enabled = false;
        assert!(!l.is_active());
        assert_eq!(l.flexion, Some(AngleRange::new(0.0, PI)));
    }
}
