//! The direct Newton–Euler path: joint loads from the filtered orientations and the
//! measured accelerations and rates, with no physics engine. Beside the ragdoll it shows
//! what the engine adds; in the noise-free limit with perfect placement it is exact.

use inkine_frames::Orientation;
use nalgebra::Vector3;

use super::held::{Ball, Carried, carried};
use super::input::{GestureInput, InputError, omega_dot_node, transfer_to_com, zero_phase_lowpass};
use super::newton_euler::HeldState;
use super::series::{FusionMode, FusionOutput, SegmentInstant, SeriesRecorder};
use crate::skeleton::{RootMount, Skeleton};

/// Settings shared by every fusion path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KineticsSettings {
    /// Zero-phase low-pass of the gyro before it is differentiated for α, Hz; `None`
    /// differentiates the raw samples. The ragdoll-method note measured 30–40 % less α
    /// noise at 200 Hz with no measurable bias.
    pub alpha_lowpass_hz: Option<f64>,
    /// The ball of a pitch: a skeleton that holds nothing (`held` is `None`) carries it
    /// in the hand until the input's release sample or, without one, until the peak hand
    /// speed ([`super::held::carried`]). `None` fuses an empty hand. Default: a
    /// regulation baseball.
    pub pitch_ball: Option<Ball>,
}

impl Default for KineticsSettings {
    fn default() -> Self {
        Self {
            alpha_lowpass_hz: None,
            pitch_ball: Some(Ball::BASEBALL),
        }
    }
}

/// ω̇ in node axes for every node (optionally from the low-passed gyro).
pub fn omega_dots(input: &GestureInput, settings: &KineticsSettings) -> Vec<Vec<Vector3<f64>>> {
    let dt = input.sample_period_s;
    input
        .nodes
        .iter()
        .map(|n| match settings.alpha_lowpass_hz {
            Some(fc) => omega_dot_node(&zero_phase_lowpass(&n.omega_node_rad_s, dt, fc), dt),
            None => omega_dot_node(&n.omega_node_rad_s, dt),
        })
        .collect()
}

/// CoM velocities of the chain hung from the fixed ground pivot, from segment
/// orientations and angular velocities (world), m/s.
pub fn chain_com_velocities(
    skeleton: &Skeleton,
    orientations: &[Orientation],
    omegas_world_rad_s: &[Vector3<f64>],
    out: &mut Vec<Vector3<f64>>,
) {
    out.clear();
    let mut v_joint = Vector3::zeros();
    for ((s, q), w) in skeleton
        .segments
        .iter()
        .zip(orientations)
        .zip(omegas_world_rad_s)
    {
        out.push(v_joint + w.cross(&(q * s.com_m)));
        v_joint += w.cross(&(q * s.distal_joint_m));
    }
}

/// The carried mass's state on its segment, while it is held at sample `k`.
pub(crate) fn held_state(
    carried: Option<&Carried>,
    k: usize,
    instants: &[SegmentInstant],
    joint_centres: &[Vector3<f64>],
    coms: &[Vector3<f64>],
) -> Option<HeldState> {
    let c = carried?;
    if !c.held_at(k) {
        return None;
    }
    let h = c.mass;
    let m = &instants.get(h.segment)?.motion;
    let b = joint_centres[h.segment] + m.orientation * h.position_m;
    let d = b - coms[h.segment];
    let w = m.omega_world_rad_s;
    Some(HeldState {
        segment: h.segment,
        mass_kg: h.mass_kg,
        position_world_m: b,
        a_world_m_s2: m.a_com_world_m_s2 + m.alpha_world_rad_s2.cross(&d) + w.cross(&w.cross(&d)),
        inertia_world_kg_m2: super::newton_euler::world_inertia(&h.inertia_kg_m2, &m.orientation),
    })
}

/// Fuses a gesture by direct Newton–Euler.
///
/// # Errors
/// [`InputError`] when the input does not fit the skeleton or holds non-finite values.
// Samples and segments index several parallel arrays at once.
#[allow(clippy::needless_range_loop)]
pub fn fuse_direct(
    skeleton: &Skeleton,
    input: &GestureInput,
    settings: &KineticsSettings,
) -> Result<FusionOutput, InputError> {
    input.validate(skeleton)?;
    let carried = carried(skeleton, input, settings)?;
    let n = input.len();
    let dt = input.sample_period_s;
    let omega_dot = omega_dots(input, settings);
    let mut rec = SeriesRecorder::new(skeleton, FusionMode::Direct, dt, n);
    let mut orientations = Vec::with_capacity(skeleton.len());
    let mut omegas = Vec::with_capacity(skeleton.len());
    let mut velocities = Vec::with_capacity(skeleton.len());
    let mut instants = Vec::with_capacity(skeleton.len());
    let mut v_pivot = Vector3::zeros();
    let mut a_pivot_prev: Option<Vector3<f64>> = None;
    for k in 0..n {
        orientations.clear();
        orientations.extend(
            skeleton
                .segments
                .iter()
                .zip(&input.nodes)
                .map(|(s, node)| node.orientation[k] * s.node.segment_to_node),
        );
        let (joints, coms) = skeleton.chain_positions(&orientations);
        instants.clear();
        for (i, s) in skeleton.segments.iter().enumerate() {
            let node = &input.nodes[i];
            let motion = transfer_to_com(
                s,
                &s.node,
                &orientations[i],
                &node.specific_force_node_m_s2[k],
                &node.omega_node_rad_s[k],
                &omega_dot[i][k],
                &skeleton.gravity_world_m_s2,
            );
            instants.push(SegmentInstant {
                motion,
                v_com_world_m_s: Vector3::zeros(),
                delta_v_m_s: motion.a_com_world_m_s2 * dt,
                delta_omega_rad_s: motion.alpha_world_rad_s2 * dt,
            });
        }
        omegas.clear();
        omegas.extend(instants.iter().map(|s| s.motion.omega_world_rad_s));
        chain_com_velocities(skeleton, &orientations, &omegas, &mut velocities);
        // A free root moves: integrate its pivot's acceleration (trapezoid), starting at
        // rest at the framed start.
        let a_pivot = {
            let m = &instants[0].motion;
            let d = coms[0] - joints[0];
            let w = m.omega_world_rad_s;
            m.a_com_world_m_s2 - m.alpha_world_rad_s2.cross(&d) - w.cross(&w.cross(&d))
        };
        if skeleton.root == RootMount::Free {
            if let Some(prev) = a_pivot_prev {
                v_pivot += (a_pivot + prev) * (0.5 * dt);
            }
            a_pivot_prev = Some(a_pivot);
        }
        for (inst, v) in instants.iter_mut().zip(&velocities) {
            inst.v_com_world_m_s = *v + v_pivot;
        }
        let held = held_state(carried.as_ref(), k, &instants, &joints, &coms);
        rec.record(skeleton, &instants, &joints, &coms, held.as_ref());
    }
    Ok(rec.finish())
}
