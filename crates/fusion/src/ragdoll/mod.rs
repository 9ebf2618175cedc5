//! The Rapier ragdoll driven by the measured accelerations and angular rates, with the
//! loads taken from the velocity changes *before* the constraint solver acts (thesis
//! §4.1.5–4.1.6), corrected per the ragdoll-method note:
//!
//! 1. every step, each segment gets the impulse m·(R·f + g − α × r − ω × (ω × r))·Δt at
//!    its centre of mass (the node's measurement moved to the CoM; α from consecutive
//!    gyro samples), and its angular velocity is set to the step's mid-step rotation (the
//!    two-sample coning rotation vector), its magnitude pre-warped so that Rapier's
//!    first-order substep rotations reproduce the exact angle; the linear velocity is
//!    started half a step back (leapfrog), so positions advance with v(t + Δt/2);
//! 2. the pre-solver Δv and Δω are recorded, then the engine steps and the solver
//!    enforces the joints and limits;
//! 3. at every compass update of the orientation filter the segments are turned to the
//!    filter's orientations and re-positioned along the chain so the joints hold (thesis
//!    Fig. 4.8).
//!
//! [`RagdollMode::Free`] lets the engine integrate between corrections (joints and
//! limits regularise the data); [`RagdollMode::PoseReset`] re-poses every step to the
//! filtered chain, exact in the noise-free limit.
//!
//! A held mass (the ball until release, the bat of a swing; a pitch's ball by default
//! when the skeleton holds nothing, see [`crate::kinetics::held`]) rides on its segment
//! in the kinetics, which load every joint proximal to it with its m·(a − g) and moments; the
//! engine's hand body carries only the hand. The engine's mass properties never enter
//! the loads (the inputs set each body's velocities), they only weight how the solver
//! shares a joint correction between the bodies, so a bat welded into the engine would
//! change the free ragdoll's pose corrections slightly but none of the formulas.

mod convert;
pub mod world;

pub use world::{
    EngineSettings, SkeletonWorld, finalize_mass_properties, integration_parameters, rapier_joint,
    segment_body,
};

use inkine_frames::Orientation;
use nalgebra::Vector3;

use crate::kinetics::direct::{KineticsSettings, chain_com_velocities, held_state, omega_dots};
use crate::kinetics::held::carried;
use crate::kinetics::input::{GestureInput, InputError, transfer_to_com};
use crate::kinetics::series::{FusionMode, FusionOutput, SegmentInstant, SeriesRecorder};
use crate::skeleton::{RootMount, Skeleton};
use convert::{from_rotation, from_vector, to_pose, to_vector};

/// How the ragdoll follows the data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum RagdollMode {
    /// Integrate freely; re-pose at compass updates only.
    #[default]
    Free,
    /// Re-pose to the filtered orientation chain every step.
    PoseReset,
}

/// Ragdoll configuration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RagdollSettings {
    /// Free or pose-reset.
    pub mode: RagdollMode,
    /// Engine parameters.
    pub engine: EngineSettings,
    /// α filtering.
    pub kinetics: KineticsSettings,
}

/// The angular velocity that makes Rapier's `substeps` first-order rotations (angle
/// 2·atan(|ω|h/2) each, h = Δt/substeps) add up to the rotation vector `phi_world`:
/// |ω'| = (2·substeps/Δt)·tan(|φ|/(2·substeps)).
pub fn prewarped_angvel(phi_world_rad: &Vector3<f64>, dt_s: f64, substeps: usize) -> Vector3<f64> {
    let angle = phi_world_rad.norm();
    if angle < 1e-300 {
        return Vector3::zeros();
    }
    let n = substeps.max(1) as f64;
    phi_world_rad * ((2.0 * n / dt_s) * (angle / (2.0 * n)).tan() / angle)
}

/// The rotation vector over one step from two gyro samples (body axes), with the
/// two-sample coning correction: (ω₀ + ω₁)Δt/2 + (ω₀ × ω₁)Δt²/12.
pub fn coning_rotation_vector(
    omega0: &Vector3<f64>,
    omega1: &Vector3<f64>,
    dt_s: f64,
) -> Vector3<f64> {
    (omega0 + omega1) * (0.5 * dt_s) + omega0.cross(omega1) * (dt_s * dt_s / 12.0)
}

/// A skeleton in the engine, ready to fuse gestures.
#[derive(Debug)]
pub struct Ragdoll {
    skeleton: Skeleton,
    settings: RagdollSettings,
    engine: SkeletonWorld,
    dt_s: f64,
}

impl Ragdoll {
    /// Builds the engine world of `skeleton` for steps of `dt_s` in the neutral pose.
    ///
    /// # Errors
    /// [`InputError::Skeleton`] for an invalid skeleton, [`InputError::SamplePeriod`] for
    /// a non-positive step.
    pub fn new(
        skeleton: Skeleton,
        settings: RagdollSettings,
        dt_s: f64,
    ) -> Result<Self, InputError> {
        skeleton.validate()?;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(InputError::SamplePeriod(dt_s));
        }
        let neutral = vec![Orientation::identity(); skeleton.len()];
        let engine = SkeletonWorld::new(&skeleton, &neutral, dt_s, &settings.engine);
        Ok(Self {
            skeleton,
            settings,
            engine,
            dt_s,
        })
    }

    /// The skeleton.
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The engine world (for inspection and the validation scenes).
    pub fn engine(&self) -> &SkeletonWorld {
        &self.engine
    }

    /// One bare engine step, nothing applied (the bench's reference).
    pub fn step_engine(&mut self) {
        self.engine.world.step();
    }

    /// Turns every segment to `orientations` and places it along the chain from the
    /// ground pivot, so that the joints hold (thesis Fig. 4.8). Velocities are kept.
    pub fn repose(&mut self, orientations: &[Orientation]) {
        let root = match self.skeleton.root {
            RootMount::Pinned => self.skeleton.ground_pivot_world_m,
            RootMount::Free => self
                .engine
                .world
                .bodies
                .get(self.engine.bodies[0])
                .map_or(self.skeleton.ground_pivot_world_m, |rb| {
                    from_vector(rb.position().translation)
                }),
        };
        let (joints, _) = self.skeleton.chain_positions_from(&root, orientations);
        for (i, h) in self.engine.bodies.iter().enumerate() {
            if let Some(rb) = self.engine.world.bodies.get_mut(*h) {
                rb.set_position(to_pose(&joints[i], &orientations[i]), true);
            }
        }
    }

    /// Current segment orientations in the engine.
    pub fn orientations(&self) -> Vec<Orientation> {
        self.engine
            .bodies
            .iter()
            .map(|h| {
                self.engine
                    .world
                    .bodies
                    .get(*h)
                    .map_or(Orientation::identity(), |rb| from_rotation(*rb.rotation()))
            })
            .collect()
    }

    /// Fuses a framed gesture, starting from the filter's orientations at its first
    /// sample.
    ///
    /// # Errors
    /// [`InputError`] when the input does not fit the skeleton, holds non-finite values
    /// or has a sample period other than the ragdoll's step.
    // Samples and segments index several parallel arrays at once.
    #[allow(clippy::needless_range_loop)]
    pub fn fuse(&mut self, input: &GestureInput) -> Result<FusionOutput, InputError> {
        input.validate(&self.skeleton)?;
        if (input.sample_period_s - self.dt_s).abs() > 1e-12 * self.dt_s {
            return Err(InputError::SamplePeriod(input.sample_period_s));
        }
        let skeleton = &self.skeleton;
        let n = input.len();
        let nseg = skeleton.len();
        let dt = self.dt_s;
        let substeps = self.settings.engine.solver_iterations.max(1);
        let omega_dot = omega_dots(input, &self.settings.kinetics);
        let carried = carried(skeleton, input, &self.settings.kinetics)?;
        let mut correction = vec![false; n];
        for &k in &input.correction_samples {
            if let Some(c) = correction.get_mut(k) {
                *c = true;
            }
        }
        let filter_pose = |k: usize| -> Vec<Orientation> {
            skeleton
                .segments
                .iter()
                .zip(&input.nodes)
                .map(|(s, node)| node.orientation[k] * s.node.segment_to_node)
                .collect()
        };
        let mode = self.settings.mode;
        let mut rec = SeriesRecorder::recording(
            skeleton,
            match mode {
                RagdollMode::Free => FusionMode::FreeRagdoll,
                RagdollMode::PoseReset => FusionMode::PoseResetRagdoll,
            },
            dt,
            n,
            self.settings.kinetics.recorded,
        );
        let mut instants: Vec<SegmentInstant> = Vec::with_capacity(nseg);
        let mut chain_v = Vec::with_capacity(nseg);
        let mut omegas = Vec::with_capacity(nseg);
        let mut joints = vec![Vector3::zeros(); nseg];
        let mut coms = vec![Vector3::zeros(); nseg];

        for k in 0..n {
            let reset = k == 0 || mode == RagdollMode::PoseReset || correction[k];
            let pose_k = if reset { Some(filter_pose(k)) } else { None };
            if let Some(q) = &pose_k {
                let root = match skeleton.root {
                    RootMount::Free if k > 0 => self
                        .engine
                        .world
                        .bodies
                        .get(self.engine.bodies[0])
                        .map_or(skeleton.ground_pivot_world_m, |rb| {
                            from_vector(rb.position().translation)
                        }),
                    _ => skeleton.ground_pivot_world_m,
                };
                let (j, _) = skeleton.chain_positions_from(&root, q);
                for (i, h) in self.engine.bodies.iter().enumerate() {
                    if let Some(rb) = self.engine.world.bodies.get_mut(*h) {
                        rb.set_position(to_pose(&j[i], &q[i]), true);
                    }
                }
            }
            // Segment motions at t_k in the engine's current orientation.
            instants.clear();
            for (i, s) in skeleton.segments.iter().enumerate() {
                let q = self
                    .engine
                    .world
                    .bodies
                    .get(self.engine.bodies[i])
                    .map_or(Orientation::identity(), |rb| from_rotation(*rb.rotation()));
                let node = &input.nodes[i];
                let motion = transfer_to_com(
                    s,
                    &s.node,
                    &q,
                    &node.specific_force_node_m_s2[k],
                    &node.omega_node_rad_s[k],
                    &omega_dot[i][k],
                    &skeleton.gravity_world_m_s2,
                );
                instants.push(SegmentInstant {
                    motion,
                    v_com_world_m_s: Vector3::zeros(),
                    delta_v_m_s: Vector3::zeros(),
                    delta_omega_rad_s: Vector3::zeros(),
                });
            }
            if let (true, Some(q)) = (k == 0 || mode == RagdollMode::PoseReset, &pose_k) {
                // Leapfrog start: v(t_k − Δt/2) = v(t_k) − a(t_k)·Δt/2 along the chain.
                omegas.clear();
                omegas.extend(instants.iter().map(|s| s.motion.omega_world_rad_s));
                chain_com_velocities(skeleton, q, &omegas, &mut chain_v);
                for (i, h) in self.engine.bodies.iter().enumerate() {
                    if let Some(rb) = self.engine.world.bodies.get_mut(*h) {
                        rb.set_linvel(
                            to_vector(
                                &(chain_v[i] - instants[i].motion.a_com_world_m_s2 * (0.5 * dt)),
                            ),
                            true,
                        );
                        rb.set_angvel(to_vector(&instants[i].motion.omega_world_rad_s), true);
                    }
                }
            }
            // Positions at t_k, then the inputs.
            for (i, s) in skeleton.segments.iter().enumerate() {
                let Some(rb) = self.engine.world.bodies.get_mut(self.engine.bodies[i]) else {
                    continue;
                };
                let pose = *rb.position();
                let q = from_rotation(pose.rotation);
                let origin = from_vector(pose.translation);
                coms[i] = origin + q * s.com_m;
                let parent_end = if i == 0 && skeleton.root == RootMount::Pinned {
                    skeleton.ground_pivot_world_m
                } else {
                    // Filled below from the parent's pose; placeholder for the first pass.
                    origin
                };
                joints[i] = 0.5 * (parent_end + origin);
                let inst = &mut instants[i];
                let v_prev = from_vector(rb.linvel());
                let w_prev = from_vector(rb.angvel());
                rb.apply_impulse(
                    to_vector(&(inst.motion.a_com_world_m_s2 * (s.mass_kg * dt))),
                    true,
                );
                let node = &input.nodes[i];
                let k1 = (k + 1).min(n - 1);
                let phi_node = coning_rotation_vector(
                    &node.omega_node_rad_s[k],
                    &node.omega_node_rad_s[k1],
                    dt,
                );
                let node_to_world = q * s.node.segment_to_node.inverse();
                let w_set = prewarped_angvel(&(node_to_world * phi_node), dt, substeps);
                rb.set_angvel(to_vector(&w_set), true);
                inst.delta_v_m_s = from_vector(rb.linvel()) - v_prev;
                inst.delta_omega_rad_s = w_set - w_prev;
                inst.v_com_world_m_s = v_prev + inst.delta_v_m_s * 0.5;
            }
            for i in 1..nseg {
                if let Some(parent) = self.engine.world.bodies.get(self.engine.bodies[i - 1]) {
                    let pose = *parent.position();
                    let anchor =
                        from_vector(pose * to_vector(&skeleton.segments[i - 1].distal_joint_m));
                    let own = from_vector(
                        self.engine
                            .world
                            .bodies
                            .get(self.engine.bodies[i])
                            .map_or(pose.translation, |rb| rb.position().translation),
                    );
                    joints[i] = 0.5 * (anchor + own);
                }
            }
            let held = held_state(carried.as_ref(), k, &instants, &joints, &coms);
            rec.record(skeleton, &instants, &joints, &coms, held.as_ref());
            self.engine.world.step();
        }
        Ok(rec.finish())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prewarp_reproduces_the_angle_over_substeps() {
        let dt = 1e-3;
        let phi = Vector3::new(0.05, -0.1, 0.08);
        for n in [1, 4] {
            let w = prewarped_angvel(&phi, dt, n);
            let per = 2.0 * (w.norm() * dt / n as f64 / 2.0).atan();
            assert!((per * n as f64 - phi.norm()).abs() < 1e-15);
            assert!((w.normalize() - phi.normalize()).norm() < 1e-15);
        }
    }

    #[test]
    fn coning_is_exact_for_a_constant_rate() {
        let w = Vector3::new(3.0, -2.0, 1.0);
        assert!((coning_rotation_vector(&w, &w, 1e-3) - w * 1e-3).norm() < 1e-18);
    }
}
