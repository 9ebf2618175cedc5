//! Parametric gestures: a fastball pitch, a batting swing and the slow arm
//! roll / arm lowering of the thesis' optical comparison, as smooth tracks of
//! the 15 joint coordinates of [`crate::skeleton`] (right-handed values;
//! the left-handed athlete is mirrored by the truth model).
//!
//! Every gesture starts and ends in a rest pose, so framing has rest on
//! both sides. Times in a [`Gesture`] are session seconds.

use crate::profile::{Track, Transition};
use crate::skeleton::DOF;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The gestures the simulator knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum GestureKind {
    /// Fastball pitch from the set position, with a stride.
    Pitch,
    /// Batting swing with a bat in the hand.
    Swing,
    /// Arm raised sideways, rolled about its long axis, then lowered.
    ArmRoll,
}

/// Shape parameters of a gesture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GestureParams {
    /// Speed of the fast phase: 1.0 is the college fastball; peak rates
    /// scale with it.
    pub intensity: f64,
    /// Scales the durations of the slow (wind-up, recovery) phases.
    pub duration_scale: f64,
    /// Relative spread of durations (one factor per gesture) and of each
    /// coordinate's amplitude from gesture to gesture.
    pub variability: f64,
}

impl Default for GestureParams {
    fn default() -> Self {
        Self {
            intensity: 1.0,
            duration_scale: 1.0,
            variability: 0.03,
        }
    }
}

/// Key instants of a gesture, session seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Instants {
    /// First motion (the base station's "new gesture" mark).
    pub start_s: f64,
    /// Instant of the peak of the gesture's main rate (pitch: shoulder
    /// internal rotation; swing: bat speed; arm roll: roll rate).
    pub peak_s: f64,
    /// Ball release (pitch only).
    pub release_s: Option<f64>,
    /// Back at rest.
    pub end_s: f64,
}

/// One gesture: tracks for the 15 coordinates (rad) and the pelvis
/// translation (world m), plus its key instants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gesture {
    /// Which gesture.
    pub kind: GestureKind,
    /// Coordinate tracks, rad, right-handed convention.
    pub coords: Vec<Track>,
    /// Pelvis translation tracks (world x, y, z), m, right-handed.
    pub base: [Track; 3],
    /// Key instants.
    pub instants: Instants,
}

const D: f64 = std::f64::consts::PI / 180.0;

/// Builder over degrees with per-gesture random spread: one time factor
/// for the whole gesture (durations and rates) and one amplitude factor per
/// coordinate, so that a seed gives a scaled version of the same motion
/// (the pitch's elbow still ends nearly straight, its internal rotation
/// stays one sharp peak) rather than transitions drifting apart.
struct Build {
    coords: Vec<Track>,
    /// Time factor of this gesture (multiplies every duration).
    time: f64,
    /// Amplitude factor per coordinate.
    amp: [f64; DOF],
    t0: f64,
}

impl Build {
    fn new(rest_deg: [f64; DOF], t0: f64, seed: u64, var: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut jitter = || {
            if var <= 0.0 {
                1.0
            } else {
                1.0 + var * (rng.random::<f64>() * 2.0 - 1.0)
            }
        };
        let time = jitter();
        let amp = std::array::from_fn(|_| jitter());
        Self {
            coords: rest_deg.iter().map(|d| Track::constant(d * D)).collect(),
            time,
            amp,
            t0,
        }
    }

    /// Adds a transition of `delta_deg` centred at `mid` (relative to t0).
    fn tr(&mut self, dof: usize, mid: f64, dur: f64, delta_deg: f64) {
        let a = self.amp.get(dof).copied().unwrap_or(1.0);
        let t = Transition::centred(self.t0 + mid, dur, delta_deg * a * D);
        if let Some(c) = self.coords.get_mut(dof) {
            c.transitions.push(t);
        }
    }

    /// Adds the transition that brings `dof` back to its initial value.
    fn back(&mut self, dof: usize, mid: f64, dur: f64) {
        if let Some(c) = self.coords.get_mut(dof) {
            let delta = c.initial - c.final_value();
            c.transitions
                .push(Transition::centred(self.t0 + mid, dur, delta));
        }
    }
}

/// Coordinate indices (see [`crate::skeleton`]).
pub mod dof {
    /// Pelvis yaw.
    pub const PELVIS_YAW: usize = 0;
    /// Pelvis anterior tilt.
    pub const PELVIS_TILT: usize = 1;
    /// Pelvis obliquity.
    pub const PELVIS_OBLIQUITY: usize = 2;
    /// Trunk flexion.
    pub const TRUNK_FLEX: usize = 3;
    /// Trunk lateral bend.
    pub const TRUNK_BEND: usize = 4;
    /// Trunk axial rotation.
    pub const TRUNK_ROT: usize = 5;
    /// Shoulder plane of elevation.
    pub const SH_PLANE: usize = 6;
    /// Shoulder elevation (negative raises the arm).
    pub const SH_ELEV: usize = 7;
    /// Shoulder axial rotation (internal +).
    pub const SH_ROT: usize = 8;
    /// Elbow flexion.
    pub const EL_FLEX: usize = 9;
    /// Elbow carrying angle.
    pub const EL_CARRY: usize = 10;
    /// Forearm pronation.
    pub const EL_PRO: usize = 11;
    /// Wrist flexion.
    pub const WR_FLEX: usize = 12;
    /// Wrist deviation.
    pub const WR_DEV: usize = 13;
    /// Wrist axial rotation.
    pub const WR_ROT: usize = 14;
}

use dof::*;

/// Set position of a pitcher: side-on, arm hanging slightly forward.
fn rest_pose() -> [f64; DOF] {
    let mut r = [0.0; DOF];
    r[PELVIS_YAW] = -90.0;
    r[SH_PLANE] = 30.0;
    r[SH_ELEV] = -12.0;
    r[EL_FLEX] = 20.0;
    r[EL_CARRY] = 10.0;
    r
}

/// One transition of a gesture table: coordinate, centre and duration (s,
/// relative to the gesture's key instant, at intensity 1), change (deg).
type Step = (usize, f64, f64, f64);

/// Wind-up and early cocking, scaled by `duration_scale`: arm up, back and
/// externally rotated, elbow flexed (its carrying angle closing).
const PITCH_WINDUP: [Step; 5] = [
    (SH_ELEV, -0.65, 0.6, -83.0),
    (SH_PLANE, -0.65, 0.6, -50.0),
    (SH_ROT, -0.6, 0.6, -85.0),
    (EL_FLEX, -0.65, 0.6, 72.0),
    (EL_CARRY, -0.65, 0.6, -10.0),
];

/// The fast phase of the college fastball, times relative to ball release,
/// scaled by 1 / intensity. Tuned numerically against the envelope that
/// `tests/pitch_envelope.rs` asserts (the truth low-passed at 20 Hz on the
/// college means, sharper raw peaks, the hand node under ~110 g, the
/// shoulder's distraction peaking after release):
/// - kinematic sequence: pelvis yaw (~750 °/s) peaks 100 ms before
///   release, the thorax (~1050 °/s) after its counter-rotation in late
///   cocking, then elbow extension, then internal rotation;
/// - late cocking to maximum external rotation (~170°) 45–50 ms before
///   release;
/// - elbow extension (~2300 °/s filtered) in the first half of arm
///   acceleration, nearly straight (~10°) at release, so that the sharp
///   internal-rotation peak at release (~7500 °/s raw, ~4600 filtered)
///   spins the hand about the humerus' long axis instead of whirling it
///   (which would put the hand node far beyond the ±120 g accelerometer);
/// - trunk flexion, pelvis tilt and horizontal adduction carry the arm
///   through release (ball ~37 m/s, hand ~29 m/s) and decelerate it over
///   the next ~100 ms: the ~1300 N distraction after release.
const PITCH_FAST: [Step; 19] = [
    (WR_FLEX, -0.1306, 0.0604, -17.92),
    (PELVIS_YAW, -0.1000, 0.3100, 95.00),
    (TRUNK_ROT, -0.2400, 0.2000, -30.00),
    (TRUNK_ROT, -0.0761, 0.1904, 26.76),
    (TRUNK_FLEX, -0.0340, 0.3264, -30.49),
    (TRUNK_FLEX, 0.0664, 0.0604, -16.81),
    (TRUNK_BEND, -0.0354, 0.1086, -17.96),
    (SH_ROT, -0.1439, 0.3738, -92.92),
    (SH_ROT, -0.0271, 0.0974, 15.02),
    (SH_ROT, -0.0009, 0.0422, 127.66),
    (SH_PLANE, 0.0012, 0.0559, 16.40),
    (SH_PLANE, 0.0409, 0.1451, 56.14),
    (SH_ELEV, -0.0356, 0.3688, -8.77),
    (EL_FLEX, -0.0227, 0.0735, -82.48),
    (WR_FLEX, 0.0048, 0.1331, 66.31),
    (EL_PRO, 0.0250, 0.1200, 70.00),
    (PELVIS_TILT, -0.0133, 0.1797, -17.92),
    // Follow-through.
    (SH_PLANE, 0.1479, 0.3578, 15.0),
    (EL_FLEX, 0.1836, 0.1430, 20.28),
];

/// Coordinates the pitch's recovery brings back to the set position.
const PITCH_RECOVERED: [usize; 12] = [
    SH_PLANE,
    SH_ELEV,
    SH_ROT,
    EL_FLEX,
    EL_CARRY,
    EL_PRO,
    WR_FLEX,
    TRUNK_FLEX,
    TRUNK_BEND,
    TRUNK_ROT,
    PELVIS_TILT,
    PELVIS_YAW,
];

impl Gesture {
    /// A fastball pitch whose ball release is at `release_s`.
    pub fn pitch(release_s: f64, p: &GestureParams, seed: u64) -> Self {
        let mut b = Build::new(rest_pose(), release_s, seed, p.variability);
        let k = b.time / p.intensity.max(0.05); // fast-phase duration factor
        let s = b.time * p.duration_scale.max(0.1); // slow-phase factor
        for (dof, mid, dur, delta) in PITCH_WINDUP {
            b.tr(dof, mid * s, dur * s, delta);
        }
        for (dof, mid, dur, delta) in PITCH_FAST {
            b.tr(dof, mid * k, dur * k, delta);
        }
        // Recovery to the set position.
        let rec = 0.45 + 0.5 * s;
        for d in PITCH_RECOVERED {
            b.back(d, rec + 0.25 * s, 0.8 * s);
        }
        let stride = 0.6;
        let base = [
            Track::constant(0.0),
            Track::constant(0.0),
            Track::constant(0.0)
                .then(Transition::centred(release_s - 0.224 * k, 0.56 * k, stride))
                .then(Transition::centred(
                    release_s + rec + 0.25 * s,
                    1.0 * s,
                    -stride,
                )),
        ];
        let start = b
            .coords
            .iter()
            .chain(base.iter())
            .filter_map(|t| t.active_span())
            .fold(f64::INFINITY, |a, (s0, _)| a.min(s0));
        let end = b
            .coords
            .iter()
            .chain(base.iter())
            .filter_map(|t| t.active_span())
            .fold(f64::NEG_INFINITY, |a, (_, e)| a.max(e));
        // The peak: the centre of the sharpest internal-rotation transition.
        let peak = b.coords[SH_ROT]
            .transitions
            .iter()
            .max_by(|x, y| x.peak_rate().total_cmp(&y.peak_rate()))
            .map_or(release_s, |t| t.start_s + 0.5 * t.duration_s);
        Gesture {
            kind: GestureKind::Pitch,
            coords: b.coords,
            base,
            instants: Instants {
                start_s: start,
                peak_s: peak,
                release_s: Some(release_s),
                end_s: end,
            },
        }
    }

    /// A batting swing whose bat speed peaks near `contact_s`.
    pub fn swing(contact_s: f64, p: &GestureParams, seed: u64) -> Self {
        let mut rest = [0.0; DOF];
        rest[PELVIS_YAW] = -90.0;
        rest[SH_PLANE] = 60.0;
        rest[SH_ELEV] = -40.0;
        rest[SH_ROT] = -20.0;
        rest[EL_FLEX] = 100.0;
        rest[EL_CARRY] = 10.0;
        rest[WR_FLEX] = -20.0;
        let mut b = Build::new(rest, contact_s, seed, p.variability);
        let k = b.time / p.intensity.max(0.05);
        let s = b.time * p.duration_scale.max(0.1);
        // Load: hands back.
        b.tr(SH_PLANE, -0.5 * s, 0.4 * s, -50.0);
        b.tr(TRUNK_ROT, -0.5 * s, 0.4 * s, -20.0);
        // Swing: pelvis, trunk, arm, wrists.
        b.tr(PELVIS_YAW, -0.07 * k, 0.26 * k, 75.0);
        b.tr(TRUNK_ROT, -0.04 * k, 0.16 * k, 40.0);
        b.tr(SH_PLANE, -0.03 * k, 0.15 * k, 50.0);
        b.tr(EL_FLEX, -0.02 * k, 0.12 * k, -60.0);
        b.tr(EL_PRO, 0.0, 0.1 * k, 70.0);
        b.tr(WR_FLEX, -0.005 * k, 0.08 * k, 50.0);
        let rec = 0.4 + 0.4 * s;
        for d in [SH_PLANE, EL_FLEX, EL_PRO, WR_FLEX, TRUNK_ROT, PELVIS_YAW] {
            b.back(d, rec + 0.3 * s, 0.8 * s);
        }
        let spans: Vec<_> = b.coords.iter().filter_map(|t| t.active_span()).collect();
        Gesture {
            kind: GestureKind::Swing,
            coords: b.coords,
            base: [
                Track::constant(0.0),
                Track::constant(0.0),
                Track::constant(0.0),
            ],
            instants: Instants {
                start_s: spans.iter().fold(f64::INFINITY, |a, s| a.min(s.0)),
                peak_s: contact_s,
                release_s: None,
                end_s: spans.iter().fold(f64::NEG_INFINITY, |a, s| a.max(s.1)),
            },
        }
    }

    /// The slow optical-comparison gesture starting at `start_s`: raise the
    /// arm sideways, roll it about its long axis, then lower it.
    pub fn arm_roll(start_s: f64, p: &GestureParams, seed: u64) -> Self {
        let mut rest = [0.0; DOF];
        rest[SH_ELEV] = -8.0;
        rest[EL_FLEX] = 10.0;
        rest[EL_CARRY] = 10.0;
        let mut b = Build::new(rest, start_s, seed, p.variability);
        let s = b.time * p.duration_scale.max(0.1) / p.intensity.max(0.05);
        // Rates stay inside the low-range gyroscopes' ±300 °/s.
        b.tr(SH_ELEV, 0.4 * s, 0.8 * s, -82.0);
        b.tr(SH_ROT, 1.3 * s, 0.8 * s, -60.0);
        b.tr(SH_ROT, 2.1 * s, 0.8 * s, 90.0);
        b.back(SH_ROT, 2.8 * s, 0.6 * s);
        b.back(SH_ELEV, 3.5 * s, 0.8 * s);
        let spans: Vec<_> = b.coords.iter().filter_map(|t| t.active_span()).collect();
        Gesture {
            kind: GestureKind::ArmRoll,
            coords: b.coords,
            base: [
                Track::constant(0.0),
                Track::constant(0.0),
                Track::constant(0.0),
            ],
            instants: Instants {
                start_s: spans.iter().fold(f64::INFINITY, |a, s| a.min(s.0)),
                peak_s: start_s + 2.1 * s,
                release_s: None,
                end_s: spans.iter().fold(f64::NEG_INFINITY, |a, s| a.max(s.1)),
            },
        }
    }
}
