//! What the hand carries during a fused gesture, and until when: the skeleton's own held
//! mass (a bat for the whole swing, or a ball until the input's release sample), or,
//! for a skeleton that holds nothing, a pitch's ball until release found from the fused
//! kinematics alone (the peak of the hand's speed, as the pitch statistics find it) —
//! never from any truth. Every fusion mode asks [`carried`] once per gesture, so the
//! direct path and both ragdolls load the arm with the same ball over the same samples.

use super::direct::{KineticsSettings, fuse_direct};
use super::input::{GestureInput, InputError};
use crate::skeleton::{BALL_MASS_KG, BALL_RADIUS_M, HeldMass, SegmentKind, Skeleton};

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

/// The sample of peak hand speed of a gesture fused by the direct path with an empty
/// hand: the ball-release instant of a pitch as the pitch statistics define it. `None`
/// without a hand segment or samples.
///
/// # Errors
/// [`InputError`] when the input does not fit the skeleton.
pub fn release_at_peak_hand_speed(
    skeleton: &Skeleton,
    input: &GestureInput,
    settings: &KineticsSettings,
) -> Result<Option<usize>, InputError> {
    let Some(hand) = skeleton.index_of(SegmentKind::Hand) else {
        return Ok(None);
    };
    let mut empty = skeleton.clone();
    empty.held = None;
    let settings = KineticsSettings {
        pitch_ball: None,
        ..*settings
    };
    let out = fuse_direct(&empty, input, &settings)?;
    let p = &out.segments[hand].linear_momentum_world_n_s;
    Ok(p.iter()
        .enumerate()
        .max_by(|a, b| a.1.norm_squared().total_cmp(&b.1.norm_squared()))
        .map(|(k, _)| k))
}

/// What the hand carries in this gesture: the skeleton's held mass with the input's
/// release sample, else (no held mass, a hand, and `settings.pitch_ball` set) the ball
/// until the input's release sample or, without one, the peak hand speed.
///
/// # Errors
/// [`InputError`] when the input does not fit the skeleton.
pub fn carried(
    skeleton: &Skeleton,
    input: &GestureInput,
    settings: &KineticsSettings,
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
        None => release_at_peak_hand_speed(skeleton, input, settings)?,
    };
    Ok(Some(Carried {
        mass: ball.in_hand(hand, skeleton.segments[hand].length_m),
        release_sample,
    }))
}
