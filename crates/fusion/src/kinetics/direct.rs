//! The direct Newton–Euler path: joint loads from the filtered orientations and the
//! measured accelerations and rates, with no physics engine. Beside the ragdoll it shows
//! what the engine adds; in the noise-free limit with perfect placement it is exact.

use inkine_frames::Orientation;
use nalgebra::Vector3;

use super::held::{Ball, Carried, carried_with, grip_velocity, peak_speed_sample};
use super::input::{GestureInput, InputError, omega_dot_node, transfer_to_com, zero_phase_lowpass};
use super::newton_euler::HeldState;
use super::series::{FusionMode, FusionOutput, Recorded, SegmentInstant, SeriesRecorder};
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
    /// Which series the output holds ([`Recorded::Essential`] skips the per-sample work
    /// of the series nobody downstream of the statistics reads). Default: all.
    pub recorded: Recorded,
}

impl Default for KineticsSettings {
    fn default() -> Self {
        Self {
            alpha_lowpass_hz: None,
            pitch_ball: Some(Ball::BASEBALL),
            recorded: Recorded::All,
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

/// The chain's kinematics at one sample as the direct path derives them from the input,
/// in buffers kept across samples (no allocation per sample). Sample by sample, in
/// order from 0: a free root integrates its pivot's velocity from the samples before.
pub(crate) struct ChainKinematics {
    /// Segment-to-world orientations.
    pub orientations: Vec<Orientation>,
    /// Joint centres (and the tip), world, m.
    pub joints: Vec<Vector3<f64>>,
    /// Centres of mass, world, m.
    pub coms: Vec<Vector3<f64>>,
    /// The segments' instants, as the recorder takes them.
    pub instants: Vec<SegmentInstant>,
    omegas: Vec<Vector3<f64>>,
    velocities: Vec<Vector3<f64>>,
    v_pivot: Vector3<f64>,
    a_pivot_prev: Option<Vector3<f64>>,
}

impl ChainKinematics {
    /// Empty buffers for `skeleton`, before sample 0.
    pub fn new(skeleton: &Skeleton) -> Self {
        let n = skeleton.len();
        Self {
            orientations: Vec::with_capacity(n),
            joints: Vec::with_capacity(n + 1),
            coms: Vec::with_capacity(n),
            instants: Vec::with_capacity(n),
            omegas: Vec::with_capacity(n),
            velocities: Vec::with_capacity(n),
            v_pivot: Vector3::zeros(),
            a_pivot_prev: None,
        }
    }

    /// Fills the buffers for sample `k` (the samples must come in order from 0);
    /// `omega_dot` is [`omega_dots`] of the input.
    pub fn advance(
        &mut self,
        skeleton: &Skeleton,
        input: &GestureInput,
        omega_dot: &[Vec<Vector3<f64>>],
        k: usize,
    ) {
        let dt = input.sample_period_s;
        self.orientations.clear();
        self.orientations.extend(
            skeleton
                .segments
                .iter()
                .zip(&input.nodes)
                .map(|(s, node)| node.orientation[k] * s.node.segment_to_node),
        );
        skeleton.chain_positions_into(
            &skeleton.ground_pivot_world_m,
            &self.orientations,
            &mut self.joints,
            &mut self.coms,
        );
        self.instants.clear();
        for (i, s) in skeleton.segments.iter().enumerate() {
            let node = &input.nodes[i];
            let motion = transfer_to_com(
                s,
                &s.node,
                &self.orientations[i],
                &node.specific_force_node_m_s2[k],
                &node.omega_node_rad_s[k],
                &omega_dot[i][k],
                &skeleton.gravity_world_m_s2,
            );
            self.instants.push(SegmentInstant {
                motion,
                v_com_world_m_s: Vector3::zeros(),
                delta_v_m_s: motion.a_com_world_m_s2 * dt,
                delta_omega_rad_s: motion.alpha_world_rad_s2 * dt,
            });
        }
        self.omegas.clear();
        self.omegas
            .extend(self.instants.iter().map(|s| s.motion.omega_world_rad_s));
        chain_com_velocities(
            skeleton,
            &self.orientations,
            &self.omegas,
            &mut self.velocities,
        );
        // A free root moves: integrate its pivot's acceleration (trapezoid), starting at
        // rest at the framed start.
        if skeleton.root == RootMount::Free {
            let a_pivot = {
                let m = &self.instants[0].motion;
                let d = self.coms[0] - self.joints[0];
                let w = m.omega_world_rad_s;
                m.a_com_world_m_s2 - m.alpha_world_rad_s2.cross(&d) - w.cross(&w.cross(&d))
            };
            if let Some(prev) = self.a_pivot_prev {
                self.v_pivot += (a_pivot + prev) * (0.5 * dt);
            }
            self.a_pivot_prev = Some(a_pivot);
        }
        for (inst, v) in self.instants.iter_mut().zip(&self.velocities) {
            inst.v_com_world_m_s = *v + self.v_pivot;
        }
    }
}

/// [`ChainKinematics`] of every sample of a gesture, kept: the release search of a
/// pitch ([`super::held::carried`]) and the loads both read them, and deriving them
/// once is what the direct path saves over a second pass.
struct GestureKinematics {
    segments: usize,
    instants: Vec<SegmentInstant>,
    joints: Vec<Vector3<f64>>,
    coms: Vec<Vector3<f64>>,
}

impl GestureKinematics {
    fn of(skeleton: &Skeleton, input: &GestureInput, omega_dot: &[Vec<Vector3<f64>>]) -> Self {
        let (n, segments) = (input.len(), skeleton.len());
        let mut all = Self {
            segments,
            instants: Vec::with_capacity(n * segments),
            joints: Vec::with_capacity(n * (segments + 1)),
            coms: Vec::with_capacity(n * segments),
        };
        let mut chain = ChainKinematics::new(skeleton);
        for k in 0..n {
            chain.advance(skeleton, input, omega_dot, k);
            all.instants.extend_from_slice(&chain.instants);
            all.joints.extend_from_slice(&chain.joints);
            all.coms.extend_from_slice(&chain.coms);
        }
        all
    }

    /// Sample `k`: (instants, joint centres with the tip, CoMs).
    fn at(&self, k: usize) -> (&[SegmentInstant], &[Vector3<f64>], &[Vector3<f64>]) {
        let s = self.segments;
        (
            &self.instants[k * s..(k + 1) * s],
            &self.joints[k * (s + 1)..(k + 1) * (s + 1)],
            &self.coms[k * s..(k + 1) * s],
        )
    }
}

/// Fuses a gesture by direct Newton–Euler.
///
/// # Errors
/// [`InputError`] when the input does not fit the skeleton or holds non-finite values.
pub fn fuse_direct(
    skeleton: &Skeleton,
    input: &GestureInput,
    settings: &KineticsSettings,
) -> Result<FusionOutput, InputError> {
    input.validate(skeleton)?;
    let n = input.len();
    let omega_dot = omega_dots(input, settings);
    let kinematics = GestureKinematics::of(skeleton, input, &omega_dot);
    // The empty-handed search for release reads the ball's grip point, which the
    // kinematics already hold (a held mass does not change them).
    let carried = carried_with(skeleton, input, settings, |hand| {
        Ok(peak_speed_sample((0..n).map(|k| {
            let (instants, joints, coms) = kinematics.at(k);
            grip_velocity(skeleton, hand, instants, joints, coms)
        })))
    })?;
    let mut rec = SeriesRecorder::recording(
        skeleton,
        FusionMode::Direct,
        input.sample_period_s,
        n,
        settings.recorded,
    );
    for k in 0..n {
        let (instants, joints, coms) = kinematics.at(k);
        let held = held_state(carried.as_ref(), k, instants, joints, coms);
        rec.record(skeleton, instants, joints, coms, held.as_ref());
    }
    Ok(rec.finish())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinetics::NodeStream;
    use crate::kinetics::held::release_at_peak_ball_speed;
    use crate::skeleton::{Anthropometrics, BodyTable, SegmentKind, SessionPlacement};
    use core::f64::consts::PI;
    use nalgebra::UnitQuaternion;

    /// Every segment turning about an axis of its own, faster toward the hand, the
    /// rates rising and falling once over `n` samples (not a physical throw: the paths
    /// under test only need varied, finite motion).
    fn whip(n: usize) -> (Skeleton, GestureInput) {
        let skeleton = Skeleton::pitcher(
            &Anthropometrics::default(),
            BodyTable::DeLeva,
            &SessionPlacement::default(),
        )
        .expect("valid");
        let dt = 1e-3;
        let nodes = (0..skeleton.len())
            .map(|i| {
                let gain = 1.0 + i as f64;
                let axis = Vector3::new(1.0, 0.3 * i as f64, -0.2).normalize();
                let rate = |k: usize| gain * 20.0 * (PI * k as f64 / n as f64).sin().powi(3);
                let mut angle = 0.0;
                let mut stream = NodeStream::default();
                for k in 0..n {
                    angle += rate(k) * dt;
                    stream
                        .orientation
                        .push(UnitQuaternion::from_scaled_axis(axis * angle));
                    stream.omega_node_rad_s.push(axis * rate(k));
                    stream.specific_force_node_m_s2.push(Vector3::new(
                        0.5 * i as f64,
                        9.8,
                        rate(k),
                    ));
                }
                stream
            })
            .collect();
        let input = GestureInput {
            sample_period_s: dt,
            nodes,
            correction_samples: Vec::new(),
            release_sample: None,
        };
        (skeleton, input)
    }

    #[test]
    fn release_is_the_empty_handed_fusions_peak_ball_speed() {
        let (skeleton, input) = whip(400);
        let settings = KineticsSettings::default();
        let empty_hand = KineticsSettings {
            pitch_ball: None,
            ..settings
        };
        let empty = fuse_direct(&skeleton, &input, &empty_hand).expect("fuses");
        let hand = skeleton.index_of(SegmentKind::Hand).expect("hand");
        // The grip point's velocity from the output's own series: the hand's CoM
        // velocity plus ω × the CoM-to-grip lever.
        let h = &empty.segments[hand];
        let model = &skeleton.segments[hand];
        let grip = crate::skeleton::HeldMass::ball(hand, model.length_m).position_m;
        let v = |k: usize| {
            h.linear_momentum_world_n_s[k] / model.mass_kg
                + h.omega_world_rad_s[k].cross(&(h.orientation[k] * (grip - model.com_m)))
        };
        let expected = (0..h.linear_momentum_world_n_s.len())
            .max_by(|&a, &b| v(a).norm_squared().total_cmp(&v(b).norm_squared()))
            .expect("samples");
        assert!(expected > 0 && expected < 399, "peak inside: {expected}");
        let found = release_at_peak_ball_speed(&skeleton, &input, &settings).expect("fits");
        assert_eq!(found, Some(expected));
        // The fusion with the ball carries it until exactly that sample.
        let with_ball = fuse_direct(&skeleton, &input, &settings).expect("fuses");
        let wrist = skeleton.len() - 1;
        let force = |o: &FusionOutput, k: usize| o.joints[wrist].force_world_n[k];
        assert_ne!(force(&with_ball, expected - 1), force(&empty, expected - 1));
        assert_eq!(force(&with_ball, expected), force(&empty, expected));
    }

    #[test]
    fn essential_recording_keeps_its_series_bit_for_bit() {
        let (skeleton, input) = whip(300);
        let all = fuse_direct(&skeleton, &input, &KineticsSettings::default()).expect("fuses");
        let lean_settings = KineticsSettings {
            recorded: Recorded::Essential,
            ..KineticsSettings::default()
        };
        let lean = fuse_direct(&skeleton, &input, &lean_settings).expect("fuses");
        assert_eq!((lean.len(), lean.mode), (300, FusionMode::Direct));
        for (a, b) in all.segments.iter().zip(&lean.segments) {
            assert_eq!(a.kind, b.kind);
            assert_eq!(a.orientation, b.orientation);
            assert_eq!(a.omega_world_rad_s, b.omega_world_rad_s);
            assert_eq!(a.linear_momentum_world_n_s, b.linear_momentum_world_n_s);
            assert_eq!(a.com_world_m.len(), 300);
            assert!(b.com_world_m.is_empty() && b.alpha_world_rad_s2.is_empty());
            assert!(b.torque_about_joint_world_n_m.is_empty());
            assert!(b.angular_momentum_world_n_m_s.is_empty());
            assert!(b.force_pre_solver_world_n.is_empty() && b.delta_v_pre_solver_m_s.is_empty());
        }
        for (a, b) in all.joints.iter().zip(&lean.joints) {
            assert_eq!(a.kind, b.kind);
            assert_eq!(a.centre_world_m, b.centre_world_m);
            assert_eq!(a.force_world_n, b.force_world_n);
            assert_eq!(a.moment_world_n_m, b.moment_world_n_m);
            assert!(b.force_proximal_n.is_empty() && b.moment_distal_n_m.is_empty());
            assert!(b.momentum_distal_chain_world_n_s.is_empty());
        }
    }
}
