//! The simulator's own small rotation helpers: elementary rotations, Euler
//! and Cardan decompositions, and quaternion storage order.
//!
//! Deliberately independent of `inkine-frames`: the oracle must not share
//! its maths with the code it judges. Everything is nalgebra underneath.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// A 3-vector in f64.
pub type Vec3 = Vector3<f64>;
/// A 3×3 matrix in f64.
pub type Mat3 = Matrix3<f64>;
/// A rotation matrix in f64.
pub type Rot3 = Rotation3<f64>;

/// Standard gravity, m/s².
pub const G0: f64 = 9.806_65;

/// Gravity in the inkine world frame (y up), m/s².
pub fn gravity_world() -> Vec3 {
    Vec3::new(0.0, -G0, 0.0)
}

/// One of the three coordinate axes of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Axis {
    /// x
    X,
    /// y
    Y,
    /// z
    Z,
}

impl Axis {
    /// The unit vector.
    pub fn unit(self) -> Vec3 {
        match self {
            Axis::X => Vec3::x(),
            Axis::Y => Vec3::y(),
            Axis::Z => Vec3::z(),
        }
    }

    /// Index 0, 1, 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// Rotation by `angle_rad` about a coordinate axis (right-hand rule).
pub fn rot_axis(axis: Axis, angle_rad: f64) -> Rot3 {
    let (s, c) = angle_rad.sin_cos();
    let m = match axis {
        Axis::X => Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        Axis::Y => Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        Axis::Z => Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    };
    Rot3::from_matrix_unchecked(m)
}

/// A unit quaternion as stored everywhere in inkine: `[w, x, y, z]`,
/// Hamilton, body-to-world.
pub fn quat_wxyz(r: &Rot3) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(r);
    // A canonical sign (w ≥ 0) so that stored series do not flip.
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// The rotation of a stored `[w, x, y, z]` quaternion (normalised).
pub fn rot_from_wxyz(q: [f64; 4]) -> Rot3 {
    let uq = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    uq.to_rotation_matrix()
}

/// Intrinsic (body-fixed) decomposition `R = R_a(θ1) · R_b(θ2) · R_a(θ3)` of
/// a proper Euler sequence (first and third axis equal, e.g. Y–X–Y), with
/// θ2 ∈ [0, π] for b following a cyclically, as ISB uses for the shoulder.
/// Returns radians. At θ2 = 0 or π the split between θ1 and θ3 is arbitrary;
/// θ3 is then set to 0.
pub fn euler_proper(r: &Rot3, a: Axis, b: Axis) -> [f64; 3] {
    // Relabel the axes so that a → z, b → x, c → y; the z–x–z formulas then
    // apply. If (a, b, c) is not cyclic the relabelling is a reflection, which
    // negates every angle; the equivalent (π − α, β, π − γ) restores β ≥ 0.
    let c = third_axis(a, b);
    let p = [b.index(), c.index(), a.index()];
    let m = r.matrix();
    let e = |i: usize, j: usize| m[(p[i], p[j])];
    let cyclic = is_cyclic(a, b, c);
    let beta = e(2, 2).clamp(-1.0, 1.0).acos();
    if beta.sin().abs() < 1e-9 {
        let alpha = e(1, 0).atan2(e(0, 0));
        return if cyclic {
            [alpha, beta, 0.0]
        } else {
            [wrap_pi(-alpha), beta, 0.0]
        };
    }
    let alpha = e(0, 2).atan2(-e(1, 2));
    let gamma = e(2, 0).atan2(e(2, 1));
    if cyclic {
        [alpha, beta, gamma]
    } else {
        [
            wrap_pi(std::f64::consts::PI - alpha),
            beta,
            wrap_pi(std::f64::consts::PI - gamma),
        ]
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut x = a % two_pi;
    if x <= -std::f64::consts::PI {
        x += two_pi;
    } else if x > std::f64::consts::PI {
        x -= two_pi;
    }
    x
}

/// Intrinsic Cardan decomposition `R = R_a(θ1) · R_b(θ2) · R_c(θ3)` with three
/// distinct axes (e.g. Z–X–Y for ISB elbow and wrist), θ2 ∈ [−π/2, π/2].
/// Returns radians.
pub fn cardan(r: &Rot3, a: Axis, b: Axis, c: Axis) -> [f64; 3] {
    let (ia, ib, ic) = (a.index(), b.index(), c.index());
    let m = r.matrix();
    // For a cyclic (a, b, c) = (x, y, z) permutation, R = Rx Ry Rz gives
    // m[a][c] = sin θ2, m[b][c] = −cos θ2 sin θ1, m[c][c] = cos θ2 cos θ1,
    // m[a][b] = −cos θ2 sin θ3, m[a][a] = cos θ2 cos θ3. An anticyclic
    // order flips the signs of the off-diagonal terms.
    let s = if is_cyclic(a, b, c) { 1.0 } else { -1.0 };
    let s2 = (s * m[(ia, ic)]).clamp(-1.0, 1.0);
    let t2 = s2.asin();
    if t2.cos().abs() < 1e-9 {
        let t1 = (s * m[(ic, ib)]).atan2(m[(ib, ib)]);
        return [t1, t2, 0.0];
    }
    let t1 = (-s * m[(ib, ic)]).atan2(m[(ic, ic)]);
    let t3 = (-s * m[(ia, ib)]).atan2(m[(ia, ia)]);
    [t1, t2, t3]
}

fn third_axis(a: Axis, b: Axis) -> Axis {
    match (a, b) {
        (Axis::X, Axis::Y) | (Axis::Y, Axis::X) => Axis::Z,
        (Axis::X, Axis::Z) | (Axis::Z, Axis::X) => Axis::Y,
        _ => Axis::X,
    }
}

fn is_cyclic(a: Axis, b: Axis, c: Axis) -> bool {
    matches!(
        (a, b, c),
        (Axis::X, Axis::Y, Axis::Z) | (Axis::Y, Axis::Z, Axis::X) | (Axis::Z, Axis::X, Axis::Y)
    )
}

/// The rotation vector (axis × angle, rad) of a rotation.
pub fn rotation_vector(r: &Rot3) -> Vec3 {
    r.scaled_axis()
}

/// The skew-symmetric cross-product matrix of `v`.
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: &Rot3, b: &Rot3) -> bool {
        (a.matrix() - b.matrix()).abs().max() < 1e-9
    }

    proptest! {
        #[test]
        fn proper_euler_round_trips(t1 in -3.1f64..3.1, t2 in 0.01f64..3.13, t3 in -3.1f64..3.1) {
            for (a, b) in [(Axis::Y, Axis::X), (Axis::Z, Axis::X), (Axis::X, Axis::Y), (Axis::Y, Axis::Z)] {
                let r = rot_axis(a, t1) * rot_axis(b, t2) * rot_axis(a, t3);
                let e = euler_proper(&r, a, b);
                let back = rot_axis(a, e[0]) * rot_axis(b, e[1]) * rot_axis(a, e[2]);
                prop_assert!(close(&r, &back), "{a:?}{b:?}{a:?} {e:?}");
            }
        }

        #[test]
        fn cardan_round_trips(t1 in -3.1f64..3.1, t2 in -1.55f64..1.55, t3 in -3.1f64..3.1) {
            for (a, b, c) in [(Axis::Z, Axis::X, Axis::Y), (Axis::X, Axis::Y, Axis::Z), (Axis::Z, Axis::Y, Axis::X)] {
                let r = rot_axis(a, t1) * rot_axis(b, t2) * rot_axis(c, t3);
                let e = cardan(&r, a, b, c);
                prop_assert!((e[0] - t1).abs() < 1e-7 && (e[1] - t2).abs() < 1e-7 && (e[2] - t3).abs() < 1e-7,
                    "{a:?}{b:?}{c:?} {e:?} vs {t1} {t2} {t3}");
            }
        }

        #[test]
        fn quaternion_storage_round_trips(t1 in -3.1f64..3.1, t2 in -1.5f64..1.5, t3 in -3.1f64..3.1) {
            let r = rot_axis(Axis::Z, t1) * rot_axis(Axis::X, t2) * rot_axis(Axis::Y, t3);
            let q = quat_wxyz(&r);
            prop_assert!(q[0] >= 0.0);
            prop_assert!(close(&r, &rot_from_wxyz(q)));
        }
    }

    #[test]
    fn elementary_rotations_follow_the_right_hand_rule() {
        let r = rot_axis(Axis::Z, std::f64::consts::FRAC_PI_2);
        assert!((r * Vec3::x() - Vec3::y()).norm() < 1e-12);
        let r = rot_axis(Axis::X, std::f64::consts::FRAC_PI_2);
        assert!((r * Vec3::y() - Vec3::z()).norm() < 1e-12);
        let r = rot_axis(Axis::Y, std::f64::consts::FRAC_PI_2);
        assert!((r * Vec3::z() - Vec3::x()).norm() < 1e-12);
        assert!((skew(&Vec3::x()) * Vec3::y() - Vec3::z()).norm() < 1e-12);
    }
}
