//! What the hand carries during a fused gesture, and until when: the skeleton's own held
//! mass (a bat for the whole swing, or a ball until the input's release sample), or,
//! for a skeleton that holds nothing, a pitch's ball until release found from the fused
//! kinematics alone (the peak speed of the ball's grip point in the fingers, as the pitch
//! statistics find it) — never from any truth. Not the peak of the hand's own speed: in
//! recorded fastballs the hand is fastest 8–17 ms before release, while the fingers
//! still whip the ball forward about the wrist and the humerus. Every fusion mode asks [`carried`] once per gesture, so the
//! direct path and both ragdolls load the arm with the same ball over the same samples.

use super::direct::{ChainKinematics, KineticsSettings, omega_dots};
use super::input::{GestureInput, InputError};
use super::series::SegmentInstant;
use crate::skeleton::{BALL_MASS_KG, BALL_RADIUS_M, HeldMass, SegmentKind, Skeleton};
use nalgebra::Vector3;

/// A ball a pitcher holds until release.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Radius, m.
    pub radius_m: f64,
}

impl Ball {
    /// A regulation baseball.
    pub const BASEBALL: Ball = Ball {
        mass_kg: BALL_MASS_KG,
        radius_m: BALL_RADIUS_M,
    };

    /// This ball in the fingers of the hand ([`HeldMass::ball`]'s grip).
    pub fn in_hand(&self, hand_segment: usize, hand_length_m: f64) -> HeldMass {
        let mut held = HeldMass::ball(hand_segment, hand_length_m);
        held.mass_kg = self.mass_kg;
        held.position_m.z = self.radius_m;
        held.inertia_kg_m2 =
            nalgebra::Matrix3::identity() * (0.4 * self.mass_kg * self.radius_m.powi(2));
        held
    }
}

/// The mass the fusion carries on a segment, and the first sample without it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Carried {
    /// The mass.
    pub mass: HeldMass,
    /// The first sample at which it is no longer held (`None`: held throughout).
    pub release_sample: Option<usize>,
}

impl Carried {
    /// Whether the mass is held at sample `k`.
    pub fn held_at(&self, k: usize) -> bool {
        self.release_sample.is_none_or(|r| k < r)
    }
}

/// The sample of peak speed of the ball's grip point ([`HeldMass::ball`]'s place in
/// the fingers) of a gesture fused by the direct path with an empty hand: the
/// ball-release instant of a pitch as the pitch statistics define it. `None` without a
/// hand segment or samples.
///
/// Only the chain's kinematics are derived (the hand's velocity is that of the fused
/// output's `linear_momentum_world_n_s`, which a held mass does not change): no loads
/// and no series are computed for a search that reads one vector per sample.
///
/// # Errors
/// [`InputError`] when the input does not fit the skeleton.
pub fn release_at_peak_ball_speed(
    skeleton: &Skeleton,
    input: &GestureInput,
    settings: &KineticsSettings,
) -> Result<Option<usize>, InputError> {
    let Some(hand) = skeleton.index_of(SegmentKind::Hand) else {
        return Ok(None);
    };
    input.validate(skeleton)?;
    let omega_dot = omega_dots(input, settings);
    let mut chain = ChainKinematics::new(skeleton);
    Ok(peak_speed_sample((0..input.len()).map(|k| {
        chain.advance(skeleton, input, &omega_dot, k);
        grip_velocity(skeleton, hand, &chain.instants, &chain.joints, &chain.coms)
    })))
}

/// World velocity of the ball's grip point on segment `hand` at one instant of the
/// chain (its segments' instants, joint centres and centres of mass), m/s.
pub(crate) fn grip_velocity(
    skeleton: &Skeleton,
    hand: usize,
    instants: &[SegmentInstant],
    joints: &[Vector3<f64>],
    coms: &[Vector3<f64>],
) -> Vector3<f64> {
    let (Some(s), Some(i), Some(j), Some(c)) = (
        skeleton.segments.get(hand),
        instants.get(hand),
        joints.get(hand),
        coms.get(hand),
    ) else {
        return Vector3::zeros();
    };
    let grip = HeldMass::ball(hand, s.length_m).position_m;
    let at = j + i.motion.orientation * grip;
    i.v_com_world_m_s + i.motion.omega_world_rad_s.cross(&(at - c))
}

/// The sample of the largest speed of a series of velocities (the last of equal ones),
/// `None` for an empty one.
pub(crate) fn peak_speed_sample(velocities: impl Iterator<Item = Vector3<f64>>) -> Option<usize> {
    velocities
        .enumerate()
        .max_by(|a, b| a.1.norm_squared().total_cmp(&b.1.norm_squared()))
        .map(|(k, _)| k)
}

/// What the hand carries in this gesture: the skeleton's held mass with the input's
/// release sample, else (no held mass, a hand, and `settings.pitch_ball` set) the ball
/// until the input's release sample or, without one, the peak ball speed.
///
/// # Errors
/// [`InputError`] when the input does not fit the skeleton.
pub fn carried(
    skeleton: &Skeleton,
    input: &GestureInput,
    settings: &KineticsSettings,
) -> Result<Option<Carried>, InputError> {
    carried_with(skeleton, input, settings, |_| {
        release_at_peak_ball_speed(skeleton, input, settings)
    })
}

/// [`carried`] with the search for the peak ball speed given: `release(hand)` is what
/// [`release_at_peak_ball_speed`] would return, for a fusion that has the chain's
/// kinematics already. It is only asked when the input gives no release sample.
pub(crate) fn carried_with(
    skeleton: &Skeleton,
    input: &GestureInput,
    settings: &KineticsSettings,
    release: impl FnOnce(usize) -> Result<Option<usize>, InputError>,
) -> Result<Option<Carried>, InputError> {
    if let Some(mass) = skeleton.held {
        return Ok(Some(Carried {
            mass,
            release_sample: input.release_sample,
        }));
    }
    let (Some(ball), Some(hand)) = (settings.pitch_ball, skeleton.index_of(SegmentKind::Hand))
    else {
        return Ok(None);
    };
    let release_sample = match input.release_sample {
        Some(r) => Some(r),
        None => release(hand)?,
    };
    Ok(Some(Carried {
        mass: ball.in_hand(hand, skeleton.segments[hand].length_m),
        release_sample,
    }))
}
