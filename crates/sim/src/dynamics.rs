//! The simulator's own recursive Newton–Euler inverse dynamics: from each
//! link's exact kinematics to the force and moment its parent exerts on it
//! at the joint centre, from the distal end inward, with gravity and
//! rigidly held payloads (the ball, a bat).
//!
//! It works on link kinematics, not on joint coordinates, so the camera
//! baseline can feed it kinematics estimated from markers.

use crate::chain::LinkKin;
use crate::math::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// Mass properties of one link for the dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MassProps {
    /// Mass, kg.
    pub mass_kg: f64,
    /// CoM in the link frame, m.
    pub com_m: Vec3,
    /// Inertia about the CoM in the link frame, kg·m².
    pub inertia_com_kg_m2: Mat3,
}

/// A rigid body held by a link (ball, bat): its mass properties in the
/// holding link's frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Payload {
    /// The holding link.
    pub link: usize,
    /// Its mass properties, CoM and inertia in the holding link's frame.
    pub props: MassProps,
}

/// Force and moment exerted by the parent (the ground for a root) on a link
/// at its joint centre, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    /// Force, world, N.
    pub force_world_n: Vec3,
    /// Moment about the joint centre, world, N·m.
    pub moment_world_n_m: Vec3,
}

/// Linear and angular momentum of one link, world.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Momentum {
    /// m v_com, kg·m/s.
    pub linear_kg_m_s: Vec3,
    /// I ω about the CoM, kg·m²/s.
    pub angular_com_kg_m2_s: Vec3,
}

/// Newton–Euler and Euler for one rigid body: the net force and net moment
/// about its CoM needed for its motion, with gravity (`F = m(a − g)`,
/// `M = Iα + ω × Iω`).
fn body_demand(kin: &LinkKin, props: &MassProps, com_acc: Vec3, gravity: &Vec3) -> (Vec3, Vec3) {
    let i_world = kin.rot.matrix() * props.inertia_com_kg_m2 * kin.rot.matrix().transpose();
    let w = kin.omega_world_rad_s;
    let f = props.mass_kg * (com_acc - gravity);
    let m = i_world * kin.alpha_world_rad_s2 + w.cross(&(i_world * w));
    (f, m)
}

/// Joint wrenches of a tree. `parents[i]` is link i's parent (smaller
/// index). Returns one [`Wrench`] per link.
pub fn inverse_dynamics(
    parents: &[Option<usize>],
    kin: &[LinkKin],
    props: &[MassProps],
    payloads: &[Payload],
    gravity: &Vec3,
) -> Vec<Wrench> {
    let n = kin.len().min(props.len()).min(parents.len());
    // Net force and moment (about the link's joint centre) that each link's
    // children and payloads demand from it, accumulated distal to proximal.
    let mut child_f = vec![Vec3::zeros(); n];
    let mut child_m = vec![Vec3::zeros(); n];
    for p in payloads {
        if p.link >= n {
            continue;
        }
        let k = &kin[p.link];
        let (pc, _, pa) = k.point(&p.props.com_m);
        let (f, m) = body_demand(k, &p.props, pa, gravity);
        child_f[p.link] += f;
        child_m[p.link] += m + (pc - k.joint_pos_m).cross(&f);
    }
    let mut out = vec![Wrench::default(); n];
    for i in (0..n).rev() {
        let k = &kin[i];
        let (f_self, m_self) = body_demand(k, &props[i], k.com_acc_m_s2, gravity);
        let force = f_self + child_f[i];
        let moment = m_self + (k.com_pos_m - k.joint_pos_m).cross(&f_self) + child_m[i];
        out[i] = Wrench {
            force_world_n: force,
            moment_world_n_m: moment,
        };
        if let Some(par) = parents[i].filter(|&p| p < i) {
            // What link i demands of its parent, about the parent's joint.
            child_f[par] += force;
            child_m[par] += moment + (k.joint_pos_m - kin[par].joint_pos_m).cross(&force);
        }
    }
    out
}

/// Momentum of each link.
pub fn momenta(kin: &[LinkKin], props: &[MassProps]) -> Vec<Momentum> {
    kin.iter()
        .zip(props)
        .map(|(k, p)| {
            let i_world = k.rot.matrix() * p.inertia_com_kg_m2 * k.rot.matrix().transpose();
            Momentum {
                linear_kg_m_s: p.mass_kg * k.com_vel_m_s,
                angular_com_kg_m2_s: i_world * k.omega_world_rad_s,
            }
        })
        .collect()
}
