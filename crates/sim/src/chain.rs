//! A kinematic tree of rigid links joined by sequences of revolute axes,
//! and its exact forward kinematics (poses, velocities, accelerations) from
//! joint coordinates and their exact derivatives.
//!
//! Each link's joint is a list of elementary rotations about the link's own
//! (moving) axes, applied intrinsically in order, all about one joint
//! centre: a ball joint as Y–X–Y, a hinge as one axis. Angular velocity and
//! acceleration propagate axis by axis (ω += ẑ q̇, α += ẑ q̈ + ω × ẑ q̇), so
//! there is no Euler-rate matrix to get wrong.

use crate::math::{Axis, Mat3, Rot3, Vec3, rot_axis};
use serde::{Deserialize, Serialize};

/// One rigid link and the joint that connects it to its parent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Parent link index (must be smaller than this link's), `None` for a root.
    pub parent: Option<usize>,
    /// Joint centre in the parent's frame (in world for a root), m.
    pub joint_in_parent_m: Vec3,
    /// Orientation of the link frame at zero coordinates, relative to the
    /// parent frame (to world for a root).
    pub fixed: Rot3,
    /// The joint's successive rotation axes, in the link's moving frame.
    pub axes: Vec<Axis>,
    /// Mass, kg.
    pub mass_kg: f64,
    /// CoM in the link frame, m.
    pub com_m: Vec3,
    /// Inertia about the CoM in the link frame, kg·m².
    pub inertia_com_kg_m2: Mat3,
}

/// A tree of links in parent-before-child order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// The links.
    pub links: Vec<Link>,
}

/// Joint coordinates of the whole chain with their first two derivatives,
/// flattened link by link in axis order; plus the root's translation.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ChainState {
    /// Coordinates, rad.
    pub q: Vec<f64>,
    /// Rates, rad/s.
    pub qd: Vec<f64>,
    /// Accelerations, rad/s².
    pub qdd: Vec<f64>,
    /// Root displacement added to the root's joint position (world), m.
    pub base_pos_m: Vec3,
    /// Its velocity, m/s.
    pub base_vel_m_s: Vec3,
    /// Its acceleration, m/s².
    pub base_acc_m_s2: Vec3,
}

/// Exact kinematics of one link at one instant, all in world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinkKin {
    /// Link-to-world rotation.
    pub rot: Rot3,
    /// Angular velocity, world, rad/s.
    pub omega_world_rad_s: Vec3,
    /// Angular acceleration, world, rad/s².
    pub alpha_world_rad_s2: Vec3,
    /// Joint centre (the link origin), m.
    pub joint_pos_m: Vec3,
    /// Joint centre velocity, m/s.
    pub joint_vel_m_s: Vec3,
    /// Joint centre acceleration, m/s².
    pub joint_acc_m_s2: Vec3,
    /// CoM position, m.
    pub com_pos_m: Vec3,
    /// CoM velocity, m/s.
    pub com_vel_m_s: Vec3,
    /// CoM acceleration, m/s².
    pub com_acc_m_s2: Vec3,
}

impl LinkKin {
    /// Position, velocity and acceleration of a point fixed in the link
    /// (given in the link frame).
    pub fn point(&self, p_link_m: &Vec3) -> (Vec3, Vec3, Vec3) {
        let r = self.rot * p_link_m;
        let w = self.omega_world_rad_s;
        let a = self.alpha_world_rad_s2;
        (
            self.joint_pos_m + r,
            self.joint_vel_m_s + w.cross(&r),
            self.joint_acc_m_s2 + a.cross(&r) + w.cross(&w.cross(&r)),
        )
    }
}

impl Chain {
    /// Total number of joint coordinates.
    pub fn dof(&self) -> usize {
        self.links.iter().map(|l| l.axes.len()).sum()
    }

    /// Index of each link's first coordinate.
    pub fn dof_offsets(&self) -> Vec<usize> {
        let mut off = 0;
        self.links
            .iter()
            .map(|l| {
                let o = off;
                off += l.axes.len();
                o
            })
            .collect()
    }

    /// World direction of every joint axis at `state`, in coordinate order.
    pub fn axes_world(&self, state: &ChainState) -> Vec<Vec3> {
        let kin = self.kinematics(state);
        let mut out = Vec::with_capacity(self.dof());
        let mut k = 0usize;
        for link in &self.links {
            let mut rot = match link.parent.and_then(|p| kin.get(p)) {
                Some(par) => par.rot * link.fixed,
                None => link.fixed,
            };
            for axis in &link.axes {
                out.push(rot * axis.unit());
                rot *= rot_axis(*axis, state.q.get(k).copied().unwrap_or(0.0));
                k += 1;
            }
        }
        out
    }

    /// Mass properties of the links, for [`crate::dynamics`].
    pub fn mass_props(&self) -> Vec<crate::dynamics::MassProps> {
        self.links
            .iter()
            .map(|l| crate::dynamics::MassProps {
                mass_kg: l.mass_kg,
                com_m: l.com_m,
                inertia_com_kg_m2: l.inertia_com_kg_m2,
            })
            .collect()
    }

    /// Parent indices of the links.
    pub fn parents(&self) -> Vec<Option<usize>> {
        self.links.iter().map(|l| l.parent).collect()
    }

    /// Forward kinematics. `state` must hold [`Chain::dof`] coordinates
    /// (missing entries count as zero).
    pub fn kinematics(&self, state: &ChainState) -> Vec<LinkKin> {
        let mut out: Vec<LinkKin> = Vec::with_capacity(self.links.len());
        let mut k = 0usize;
        let get = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        for link in &self.links {
            let (mut rot, mut w, mut a, p, v, acc) = match link.parent.and_then(|i| out.get(i)) {
                Some(par) => {
                    let r = par.rot * link.joint_in_parent_m;
                    let wp = par.omega_world_rad_s;
                    let ap = par.alpha_world_rad_s2;
                    (
                        par.rot * link.fixed,
                        wp,
                        ap,
                        par.joint_pos_m + r,
                        par.joint_vel_m_s + wp.cross(&r),
                        par.joint_acc_m_s2 + ap.cross(&r) + wp.cross(&wp.cross(&r)),
                    )
                }
                None => (
                    link.fixed,
                    Vec3::zeros(),
                    Vec3::zeros(),
                    link.joint_in_parent_m + state.base_pos_m,
                    state.base_vel_m_s,
                    state.base_acc_m_s2,
                ),
            };
            for axis in &link.axes {
                let (q, qd, qdd) = (get(&state.q, k), get(&state.qd, k), get(&state.qdd, k));
                k += 1;
                let z = rot * axis.unit();
                a += z * qdd + w.cross(&(z * qd));
                w += z * qd;
                rot *= rot_axis(*axis, q);
            }
            let c = rot * link.com_m;
            out.push(LinkKin {
                rot,
                omega_world_rad_s: w,
                alpha_world_rad_s2: a,
                joint_pos_m: p,
                joint_vel_m_s: v,
                joint_acc_m_s2: acc,
                com_pos_m: p + c,
                com_vel_m_s: v + w.cross(&c),
                com_acc_m_s2: acc + a.cross(&c) + w.cross(&w.cross(&c)),
            });
        }
        out
    }
}
