//! Joint reaction forces and net joint moments by Newton–Euler over the distal chain,
//! from one instant's segment motions and positions.
//!
//! At joint `j` the force the proximal side exerts on the distal chain is
//! `F_j = Σ_{i ≥ j} m_i (a_i − g)` and the moment about the joint centre is
//! `M_j = Σ_{i ≥ j} [I_i α_i + ω_i × I_i ω_i + (c_i − p_j) × m_i (a_i − g)]`, computed as a
//! backward recursion from the tip. A held mass rides on its segment as a point mass.

use nalgebra::{Matrix3, Vector3};

use super::input::SegmentMotion;
use crate::skeleton::Skeleton;

/// The loads at one joint at one instant, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointLoad {
    /// Force on the distal chain from the proximal segment, N.
    pub force_world_n: Vector3<f64>,
    /// Net moment on the distal chain about the joint centre, N·m.
    pub moment_world_n_m: Vector3<f64>,
}

/// A held point mass at one instant: world position (m) and acceleration (m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldState {
    /// Index of the carrying segment.
    pub segment: usize,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Position, world, m.
    pub position_world_m: Vector3<f64>,
    /// Acceleration, world, m/s².
    pub a_world_m_s2: Vector3<f64>,
    /// Inertia about its centre, world axes, kg·m².
    pub inertia_world_kg_m2: Matrix3<f64>,
}

/// World inertia tensor of a segment about its CoM at an orientation.
pub fn world_inertia(
    inertia_local: &Matrix3<f64>,
    orientation: &inkine_frames::Orientation,
) -> Matrix3<f64> {
    let r = orientation.to_rotation_matrix().into_inner();
    r * inertia_local * r.transpose()
}

/// Newton–Euler over the distal chain for every joint. `joint_centres_world_m[j]` is
/// joint `j`; `coms_world_m[i]` the CoM of segment `i`.
pub fn joint_loads(
    skeleton: &Skeleton,
    motions: &[SegmentMotion],
    joint_centres_world_m: &[Vector3<f64>],
    coms_world_m: &[Vector3<f64>],
    held: Option<&HeldState>,
    out: &mut Vec<JointLoad>,
) {
    let n = skeleton.len();
    out.clear();
    out.resize(n, JointLoad::default());
    let g = skeleton.gravity_world_m_s2;
    let mut force = Vector3::zeros();
    let mut moment = Vector3::zeros();
    for i in (0..n).rev() {
        let s = &skeleton.segments[i];
        let m = &motions[i];
        let p = joint_centres_world_m[i];
        if i + 1 < n {
            // Carry the distal chain's force from joint i+1 to joint i.
            moment += (joint_centres_world_m[i + 1] - p).cross(&force);
        }
        let inertia = world_inertia(&s.inertia_com_kg_m2, &m.orientation);
        let f_i = (m.a_com_world_m_s2 - g) * s.mass_kg;
        force += f_i;
        moment += inertia * m.alpha_world_rad_s2
            + m.omega_world_rad_s.cross(&(inertia * m.omega_world_rad_s))
            + (coms_world_m[i] - p).cross(&f_i);
        if let Some(h) = held.filter(|h| h.segment == i) {
            let f_h = (h.a_world_m_s2 - g) * h.mass_kg;
            force += f_h;
            // It turns with the segment that carries it.
            moment += (h.position_world_m - p).cross(&f_h)
                + h.inertia_world_kg_m2 * m.alpha_world_rad_s2
                + m.omega_world_rad_s
                    .cross(&(h.inertia_world_kg_m2 * m.omega_world_rad_s));
        }
        out[i] = JointLoad {
            force_world_n: force,
            moment_world_n_m: moment,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{Anthropometrics, BodyTable, SessionPlacement};
    use inkine_frames::Orientation;

    fn pitcher() -> Skeleton {
        Skeleton::pitcher(
            &Anthropometrics::default(),
            BodyTable::DeLeva,
            &SessionPlacement::default(),
        )
        .unwrap()
    }

    #[test]
    fn static_chain_carries_its_weight() {
        let s = pitcher();
        let q = vec![Orientation::identity(); s.len()];
        let (p, c) = s.chain_positions(&q);
        let still = SegmentMotion {
            orientation: Orientation::identity(),
            a_com_world_m_s2: Vector3::zeros(),
            omega_world_rad_s: Vector3::zeros(),
            alpha_world_rad_s2: Vector3::zeros(),
        };
        let mut out = Vec::new();
        joint_loads(&s, &vec![still; s.len()], &p, &c, None, &mut out);
        let arm_mass: f64 = s.segments[2..].iter().map(|x| x.mass_kg).sum();
        let g = s.gravity_world_m_s2.norm();
        assert!(
            (out[2].force_world_n.y - arm_mass * g).abs() < 1e-9,
            "shoulder holds the arm"
        );
        // Hanging straight down under the shoulder: no moment.
        assert!(out[2].moment_world_n_m.norm() < 1e-9);
        // The whole chain on the ground.
        let total: f64 = s.segments.iter().map(|x| x.mass_kg).sum();
        assert!((out[0].force_world_n.y - total * g).abs() < 1e-9);
    }

    #[test]
    fn spinning_hand_needs_the_centripetal_force() {
        let s = pitcher();
        let q = vec![Orientation::identity(); s.len()];
        let (p, c) = s.chain_positions(&q);
        let w = Vector3::new(0.0, 0.0, 20.0);
        let hand = s.len() - 1;
        let r = c[hand] - p[hand];
        let mut motions = vec![
            SegmentMotion {
                orientation: Orientation::identity(),
                a_com_world_m_s2: s.gravity_world_m_s2,
                omega_world_rad_s: Vector3::zeros(),
                alpha_world_rad_s2: Vector3::zeros(),
            };
            s.len()
        ];
        motions[hand].omega_world_rad_s = w;
        motions[hand].a_com_world_m_s2 = s.gravity_world_m_s2 + w.cross(&w.cross(&r));
        let mut out = Vec::new();
        joint_loads(&s, &motions, &p, &c, None, &mut out);
        let m = s.segments[hand].mass_kg;
        let expected = w.cross(&w.cross(&r)) * m;
        assert!((out[hand].force_world_n - expected).norm() < 1e-9);
    }
}
