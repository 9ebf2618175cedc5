//! A pitch as a marker lab reports it: the throwing arm's joint-centre
//! landmarks (shoulder, elbow, wrist, hand) and the measures labs compute
//! from them, so the simulator's motion can be held against recorded
//! pitches with the same definitions on both sides.
//!
//! Definitions (those of the marker-lab comparison in the project's issue
//! on the parametric pitch): elbow flexion = 180° − the angle at the elbow
//! between the shoulder and wrist centres; abduction = the angle between
//! shoulder→elbow and the thorax's downward axis; speeds of the elbow and
//! wrist centres and of the hand's centre of mass in arm lengths (upper arm
//! plus forearm) per second; times from ball release.

use crate::body::Segment;
use crate::math::{Rot3, Vec3};
use crate::truth::{SegmentTruth, TruthSample};

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The landmarks of one instant, world, m and m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmLandmarks {
    /// Shoulder (glenohumeral) joint centre.
    pub shoulder_m: Vec3,
    /// Elbow joint centre.
    pub elbow_m: Vec3,
    /// Wrist joint centre.
    pub wrist_m: Vec3,
    /// Elbow-centre velocity.
    pub elbow_vel_m_s: Vec3,
    /// Wrist-centre velocity.
    pub wrist_vel_m_s: Vec3,
    /// Hand centre-of-mass velocity.
    pub hand_vel_m_s: Vec3,
    /// The thorax's downward axis (−Y of its ISB frame), world.
    pub thorax_down: Vec3,
}

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// Velocity of a segment's origin (its proximal joint centre).
fn origin_velocity(s: &SegmentTruth) -> Vec3 {
    let r = v3(s.origin_m) - v3(s.com_m);
    v3(s.com_vel_m_s) + v3(s.omega_world_rad_s).cross(&r)
}

impl ArmLandmarks {
    /// The landmarks of a truth sample.
    pub fn of(s: &TruthSample) -> Self {
        let seg = |k: Segment| &s.segments[k.index()];
        let q = seg(Segment::Thorax).quat_wxyz;
        let thorax: Rot3 = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[0], q[1], q[2], q[3],
        ))
        .to_rotation_matrix();
        Self {
            shoulder_m: v3(seg(Segment::UpperArm).origin_m),
            elbow_m: v3(seg(Segment::Forearm).origin_m),
            wrist_m: v3(seg(Segment::Hand).origin_m),
            elbow_vel_m_s: origin_velocity(seg(Segment::Forearm)),
            wrist_vel_m_s: origin_velocity(seg(Segment::Hand)),
            hand_vel_m_s: v3(seg(Segment::Hand).com_vel_m_s),
            thorax_down: thorax * -Vec3::y(),
        }
    }

    /// Elbow flexion, deg: 180° − the angle at the elbow.
    pub fn elbow_flexion_deg(&self) -> f64 {
        let a = self.shoulder_m - self.elbow_m;
        let b = self.wrist_m - self.elbow_m;
        180.0 - a.angle(&b) * DEG
    }

    /// Abduction, deg: shoulder→elbow against the thorax's downward axis.
    pub fn abduction_deg(&self) -> f64 {
        (self.elbow_m - self.shoulder_m).angle(&self.thorax_down) * DEG
    }

    /// Upper arm plus forearm, m.
    pub fn arm_length_m(&self) -> f64 {
        (self.elbow_m - self.shoulder_m).norm() + (self.wrist_m - self.elbow_m).norm()
    }
}

/// A speed peak: its size in arm lengths per second and its time from
/// release, s (negative: before).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedPeak {
    /// Peak speed, arm lengths / s.
    pub arm_lengths_per_s: f64,
    /// When, s from release.
    pub t_from_release_s: f64,
}

/// The marker-lab measures of one pitch.
#[derive(Debug, Clone, PartialEq)]
pub struct PitchShape {
    /// Sample times from release, s.
    pub t_from_release_s: Vec<f64>,
    /// Elbow flexion per sample, deg.
    pub elbow_flexion_deg: Vec<f64>,
    /// Abduction per sample, deg.
    pub abduction_deg: Vec<f64>,
    /// Arm length, m.
    pub arm_length_m: f64,
    /// Maximum external rotation to release, s.
    pub mer_to_release_s: f64,
    /// Elbow-centre speed peak.
    pub elbow: SpeedPeak,
    /// Wrist-centre speed peak.
    pub wrist: SpeedPeak,
    /// Hand speed peak.
    pub hand: SpeedPeak,
}

/// Why a pitch's shape cannot be measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ShapeError {
    /// Fewer than two samples.
    #[error("a pitch shape needs at least two truth samples")]
    TooShort,
}

impl PitchShape {
    /// Measures a pitch from its truth samples (in time order) and its
    /// release instant (session s). Speed peaks and maximum external
    /// rotation are those of the throw: searched from 300 ms before release
    /// to 5 ms after it (the follow-through's own motion is not the throw's
    /// peak).
    ///
    /// # Errors
    /// [`ShapeError::TooShort`] for fewer than two samples.
    pub fn measure(samples: &[TruthSample], release_s: f64) -> Result<Self, ShapeError> {
        if samples.len() < 2 {
            return Err(ShapeError::TooShort);
        }
        let marks: Vec<ArmLandmarks> = samples.iter().map(ArmLandmarks::of).collect();
        let t: Vec<f64> = samples.iter().map(|s| s.t_s - release_s).collect();
        let arm = marks[0].arm_length_m();
        let window = |k: &usize| (-0.3..=0.005).contains(&t[*k]);
        let peak = |f: &dyn Fn(&ArmLandmarks) -> f64| {
            let k = (0..marks.len())
                .filter(window)
                .max_by(|&a, &b| f(&marks[a]).total_cmp(&f(&marks[b])))
                .unwrap_or(0);
            SpeedPeak {
                arm_lengths_per_s: f(&marks[k]) / arm,
                t_from_release_s: t[k],
            }
        };
        let mer = (0..samples.len())
            .filter(window)
            .max_by(|&a, &b| {
                let er = |k: usize| samples[k].angles.shoulder_external_rotation_rad;
                er(a).total_cmp(&er(b))
            })
            .map_or(0.0, |k| -t[k]);
        let (elbow, wrist, hand) = (
            peak(&|m| m.elbow_vel_m_s.norm()),
            peak(&|m| m.wrist_vel_m_s.norm()),
            peak(&|m| m.hand_vel_m_s.norm()),
        );
        Ok(Self {
            elbow_flexion_deg: marks.iter().map(ArmLandmarks::elbow_flexion_deg).collect(),
            abduction_deg: marks.iter().map(ArmLandmarks::abduction_deg).collect(),
            t_from_release_s: t,
            arm_length_m: arm,
            mer_to_release_s: mer,
            elbow,
            wrist,
            hand,
        })
    }

    /// A per-sample curve at `t_from_release_s`, linearly interpolated;
    /// `None` outside the samples.
    pub fn at(curve: &[f64], times: &[f64], t_from_release_s: f64) -> Option<f64> {
        let i = times.partition_point(|&x| x < t_from_release_s);
        if i == 0 {
            return (times.first() == Some(&t_from_release_s)).then(|| curve[0]);
        }
        let (t0, t1) = (*times.get(i - 1)?, *times.get(i)?);
        let (a, b) = (*curve.get(i - 1)?, *curve.get(i)?);
        let u = if t1 > t0 {
            (t_from_release_s - t0) / (t1 - t0)
        } else {
            0.0
        };
        Some(a + u * (b - a))
    }

    /// Elbow flexion at a time from release, deg.
    pub fn elbow_flexion_at(&self, t_from_release_s: f64) -> Option<f64> {
        Self::at(
            &self.elbow_flexion_deg,
            &self.t_from_release_s,
            t_from_release_s,
        )
    }

    /// Abduction at a time from release, deg.
    pub fn abduction_at(&self, t_from_release_s: f64) -> Option<f64> {
        Self::at(
            &self.abduction_deg,
            &self.t_from_release_s,
            t_from_release_s,
        )
    }
}

impl std::fmt::Display for PitchShape {
    /// One line: the arm-acceleration phase and the speed peaks with their times.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "MER→release {:.0} ms; peaks in arm lengths/s: elbow {:.1} at {:+.0} ms, \
             wrist {:.1} at {:+.0} ms, hand {:.1} at {:+.0} ms (arm {:.3} m)",
            self.mer_to_release_s * 1e3,
            self.elbow.arm_lengths_per_s,
            self.elbow.t_from_release_s * 1e3,
            self.wrist.arm_lengths_per_s,
            self.wrist.t_from_release_s * 1e3,
            self.hand.arm_lengths_per_s,
            self.hand.t_from_release_s * 1e3,
            self.arm_length_m,
        )
    }
}

/// The reference the parametric pitch is shaped against: five fastballs of
/// two athletes from a marker lab (joint-centre landmarks at 360 Hz, aligned
/// at ball release), measured with this module's definitions.
pub mod recorded {
    /// Times from release of the curve figures, s.
    pub const TIMES_S: [f64; 8] = [-0.2, -0.15, -0.1, -0.05, -0.03, 0.0, 0.05, 0.1];
    /// Elbow flexion at [`TIMES_S`]: (mean, min, max), deg.
    pub const ELBOW_FLEXION_DEG: [(f64, f64, f64); 8] = [
        (106.5, 91.0, 118.0),
        (109.8, 87.0, 125.0),
        (107.1, 92.0, 119.0),
        (107.7, 104.0, 111.0),
        (86.2, 79.0, 91.0),
        (23.4, 18.0, 29.0),
        (41.1, 38.0, 44.0),
        (33.5, 20.0, 40.0),
    ];
    /// Abduction at [`TIMES_S`]: (mean, min, max), deg.
    pub const ABDUCTION_DEG: [(f64, f64, f64); 8] = [
        (93.1, 89.0, 96.0),
        (90.1, 86.0, 93.0),
        (82.9, 81.0, 85.0),
        (86.8, 85.0, 89.0),
        (90.7, 89.0, 93.0),
        (90.5, 86.0, 99.0),
        (109.0, 103.0, 116.0),
        (90.3, 86.0, 98.0),
    ];
    /// Maximum external rotation to release: mean and sd, s.
    pub const MER_TO_RELEASE_S: (f64, f64) = (0.031, 0.002);
    /// Peak speeds, arm lengths / s: elbow centre, wrist centre, hand.
    pub const PEAK_SPEEDS: [f64; 3] = [23.9, 32.4, 39.1];
    /// When the elbow centre is fastest, s from release.
    pub const ELBOW_PEAK_T_S: f64 = -0.061;
    /// When the wrist and the hand are fastest: range, s from release.
    pub const DISTAL_PEAK_T_S: (f64, f64) = (-0.017, -0.008);
    /// The curves' spread across the pitches (SD at the times, averaged):
    /// elbow flexion, abduction, deg.
    pub const CURVE_SD_DEG: (f64, f64) = (9.4, 3.9);
    /// Front-foot plant before release: mean and sd, s.
    pub const FOOT_PLANT_LEAD_S: (f64, f64) = (0.164, 0.017);
}
