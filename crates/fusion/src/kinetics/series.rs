//! The 1 kHz output series of a fused gesture and the recorder that fills them one
//! instant at a time, whichever path (ragdoll or direct) produced the instant.

use inkine_frames::Orientation;
use nalgebra::Vector3;

use super::input::SegmentMotion;
use super::newton_euler::{HeldState, JointLoad, joint_loads, world_inertia};
use crate::skeleton::{JointKind, SegmentKind, Skeleton, parallel_axis};

/// How a gesture was fused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FusionMode {
    /// The constrained ragdoll, integrating freely between compass corrections.
    FreeRagdoll,
    /// The ragdoll re-posed every step to the filtered orientation chain.
    PoseResetRagdoll,
    /// Newton–Euler on the filtered orientations, without the physics engine.
    Direct,
}

impl FusionMode {
    /// Lower-case name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::FreeRagdoll => "free_ragdoll",
            Self::PoseResetRagdoll => "pose_reset_ragdoll",
            Self::Direct => "direct",
        }
    }
}

/// Per-segment series, world frame unless named otherwise.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SegmentSeries {
    /// Which segment (`None` only for a default value).
    pub kind: Option<SegmentKind>,
    /// Segment-to-world orientation.
    pub orientation: Vec<Orientation>,
    /// Centre of mass, m.
    pub com_world_m: Vec<Vector3<f64>>,
    /// Angular velocity, rad/s.
    pub omega_world_rad_s: Vec<Vector3<f64>>,
    /// Angular acceleration (from the gyro), rad/s².
    pub alpha_world_rad_s2: Vec<Vector3<f64>>,
    /// Pre-solver force m·Δv/Δt (thesis eq. 4.8), N.
    pub force_pre_solver_world_n: Vec<Vector3<f64>>,
    /// Torque J·α about the proximal joint centre, J by the parallel-axis theorem
    /// (thesis eqs. 4.9–4.10), N·m.
    pub torque_about_joint_world_n_m: Vec<Vector3<f64>>,
    /// Linear momentum m·v of the CoM (the thesis' "impulse"), N·s.
    pub linear_momentum_world_n_s: Vec<Vector3<f64>>,
    /// Angular momentum about the CoM, I·ω, N·m·s.
    pub angular_momentum_world_n_m_s: Vec<Vector3<f64>>,
    /// Pre-solver change of the CoM velocity over the step, m/s.
    pub delta_v_pre_solver_m_s: Vec<Vector3<f64>>,
    /// Pre-solver change of the angular velocity over the step, rad/s.
    pub delta_omega_pre_solver_rad_s: Vec<Vector3<f64>>,
}

/// Per-joint series: the loads on the distal chain, in world and in the proximal and
/// distal segment frames (the ground is the world for the first joint).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointSeries {
    /// Which joint (`None` only for a default value).
    pub kind: Option<JointKind>,
    /// Joint centre, world, m.
    pub centre_world_m: Vec<Vector3<f64>>,
    /// Reaction force on the distal chain, world, N.
    pub force_world_n: Vec<Vector3<f64>>,
    /// Net moment on the distal chain about the centre, world, N·m.
    pub moment_world_n_m: Vec<Vector3<f64>>,
    /// The force in proximal-segment axes, N.
    pub force_proximal_n: Vec<Vector3<f64>>,
    /// The moment in proximal-segment axes, N·m.
    pub moment_proximal_n_m: Vec<Vector3<f64>>,
    /// The force in distal-segment axes, N.
    pub force_distal_n: Vec<Vector3<f64>>,
    /// The moment in distal-segment axes, N·m.
    pub moment_distal_n_m: Vec<Vector3<f64>>,
    /// Linear momentum of the whole distal chain, world, N·s.
    pub momentum_distal_chain_world_n_s: Vec<Vector3<f64>>,
}

/// A fused gesture: every series at the input's sample rate.
#[derive(Debug, Clone, PartialEq)]
pub struct FusionOutput {
    /// Which path produced it.
    pub mode: FusionMode,
    /// Sample period, s.
    pub sample_period_s: f64,
    /// Per segment, chain order.
    pub segments: Vec<SegmentSeries>,
    /// Per joint, chain order.
    pub joints: Vec<JointSeries>,
}

impl FusionOutput {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.joints
            .first()
            .map(|j| j.force_world_n.len())
            .or_else(|| self.segments.iter().map(|s| s.orientation.len()).max())
            .unwrap_or(0)
    }

    /// Whether it holds no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The series of a joint.
    pub fn joint(&self, kind: JointKind) -> Option<&JointSeries> {
        self.joints.iter().find(|j| j.kind == Some(kind))
    }

    /// The series of a segment.
    pub fn segment(&self, kind: SegmentKind) -> Option<&SegmentSeries> {
        self.segments.iter().find(|s| s.kind == Some(kind))
    }
}

/// One instant of one segment as a fusion path hands it to the recorder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentInstant {
    /// Motion (orientation, a_com, ω, α).
    pub motion: SegmentMotion,
    /// CoM velocity at the instant, m/s.
    pub v_com_world_m_s: Vector3<f64>,
    /// Pre-solver Δv over the step, m/s.
    pub delta_v_m_s: Vector3<f64>,
    /// Pre-solver Δω over the step, rad/s.
    pub delta_omega_rad_s: Vector3<f64>,
}

/// Which series a fusion records. The loads are the same either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Recorded {
    /// Every series of [`SegmentSeries`] and [`JointSeries`].
    #[default]
    All,
    /// What the joint angles, the gesture statistics and the stored physics read: the
    /// segments' `orientation`, `omega_world_rad_s` and `linear_momentum_world_n_s`,
    /// the joints' `centre_world_m`, `force_world_n` and `moment_world_n_m`. The
    /// other series stay empty, and their per-sample work (the torques about the
    /// joints and the angular momenta, which need the world inertia and the
    /// parallel-axis term, and the loads in segment axes) is not done.
    Essential,
}

/// Fills a [`FusionOutput`] one instant at a time.
#[derive(Debug)]
pub struct SeriesRecorder {
    output: FusionOutput,
    recorded: Recorded,
    loads: Vec<JointLoad>,
    motions: Vec<SegmentMotion>,
}

impl SeriesRecorder {
    /// An empty output for `skeleton` recording every series, with room for
    /// `capacity` samples.
    pub fn new(
        skeleton: &Skeleton,
        mode: FusionMode,
        sample_period_s: f64,
        capacity: usize,
    ) -> Self {
        Self::recording(skeleton, mode, sample_period_s, capacity, Recorded::All)
    }

    /// An empty output for `skeleton` recording the series `recorded` names, with
    /// room for `capacity` samples in each.
    pub fn recording(
        skeleton: &Skeleton,
        mode: FusionMode,
        sample_period_s: f64,
        capacity: usize,
        recorded: Recorded,
    ) -> Self {
        let room = |essential: bool| {
            if essential || recorded == Recorded::All {
                capacity
            } else {
                0
            }
        };
        let segments = skeleton
            .segments
            .iter()
            .map(|s| SegmentSeries {
                kind: Some(s.kind),
                orientation: Vec::with_capacity(room(true)),
                com_world_m: Vec::with_capacity(room(false)),
                omega_world_rad_s: Vec::with_capacity(room(true)),
                alpha_world_rad_s2: Vec::with_capacity(room(false)),
                force_pre_solver_world_n: Vec::with_capacity(room(false)),
                torque_about_joint_world_n_m: Vec::with_capacity(room(false)),
                linear_momentum_world_n_s: Vec::with_capacity(room(true)),
                angular_momentum_world_n_m_s: Vec::with_capacity(room(false)),
                delta_v_pre_solver_m_s: Vec::with_capacity(room(false)),
                delta_omega_pre_solver_rad_s: Vec::with_capacity(room(false)),
            })
            .collect();
        let joints = skeleton
            .joints
            .iter()
            .map(|j| JointSeries {
                kind: Some(j.kind),
                centre_world_m: Vec::with_capacity(room(true)),
                force_world_n: Vec::with_capacity(room(true)),
                moment_world_n_m: Vec::with_capacity(room(true)),
                force_proximal_n: Vec::with_capacity(room(false)),
                moment_proximal_n_m: Vec::with_capacity(room(false)),
                force_distal_n: Vec::with_capacity(room(false)),
                moment_distal_n_m: Vec::with_capacity(room(false)),
                momentum_distal_chain_world_n_s: Vec::with_capacity(room(false)),
            })
            .collect();
        Self {
            output: FusionOutput {
                mode,
                sample_period_s,
                segments,
                joints,
            },
            recorded,
            loads: Vec::with_capacity(skeleton.len()),
            motions: Vec::with_capacity(skeleton.len()),
        }
    }

    /// Records one instant: the loads follow from the segments' motions and positions.
    pub fn record(
        &mut self,
        skeleton: &Skeleton,
        instants: &[SegmentInstant],
        joint_centres_world_m: &[Vector3<f64>],
        coms_world_m: &[Vector3<f64>],
        held: Option<&HeldState>,
    ) {
        let dt = self.output.sample_period_s;
        self.motions.clear();
        self.motions.extend(instants.iter().map(|s| s.motion));
        joint_loads(
            skeleton,
            &self.motions,
            joint_centres_world_m,
            coms_world_m,
            held,
            &mut self.loads,
        );
        if self.recorded == Recorded::Essential {
            for (i, s) in skeleton.segments.iter().enumerate() {
                let inst = &instants[i];
                let m = &inst.motion;
                let out = &mut self.output.segments[i];
                out.orientation.push(m.orientation);
                out.omega_world_rad_s.push(m.omega_world_rad_s);
                out.linear_momentum_world_n_s
                    .push(inst.v_com_world_m_s * s.mass_kg);
                let load = &self.loads[i];
                let j = &mut self.output.joints[i];
                j.centre_world_m.push(joint_centres_world_m[i]);
                j.force_world_n.push(load.force_world_n);
                j.moment_world_n_m.push(load.moment_world_n_m);
            }
            return;
        }
        let mut chain_momentum = Vector3::zeros();
        for i in (0..skeleton.len()).rev() {
            let s = &skeleton.segments[i];
            let inst = &instants[i];
            let m = &inst.motion;
            let inertia = world_inertia(&s.inertia_com_kg_m2, &m.orientation);
            let lever = coms_world_m[i] - joint_centres_world_m[i];
            let j_joint = parallel_axis(&inertia, s.mass_kg, &lever);
            let momentum = inst.v_com_world_m_s * s.mass_kg;
            chain_momentum += momentum;
            let out = &mut self.output.segments[i];
            out.orientation.push(m.orientation);
            out.com_world_m.push(coms_world_m[i]);
            out.omega_world_rad_s.push(m.omega_world_rad_s);
            out.alpha_world_rad_s2.push(m.alpha_world_rad_s2);
            out.force_pre_solver_world_n
                .push(inst.delta_v_m_s * (s.mass_kg / dt));
            out.torque_about_joint_world_n_m
                .push(j_joint * m.alpha_world_rad_s2);
            out.linear_momentum_world_n_s.push(momentum);
            out.angular_momentum_world_n_m_s
                .push(inertia * m.omega_world_rad_s);
            out.delta_v_pre_solver_m_s.push(inst.delta_v_m_s);
            out.delta_omega_pre_solver_rad_s
                .push(inst.delta_omega_rad_s);

            let load = &self.loads[i];
            let distal = m.orientation.inverse();
            let proximal = if i == 0 {
                Orientation::identity()
            } else {
                instants[i - 1].motion.orientation.inverse()
            };
            let j = &mut self.output.joints[i];
            j.centre_world_m.push(joint_centres_world_m[i]);
            j.force_world_n.push(load.force_world_n);
            j.moment_world_n_m.push(load.moment_world_n_m);
            j.force_proximal_n.push(proximal * load.force_world_n);
            j.moment_proximal_n_m.push(proximal * load.moment_world_n_m);
            j.force_distal_n.push(distal * load.force_world_n);
            j.moment_distal_n_m.push(distal * load.moment_world_n_m);
            j.momentum_distal_chain_world_n_s.push(chain_momentum);
        }
    }

    /// The filled output.
    pub fn finish(self) -> FusionOutput {
        self.output
    }
}
