//! The Rapier world of a skeleton: one dynamic rigid body per segment, joined by
//! impulse joints, configured the way the ragdoll-method and Rapier notes measured to
//! work: `dt` = the sample period, 4 solver iterations, gravity passed as zero (the
//! applied impulses already contain it), no sleeping, no CCD, no gyroscopic forces, fast
//! rotation allowed, no colliders (mass properties are set directly) and contacts
//! between jointed segments disabled.
//!
//! # Joint limits on Rapier
//! Rapier's impulse joints offer per-axis angle limits (exact for one axis at a time:
//! the angle is `2·atan2(q_i, q_w)` of the relative rotation, the twist about that axis)
//! and one *symmetric* cone (`coupled_axes` on the two swing axes, limiting the angle
//! between the joint frames' X axes). The thesis' shoulder has an asymmetric cone and a
//! plane range, so it is built from three joints between the same two bodies:
//! 1. the ball joint proper (linear axes locked) with the twist limit on its X axis (the
//!    humeral long axis, pointing distally) and the symmetric cone, whose axis on the
//!    chest is turned about the antero-posterior axis to the middle of the asymmetric
//!    range and whose half-angle is half its width — so the swing about that axis is held
//!    inside [min, max] exactly, and swings in other directions within the same angle;
//! 2. a limit-only joint (no locked axes) holding the plane of elevation, the twist
//!    about the chest's vertical axis, inside its range.
//!
//! The elbow's flexion limit likewise rides on a second limit-only joint (two per-axis
//! limits in one Rapier joint interact, upstream issue dimforge/rapier#937). Limit-only
//! joints carry no reaction force: the locked rows all sit in the first joint.

use nalgebra::{Matrix3, Vector3};
use rapier3d_f64::prelude::*;

use super::convert::{to_matrix, to_pose, to_vector};
use crate::skeleton::{AngleRange, JointDofs, JointKind, JointModel, RootMount, Skeleton};
use inkine_frames::Orientation;

/// Engine configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineSettings {
    /// Solver iterations = substeps per step (TGS-soft). 4 leaves about 0.04 mm of joint
    /// separation; 1 leaves 0.4–0.7 mm; 16 is *less* accurate under the driven motion.
    pub solver_iterations: usize,
    /// Warm-start the joint rows from the previous step.
    pub warmstart_joints: bool,
    /// Factor on the segments' rotational inertia *inside the engine*. The kinetics
    /// always use the skeleton's true inertia; the engine's only decides how the solver
    /// splits a joint correction between rotation and translation. The gyro measures
    /// rotation far better than the twice-integrated accelerometer measures
    /// translation, so a factor above 1 lets the solver fix the joints mostly by moving
    /// the segments rather than by turning them. Measured on the simulator's noise-free
    /// pitch (free ragdoll, 4 iterations): factor 1 gives 1.75 % wrist-force error and
    /// 7.5° on the hand, factor 100 gives 0.07 % and 0.31°, factor 1000 0.03 % and
    /// 0.13° — but the larger the factor, the less the joints correct a drifting
    /// orientation, so the default is 100.
    pub solver_inertia_scale: f64,
}

impl Default for EngineSettings {
    fn default() -> Self {
        Self {
            solver_iterations: 4,
            warmstart_joints: false,
            solver_inertia_scale: 100.0,
        }
    }
}

/// Integration parameters for a step of `dt_s`.
pub fn integration_parameters(dt_s: f64, settings: &EngineSettings) -> IntegrationParameters {
    IntegrationParameters {
        dt: dt_s,
        num_solver_iterations: settings.solver_iterations.max(1),
        // No CCD at all, including the automatic fast-versus-fixed sweep.
        max_ccd_substeps: 0,
        warmstart_joints: settings.warmstart_joints,
        ..IntegrationParameters::default()
    }
}

/// A dynamic body as the ragdoll needs it: given mass properties, never sleeping, no
/// CCD, no gyroscopic forces, fast rotation allowed.
pub fn segment_body(
    mass_kg: f64,
    com_local_m: &Vector3<f64>,
    inertia_com_kg_m2: &Matrix3<f64>,
    pose: Pose,
) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .pose(pose)
        .additional_mass_properties(MassProperties::with_inertia_matrix(
            to_vector(com_local_m),
            mass_kg,
            to_matrix(inertia_com_kg_m2),
        ))
        .can_sleep(false)
        .ccd_enabled(false)
        .gyroscopic_forces_enabled(false)
        .allow_fast_rotation(true)
}

/// Finalises every body's mass properties now. Rapier otherwise does it in the first
/// `step()`, and an impulse applied before that step would see a zero inverse mass and
/// be lost (and `center_of_mass()` would be stale).
pub fn finalize_mass_properties(world: &mut PhysicsWorld) {
    let PhysicsWorld {
        bodies, colliders, ..
    } = world;
    for (_, rb) in bodies.iter_mut() {
        rb.recompute_mass_properties_from_colliders(colliders);
    }
}

/// The joint axes of a ball joint in segment coordinates: X along the distal long axis
/// pointing distally (segment −y), Y anterior (+z), Z to the right (−x, ISB Z).
fn ball_frame() -> Orientation {
    #[rustfmt::skip]
    let m = Matrix3::new(
        0.0, 0.0, -1.0,
        -1.0, 0.0, 0.0,
        0.0, 1.0, 0.0,
    );
    Orientation::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m))
}

/// Joint axes with X along the proximal vertical (segment +y), for the plane limit.
fn vertical_frame() -> Orientation {
    #[rustfmt::skip]
    let m = Matrix3::new(
        0.0, 0.0, 1.0,
        1.0, 0.0, 0.0,
        0.0, 1.0, 0.0,
    );
    Orientation::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m))
}

fn range(r: &AngleRange) -> [f64; 2] {
    [r.min_rad, r.max_rad]
}

/// The Rapier joints realising one skeleton joint (the first one carries the locked
/// rows). `anchor1` is the joint centre in the proximal body's frame.
pub fn rapier_joints(joint: &JointModel, anchor1_m: &Vector3<f64>) -> Vec<GenericJoint> {
    let a1 = to_vector(anchor1_m);
    let a2 = Vector::ZERO;
    let limits = joint.limits;
    let on = limits.enabled;
    match joint.dofs {
        JointDofs::Fixed => vec![
            FixedJointBuilder::new()
                .local_anchor1(a1)
                .local_anchor2(a2)
                .contacts_enabled(false)
                .build()
                .into(),
        ],
        JointDofs::Hinge { axis_segment } => {
            let mut b = RevoluteJointBuilder::new(to_vector(&axis_segment))
                .local_anchor1(a1)
                .local_anchor2(a2)
                .contacts_enabled(false);
            if let (true, Some(f)) = (on, limits.flexion) {
                b = b.limits(range(&f));
            }
            vec![b.build().into()]
        }
        JointDofs::Ball => {
            let f = ball_frame();
            let frame2 = to_pose(&Vector3::zeros(), &f);
            let mut frame1 = to_pose(anchor1_m, &f);
            let mut main = GenericJointBuilder::new(JointAxesMask::LOCKED_SPHERICAL_AXES)
                .contacts_enabled(false);
            if on {
                if let Some(t) = limits.twist {
                    main = main.limits(JointAxis::AngX, range(&t));
                }
                if let Some(c) = limits.cone {
                    // Turn the chest-side X axis about the antero-posterior axis (segment +z)
                    // to the middle of the asymmetric range; the cone half-angle is half its width.
                    let turn = Orientation::from_axis_angle(&Vector3::z_axis(), c.centre_rad());
                    frame1 = to_pose(anchor1_m, &(turn * f));
                    main = main
                        .coupled_axes(JointAxesMask::ANG_Y | JointAxesMask::ANG_Z)
                        .limits(JointAxis::AngY, [0.0, c.half_width_rad()]);
                }
            }
            let mut out: Vec<GenericJoint> =
                vec![main.local_frame1(frame1).local_frame2(frame2).build()];
            if on {
                if let Some(fl) = limits.flexion {
                    out.push(
                        GenericJointBuilder::new(JointAxesMask::empty())
                            .local_frame1(to_pose(anchor1_m, &f))
                            .local_frame2(frame2)
                            .limits(JointAxis::AngZ, range(&fl))
                            .contacts_enabled(false)
                            .build(),
                    );
                }
                if let Some(p) = limits.plane {
                    let v = vertical_frame();
                    out.push(
                        GenericJointBuilder::new(JointAxesMask::empty())
                            .local_frame1(to_pose(anchor1_m, &v))
                            .local_frame2(to_pose(&Vector3::zeros(), &v))
                            .limits(JointAxis::AngX, range(&p))
                            .contacts_enabled(false)
                            .build(),
                    );
                }
            }
            out
        }
    }
}

/// A skeleton in a Rapier world.
pub struct SkeletonWorld {
    /// The engine state.
    pub world: PhysicsWorld,
    /// The fixed ground body the waist pivots on.
    pub ground: RigidBodyHandle,
    /// One body per segment, chain order.
    pub bodies: Vec<RigidBodyHandle>,
}

impl core::fmt::Debug for SkeletonWorld {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SkeletonWorld")
            .field("bodies", &self.bodies.len())
            .finish_non_exhaustive()
    }
}

impl SkeletonWorld {
    /// Builds the world with every segment in the pose `orientations` (chained from the
    /// ground pivot).
    pub fn new(
        skeleton: &Skeleton,
        orientations: &[Orientation],
        dt_s: f64,
        settings: &EngineSettings,
    ) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters = integration_parameters(dt_s, settings);
        let ground = world.bodies.insert(
            RigidBodyBuilder::fixed().translation(to_vector(&skeleton.ground_pivot_world_m)),
        );
        let (joints, _) = skeleton.chain_positions(orientations);
        let mut bodies = Vec::with_capacity(skeleton.len());
        for (i, s) in skeleton.segments.iter().enumerate() {
            let pose = to_pose(&joints[i], &orientations[i]);
            let scale = if settings.solver_inertia_scale.is_finite()
                && settings.solver_inertia_scale > 0.0
            {
                settings.solver_inertia_scale
            } else {
                1.0
            };
            bodies.push(world.bodies.insert(segment_body(
                s.mass_kg,
                &s.com_m,
                &(s.inertia_com_kg_m2 * scale),
                pose,
            )));
        }
        for (i, j) in skeleton.joints.iter().enumerate() {
            if i == 0 && skeleton.root == RootMount::Free {
                continue;
            }
            let (parent, anchor1) = if i == 0 {
                (ground, Vector3::zeros())
            } else {
                (bodies[i - 1], skeleton.segments[i - 1].distal_joint_m)
            };
            for joint in rapier_joints(j, &anchor1) {
                world.impulse_joints.insert(parent, bodies[i], joint, true);
            }
        }
        Self {
            world,
            ground,
            bodies,
        }
    }

    /// Whether a joint kind has limits realised in this world (for reports).
    pub fn limited(skeleton: &Skeleton, kind: JointKind) -> bool {
        skeleton
            .joints
            .iter()
            .any(|j| j.kind == kind && j.limits.is_active())
    }
}
