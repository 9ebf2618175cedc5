//! The thesis' validation scenes (§5.1), gravity off, in the engine configured exactly as
//! the ragdoll uses it (1 ms step, 4 solver iterations, no CCD, no sleeping, no
//! gyroscopic forces), with forces and torques taken from velocity changes across a step.

use inkine_fusion::ragdoll::{
    EngineSettings, finalize_mass_properties, integration_parameters, segment_body,
};
use nalgebra::{Matrix3, Vector3};
use rapier3d_f64::prelude::*;

const DT: f64 = 1e-3;
const HALF: f64 = 0.05;

fn world() -> PhysicsWorld {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::ZERO;
    w.integration_parameters = integration_parameters(DT, &EngineSettings::default());
    w
}

/// A 1 kg, 0.1 m box's inertia about its centre.
fn box_inertia() -> Matrix3<f64> {
    Matrix3::identity() * (1.0 * (2.0 * HALF * 2.0 * HALF + 2.0 * HALF * 2.0 * HALF) / 12.0)
}

fn box_body(at: Vector) -> RigidBodyBuilder {
    segment_body(
        1.0,
        &Vector3::zeros(),
        &box_inertia(),
        Pose::from_translation(at),
    )
}

/// Two 1 kg boxes with 1 N·s each meet head-on with their faces touching: returns
/// (|Δp| of each box over the contact step, contact impulse of the step) in N·s.
fn head_on(restitution: f64) -> ([f64; 2], f64) {
    let mut w = world();
    let collider = || {
        ColliderBuilder::cuboid(HALF, HALF, HALF)
            .density(0.0)
            .restitution(restitution)
            .friction(0.0)
    };
    let (a, ca) = w.insert(
        box_body(Vector::new(-HALF, 0.0, 0.0)).linvel(Vector::new(1.0, 0.0, 0.0)),
        collider(),
    );
    let (b, cb) = w.insert(
        box_body(Vector::new(HALF, 0.0, 0.0)).linvel(Vector::new(-1.0, 0.0, 0.0)),
        collider(),
    );
    finalize_mass_properties(&mut w);
    let p0 = [w.bodies[a].linvel().x, w.bodies[b].linvel().x];
    w.step();
    let p1 = [w.bodies[a].linvel().x, w.bodies[b].linvel().x];
    let contact = w
        .narrow_phase
        .contact_pair(ca, cb)
        .map_or(0.0, |c| c.total_impulse_magnitude());
    ([(p1[0] - p0[0]).abs(), (p1[1] - p0[1]).abs()], contact)
}

#[test]
fn head_on_collision_without_restitution_is_1000_n_for_one_step() {
    let (dp, contact) = head_on(0.0);
    for (box_index, dp) in dp.iter().enumerate() {
        let force = dp / DT;
        assert!(
            (force - 1000.0).abs() < 10.0,
            "box {box_index}: {force} N, expected 1000 N (1 N·s stopped in 1 ms)"
        );
    }
    assert!(
        (contact - 1.0).abs() < 0.01,
        "contact impulse {contact} N·s"
    );
}

#[test]
fn elastic_head_on_collision_is_the_thesis_2000_n() {
    let (dp, _) = head_on(1.0);
    for (box_index, dp) in dp.iter().enumerate() {
        let force = dp / DT;
        // Rapier's soft contact returns 1.977 N·s of the ideal 2 N·s (Rapier note §5).
        assert!(
            (force - 2000.0).abs() < 50.0,
            "box {box_index}: {force} N, expected 2000 N (Eq. 5.1)"
        );
    }
}

/// Two boxes side by side along z, hinged about x at the shared face.
fn hinged_pair(w: &mut PhysicsWorld) -> (RigidBodyHandle, RigidBodyHandle) {
    let a = w.bodies.insert(box_body(Vector::new(0.0, 0.0, -HALF)));
    let b = w.bodies.insert(box_body(Vector::new(0.0, 0.0, HALF)));
    let hinge = RevoluteJointBuilder::new(Vector::X)
        .local_anchor1(Vector::new(0.0, 0.0, HALF))
        .local_anchor2(Vector::new(0.0, 0.0, -HALF))
        .contacts_enabled(false);
    w.impulse_joints.insert(a, b, hinge, true);
    finalize_mass_properties(w);
    (a, b)
}

#[test]
fn force_through_a_hinge_is_shared_half_and_half() {
    let mut w = world();
    let (a, b) = hinged_pair(&mut w);
    // 1000 N on box A for one 1 ms step, applied before the solver as the ragdoll does.
    let v_before = w.bodies[a].linvel();
    w.bodies[a].apply_impulse(Vector::new(0.0, 0.0, 1000.0 * DT), true);
    let pre_solver_force = (w.bodies[a].linvel() - v_before).z / DT;
    assert!(
        (pre_solver_force - 1000.0).abs() < 1e-9,
        "pre-solver force {pre_solver_force} N"
    );
    let v_b_before = w.bodies[b].linvel();
    w.step();
    let joint_force_on_b = (w.bodies[b].linvel() - v_b_before).z / DT;
    assert!(
        (joint_force_on_b - 500.0).abs() < 1.0,
        "joint force on B {joint_force_on_b} N"
    );
    // The momenta stay at 0.5 N·s each with no external force (thesis Fig. 5.4).
    for step in 0..20 {
        let (pa, pb) = (w.bodies[a].linvel().z, w.bodies[b].linvel().z);
        assert!(
            (pa - 0.5).abs() < 1e-3 && (pb - 0.5).abs() < 1e-3,
            "step {step}: {pa} / {pb} N·s"
        );
        w.step();
    }
}

#[test]
fn opposite_torques_about_a_locked_axis_load_the_joint_and_move_nothing() {
    let mut w = world();
    let (a, b) = hinged_pair(&mut w);
    let rot0 = [*w.bodies[a].rotation(), *w.bodies[b].rotation()];
    let inertia = box_inertia()[(2, 2)];
    // ±1000 N·m about z (the hinge turns about x only) for one step.
    w.bodies[a].apply_torque_impulse(Vector::new(0.0, 0.0, 1000.0 * DT), true);
    w.bodies[b].apply_torque_impulse(Vector::new(0.0, 0.0, -1000.0 * DT), true);
    let pre = [w.bodies[a].angvel().z, w.bodies[b].angvel().z];
    let torque_a = inertia * pre[0] / DT;
    let torque_b = inertia * pre[1] / DT;
    assert!(
        (torque_a - torque_b - 2000.0).abs() < 1e-6,
        "joint torque {} N·m",
        torque_a - torque_b
    );
    w.step();
    let post = [w.bodies[a].angvel().z, w.bodies[b].angvel().z];
    // The solver's reaction on each box is the full opposing 1000 N·m.
    let reaction_a = inertia * (post[0] - pre[0]) / DT;
    assert!(
        (reaction_a + 1000.0).abs() < 1.0,
        "reaction on A {reaction_a} N·m"
    );
    for step in 0..10 {
        for (i, h) in [a, b].into_iter().enumerate() {
            let rb = &w.bodies[h];
            assert!(
                rb.angvel().length() < 1e-6,
                "step {step}: box {i} turns at {:?}",
                rb.angvel()
            );
            assert!(
                rb.rotation().angle_between(rot0[i]) < 1e-6,
                "step {step}: box {i} rotated"
            );
        }
        w.step();
    }
}
