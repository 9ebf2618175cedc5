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
    /// Relative spread of rates and durations from gesture to gesture.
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

/// Builder over degrees with per-gesture random spread.
struct Build {
    coords: Vec<Track>,
    rng: ChaCha8Rng,
    var: f64,
    t0: f64,
}

impl Build {
    fn new(rest_deg: [f64; DOF], t0: f64, seed: u64, var: f64) -> Self {
        Self {
            coords: rest_deg.iter().map(|d| Track::constant(d * D)).collect(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            var,
            t0,
        }
    }

    fn jitter(&mut self) -> f64 {
        if self.var <= 0.0 {
            return 1.0;
        }
        1.0 + self.var * (self.rng.random::<f64>() * 2.0 - 1.0)
    }

    /// Adds a transition of `delta_deg` centred at `mid` (relative to t0).
    fn tr(&mut self, dof: usize, mid: f64, dur: f64, delta_deg: f64) {
        let (jd, ja) = (self.jitter(), self.jitter());
        let t = Transition::centred(self.t0 + mid, dur * jd, delta_deg * ja * D);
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

impl Gesture {
    /// A fastball pitch whose ball release is at `release_s`.
    pub fn pitch(release_s: f64, p: &GestureParams, seed: u64) -> Self {
        let mut b = Build::new(rest_pose(), release_s, seed, p.variability);
        let k = 1.12 / p.intensity.max(0.05); // fast-phase duration factor
        let s = p.duration_scale.max(0.1); // slow-phase factor
        // Wind-up and early cocking: arm up, back and externally rotated.
        b.tr(SH_ELEV, -0.65 * s, 0.6 * s, -83.0);
        b.tr(SH_PLANE, -0.65 * s, 0.6 * s, -50.0);
        b.tr(SH_ROT, -0.6 * s, 0.6 * s, -85.0);
        b.tr(EL_FLEX, -0.65 * s, 0.6 * s, 72.0);
        b.tr(WR_FLEX, -0.13 * k, 0.14 * k, -40.0);
        // Stride and pelvis rotation (kinematic sequence: pelvis, trunk, arm).
        b.tr(PELVIS_YAW, -0.095 * k, 0.34 * k, 118.0);
        b.tr(TRUNK_ROT, -0.22 * k, 0.2 * k, -30.0);
        b.tr(TRUNK_ROT, -0.07 * k, 0.26 * k, 40.0);
        b.tr(TRUNK_FLEX, -0.025 * k, 0.2 * k, -45.0);
        b.tr(TRUNK_BEND, -0.05 * k, 0.24 * k, -22.0);
        // Late cocking to maximum external rotation, then arm acceleration.
        b.tr(SH_ROT, -0.12 * k, 0.17 * k, -80.0);
        b.tr(SH_ROT, -0.004 * k, 0.044 * k, 140.0);
        b.tr(SH_PLANE, -0.05 * k, 0.15 * k, 28.0);
        b.tr(SH_ELEV, -0.03 * k, 0.15 * k, -6.0);
        b.tr(EL_FLEX, -0.022 * k, 0.055 * k, -72.0);
        b.tr(WR_FLEX, -0.004 * k, 0.05 * k, 65.0);
        b.tr(EL_PRO, 0.03 * k, 0.08 * k, 60.0);
        // Follow-through and recovery to the set position.
        b.tr(SH_PLANE, 0.13 * k, 0.26 * k, 50.0);
        b.tr(EL_FLEX, 0.15 * k, 0.2 * k, 25.0);
        let rec = 0.45 + 0.5 * s;
        for d in [
            SH_PLANE, SH_ELEV, SH_ROT, EL_FLEX, EL_PRO, WR_FLEX, TRUNK_FLEX, TRUNK_BEND, TRUNK_ROT,
            PELVIS_YAW,
        ] {
            b.back(d, rec + 0.25 * s, 0.8 * s);
        }
        let stride = 0.6;
        let base = [
            Track::constant(0.0),
            Track::constant(0.0),
            Track::constant(0.0)
                .then(Transition::centred(release_s - 0.2 * k, 0.5 * k, stride))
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
        let peak = b.coords[SH_ROT].transitions[2].start_s
            + 0.5 * b.coords[SH_ROT].transitions[2].duration_s;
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
        let k = 1.0 / p.intensity.max(0.05);
        let s = p.duration_scale.max(0.1);
        // Load: hands back.
        b.tr(SH_PLANE, -0.5 * s, 0.4 * s, -50.0);
        b.tr(TRUNK_ROT, -0.5 * s, 0.4 * s, -20.0);
        // Swing: pelvis, trunk, arm, wrists.
        b.tr(PELVIS_YAW, -0.07 * k, 0.25 * k, 100.0);
        b.tr(TRUNK_ROT, -0.04 * k, 0.16 * k, 55.0);
        b.tr(SH_PLANE, -0.02 * k, 0.12 * k, 85.0);
        b.tr(EL_FLEX, -0.015 * k, 0.1 * k, -85.0);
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
        let s = p.duration_scale.max(0.1) / p.intensity.max(0.05);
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
