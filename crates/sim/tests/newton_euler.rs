//! The simulator's Newton–Euler against the arm7 reference and analytic
//! cases: a static held arm, a segment spinning at constant rate, and the
//! momentum balance of the whole chain.

use inkine_sim::chain::{Chain, ChainState, Link};
use inkine_sim::dynamics::{MassProps, Payload, inverse_dynamics, momenta};
use inkine_sim::math::{Axis, Mat3, Rot3, Vec3};
use inkine_sim::profile::{Track, Transition};

fn seg(mass: f64, len: f64, c: f64, r_trans: f64, r_long: f64, r_sag: f64) -> (f64, Vec3, Mat3) {
    let i = Mat3::from_diagonal(&Vec3::new(
        mass * (r_trans * len).powi(2),
        mass * (r_long * len).powi(2),
        mass * (r_sag * len).powi(2),
    ));
    (mass, Vec3::new(0.0, -c * len, 0.0), i)
}

fn link(parent: Option<usize>, joint: Vec3, axes: Vec<Axis>, p: (f64, Vec3, Mat3)) -> Link {
    Link {
        parent,
        joint_in_parent_m: joint,
        fixed: Rot3::identity(),
        axes,
        mass_kg: p.0,
        com_m: p.1,
        inertia_com_kg_m2: p.2,
    }
}

/// The reference model of `shared/reference/arm7-inverse-dynamics.md`.
fn arm7() -> Chain {
    let m = 90.0;
    let (lu, lf, lh) = (0.304, 0.290, 0.093);
    Chain {
        links: vec![
            link(
                None,
                Vec3::zeros(),
                vec![Axis::Z, Axis::X, Axis::Y],
                seg(0.0271 * m, lu, 0.5772, 0.269, 0.158, 0.285),
            ),
            link(
                Some(0),
                Vec3::new(0.0, -lu, 0.0),
                vec![Axis::Z, Axis::Y],
                seg(0.0162 * m, lf, 0.4574, 0.265, 0.121, 0.276),
            ),
            link(
                Some(1),
                Vec3::new(0.0, -lf, 0.0),
                vec![Axis::Z, Axis::X],
                seg(0.0061 * m, lh, 0.79, 0.513, 0.401, 0.628),
            ),
        ],
    }
}

fn joint_torques(chain: &Chain, state: &ChainState, gravity: Vec3) -> Vec<f64> {
    let kin = chain.kinematics(state);
    let w = inverse_dynamics(&chain.parents(), &kin, &chain.mass_props(), &[], &gravity);
    let axes = chain.axes_world(state);
    let mut out = Vec::new();
    let mut k = 0;
    for (i, l) in chain.links.iter().enumerate() {
        for _ in &l.axes {
            out.push(axes[k].dot(&w[i].moment_world_n_m));
            k += 1;
        }
    }
    out
}

#[test]
fn arm7_reference_to_1e_6_relative() {
    let d = std::f64::consts::PI / 180.0;
    let state = ChainState {
        q: [80.0, 95.0, -160.0, 90.0, 20.0, -30.0, 5.0]
            .iter()
            .map(|x| x * d)
            .collect(),
        qd: [300.0, -100.0, 3000.0, -1000.0, 200.0, 500.0, 50.0]
            .iter()
            .map(|x| x * d)
            .collect(),
        qdd: vec![200.0, -500.0, 3000.0, -2000.0, 500.0, 1000.0, 100.0],
        ..Default::default()
    };
    let tau = joint_torques(&arm7(), &state, Vec3::new(0.0, 0.0, -9.81));
    let golden = [
        346.7435779827856,
        -318.9179889767188,
        410.06909320715874,
        -180.7461967441633,
        -27.053029338624363,
        -25.827022189757646,
        64.14295335763093,
    ];
    for (i, (t, g)) in tau.iter().zip(golden).enumerate() {
        assert!(((t - g) / g).abs() < 1e-6, "joint {i}: {t} vs {g}");
    }
}

#[test]
fn static_horizontal_arm_holds_m_g_r() {
    // The arm7 arm held straight out sideways (shoulder Z by 90°): the
    // shoulder moment is the sum of m g × lever, the force the weight.
    let chain = arm7();
    let state = ChainState {
        q: vec![std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        qd: vec![0.0; 7],
        qdd: vec![0.0; 7],
        ..Default::default()
    };
    let g = 9.81;
    let kin = chain.kinematics(&state);
    let w = inverse_dynamics(
        &chain.parents(),
        &kin,
        &chain.mass_props(),
        &[],
        &Vec3::new(0.0, -g, 0.0),
    );
    let (lu, lf) = (0.304, 0.290);
    let lever = [0.5772 * lu, lu + 0.4574 * lf, lu + lf + 0.79 * 0.093];
    let masses: Vec<f64> = chain.links.iter().map(|l| l.mass_kg).collect();
    let expected_moment: f64 = masses.iter().zip(lever).map(|(m, r)| m * g * r).sum();
    let total_mass: f64 = masses.iter().sum();
    assert!((w[0].force_world_n - Vec3::new(0.0, total_mass * g, 0.0)).norm() < 1e-9);
    // The arm points along world +x (Rz(90°) maps −y to +x); the weight
    // pulls down, so the shoulder must push back with +z moment.
    assert!((w[0].moment_world_n_m - Vec3::new(0.0, 0.0, expected_moment)).norm() < 1e-9);
    // Elbow: only forearm and hand.
    let elbow_expected = masses[1] * g * 0.4574 * lf + masses[2] * g * (lf + 0.79 * 0.093);
    assert!((w[1].moment_world_n_m.z - elbow_expected).abs() < 1e-9);
}

#[test]
fn constant_spin_needs_centripetal_m_omega2_r() {
    // One link spinning about the vertical axis through its joint, no gravity.
    let (m, r, omega) = (2.0, 0.3, 40.0);
    let chain = Chain {
        links: vec![Link {
            parent: None,
            joint_in_parent_m: Vec3::zeros(),
            fixed: Rot3::identity(),
            axes: vec![Axis::Y],
            mass_kg: m,
            com_m: Vec3::new(r, 0.0, 0.0),
            inertia_com_kg_m2: Mat3::from_diagonal(&Vec3::new(0.01, 0.02, 0.03)),
        }],
    };
    for angle in [0.0, 0.7, 2.0] {
        let state = ChainState {
            q: vec![angle],
            qd: vec![omega],
            qdd: vec![0.0],
            ..Default::default()
        };
        let kin = chain.kinematics(&state);
        let w = inverse_dynamics(
            &chain.parents(),
            &kin,
            &chain.mass_props(),
            &[],
            &Vec3::zeros(),
        );
        let to_com = kin[0].com_pos_m - kin[0].joint_pos_m;
        let expected = -m * omega * omega * to_com;
        assert!((w[0].force_world_n - expected).norm() < 1e-9 * expected.norm());
        assert!((w[0].force_world_n.norm() - m * omega * omega * r).abs() < 1e-9);
        // Principal-axis spin about y needs no moment beyond the force's lever.
        assert!(w[0].moment_world_n_m.norm() < 1e-9);
    }
}

/// A five-link tree with a payload, moving along smooth tracks.
fn moving_tree() -> (Chain, Vec<Track>) {
    let p = |m: f64, l: f64| seg(m, l, 0.45, 0.3, 0.15, 0.31);
    let chain = Chain {
        links: vec![
            link(
                None,
                Vec3::new(0.0, 1.0, 0.0),
                vec![Axis::Y, Axis::Z],
                p(12.0, 0.2),
            ),
            link(
                Some(0),
                Vec3::new(0.0, 0.2, 0.0),
                vec![Axis::Z, Axis::X, Axis::Y],
                p(25.0, 0.4),
            ),
            link(
                Some(1),
                Vec3::new(0.0, 0.35, 0.18),
                vec![Axis::Y, Axis::X, Axis::Y],
                p(2.5, 0.3),
            ),
            link(
                Some(2),
                Vec3::new(0.0, -0.3, 0.0),
                vec![Axis::Z, Axis::Y],
                p(1.5, 0.28),
            ),
            link(
                Some(3),
                Vec3::new(0.0, -0.28, 0.0),
                vec![Axis::Z, Axis::X],
                p(0.5, 0.09),
            ),
        ],
    };
    let tracks = (0..chain.dof())
        .map(|i| {
            let k = i as f64;
            Track::constant(0.1 * k)
                .then(Transition::centred(0.1 + 0.01 * k, 0.15, 1.0 + 0.2 * k))
                .then(Transition::centred(0.2, 0.08 + 0.005 * k, -0.7))
        })
        .collect();
    (chain, tracks)
}

fn state_at(tracks: &[Track], t: f64) -> ChainState {
    let d: Vec<_> = tracks.iter().map(|tr| tr.eval(t)).collect();
    ChainState {
        q: d.iter().map(|x| x.x).collect(),
        qd: d.iter().map(|x| x.v).collect(),
        qdd: d.iter().map(|x| x.a).collect(),
        base_pos_m: Vec3::new(0.0, 0.0, 0.5 * t * t),
        base_vel_m_s: Vec3::new(0.0, 0.0, t),
        base_acc_m_s2: Vec3::new(0.0, 0.0, 1.0),
    }
}

#[test]
fn momentum_balance_of_the_whole_chain() {
    // The ground's wrench on the root plus gravity must equal the rate of
    // change of the chain's total momentum (linear, and angular about a
    // fixed world point), differentiated numerically from `momenta`.
    let (chain, tracks) = moving_tree();
    let g = Vec3::new(0.0, -9.81, 0.0);
    let props = chain.mass_props();
    let ball = Payload {
        link: 4,
        props: MassProps {
            mass_kg: 0.145,
            com_m: Vec3::new(0.03, -0.09, 0.0),
            inertia_com_kg_m2: Mat3::identity() * 7.9e-5,
        },
    };
    let origin = Vec3::new(0.1, 0.0, -0.2);
    let totals = |t: f64| {
        let kin = chain.kinematics(&state_at(&tracks, t));
        let mo = momenta(&kin, &props);
        let mut lin = Vec3::zeros();
        let mut ang = Vec3::zeros();
        for (k, m) in kin.iter().zip(&mo) {
            lin += m.linear_kg_m_s;
            ang += m.angular_com_kg_m2_s + (k.com_pos_m - origin).cross(&m.linear_kg_m_s);
        }
        let k = &kin[4];
        let (bp, bv, _) = k.point(&ball.props.com_m);
        let i_w = k.rot.matrix() * ball.props.inertia_com_kg_m2 * k.rot.matrix().transpose();
        lin += ball.props.mass_kg * bv;
        ang += i_w * k.omega_world_rad_s + (bp - origin).cross(&(ball.props.mass_kg * bv));
        (lin, ang)
    };
    for t in [0.05, 0.12, 0.19, 0.23] {
        let kin = chain.kinematics(&state_at(&tracks, t));
        let w = inverse_dynamics(&chain.parents(), &kin, &props, &[ball], &g);
        let h = 1e-5;
        let (lp, ap) = totals(t + h);
        let (lm, am) = totals(t - h);
        let dlin = (lp - lm) / (2.0 * h);
        let dang = (ap - am) / (2.0 * h);
        let mut weight = Vec3::zeros();
        let mut weight_moment = Vec3::zeros();
        for (k, p) in kin.iter().zip(&props) {
            weight += p.mass_kg * g;
            weight_moment += (k.com_pos_m - origin).cross(&(p.mass_kg * g));
        }
        let (bp, _, _) = kin[4].point(&ball.props.com_m);
        weight += ball.props.mass_kg * g;
        weight_moment += (bp - origin).cross(&(ball.props.mass_kg * g));
        let f_ext = w[0].force_world_n + weight;
        let m_ext = w[0].moment_world_n_m
            + (kin[0].joint_pos_m - origin).cross(&w[0].force_world_n)
            + weight_moment;
        assert!(
            (f_ext - dlin).norm() < 1e-5 * dlin.norm().max(1.0),
            "t={t}: {f_ext} vs {dlin}"
        );
        assert!(
            (m_ext - dang).norm() < 1e-5 * dang.norm().max(1.0),
            "t={t}: {m_ext} vs {dang}"
        );
    }
}

#[test]
fn joint_kinematics_match_finite_differences() {
    let (chain, tracks) = moving_tree();
    let h = 1e-6;
    for t in [0.08, 0.17] {
        let k0 = chain.kinematics(&state_at(&tracks, t));
        let kp = chain.kinematics(&state_at(&tracks, t + h));
        let km = chain.kinematics(&state_at(&tracks, t - h));
        for i in 0..k0.len() {
            let v_fd = (kp[i].com_pos_m - km[i].com_pos_m) / (2.0 * h);
            let a_fd = (kp[i].com_vel_m_s - km[i].com_vel_m_s) / (2.0 * h);
            let al_fd = (kp[i].omega_world_rad_s - km[i].omega_world_rad_s) / (2.0 * h);
            // ω from the rotation: (R(t+h) R(t−h)ᵀ) ≈ exp([ω] 2h)
            // (a coarser step: acos-based angle extraction loses precision
            // for tiny rotations)
            let hr = 1e-4;
            let rp = chain.kinematics(&state_at(&tracks, t + hr))[i].rot;
            let rm = chain.kinematics(&state_at(&tracks, t - hr))[i].rot;
            let w_fd = (rp * rm.inverse()).scaled_axis() / (2.0 * hr);
            assert!((v_fd - k0[i].com_vel_m_s).norm() < 1e-5 * k0[i].com_vel_m_s.norm().max(1.0));
            assert!((a_fd - k0[i].com_acc_m_s2).norm() < 1e-4 * k0[i].com_acc_m_s2.norm().max(1.0));
            assert!(
                (al_fd - k0[i].alpha_world_rad_s2).norm()
                    < 1e-4 * k0[i].alpha_world_rad_s2.norm().max(1.0)
            );
            assert!(
                (w_fd - k0[i].omega_world_rad_s).norm()
                    < 1e-4 * k0[i].omega_world_rad_s.norm().max(1.0)
            );
        }
    }
}
