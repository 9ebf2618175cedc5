//! The swing and the slow optical-comparison gesture: rest at both ends,
//! plausible magnitudes, and the node-clock view of the truth.

use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use inkine_sim::sensor::{NodeId, SensorErrors};

const DEG: f64 = 180.0 / std::f64::consts::PI;

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn gestures_rest_before_and_after_and_have_their_magnitudes() {
    let s = Scenario {
        gestures: vec![GestureKind::Swing, GestureKind::ArmRoll, GestureKind::Pitch],
        errors: SensorErrors::none(),
        ..Scenario::default()
    }
    .build();
    for g in &s.truth {
        let i = g.instants();
        for t in [i.start_s - 0.01, i.end_s + 0.01] {
            let x = g.at(t);
            for seg in &x.segments {
                assert!(
                    norm(seg.omega_world_rad_s) < 1e-9 && norm(seg.com_vel_m_s) < 1e-9,
                    "{:?} moving at {t}",
                    g.kind()
                );
            }
        }
        let table = g.table(500.0);
        let peak_rate = table
            .samples
            .iter()
            .flat_map(|x| x.segments.iter().map(|s| norm(s.omega_world_rad_s)))
            .fold(0.0, f64::max)
            * DEG;
        let peak_speed = table
            .samples
            .iter()
            .map(|x| x.held_speed_m_s)
            .fold(0.0, f64::max);
        match g.kind() {
            GestureKind::Swing => {
                // Bat CoM ~27 m/s (sweet spot ~33 m/s, 75 mph) near
                // contact; pelvis and torso rates of a hitter's sequence.
                assert!(
                    (22.0..=32.0).contains(&peak_speed),
                    "bat speed {peak_speed}"
                );
                let k = table.samples.iter().enumerate().fold(0, |b, (k, x)| {
                    if x.held_speed_m_s > table.samples[b].held_speed_m_s {
                        k
                    } else {
                        b
                    }
                });
                let at = table.samples[k].t_s - i.peak_s;
                assert!(at.abs() < 0.02, "bat fastest {at:+.3} s from contact");
                let yaw_rate = |seg: usize| {
                    table
                        .samples
                        .iter()
                        .map(|x| x.segments[seg].omega_world_rad_s[1] * DEG)
                        .fold(0.0, f64::max)
                };
                let (pelvis, torso) = (yaw_rate(0), yaw_rate(1));
                assert!(
                    (550.0..=850.0).contains(&pelvis) && (900.0..=1300.0).contains(&torso),
                    "pelvis {pelvis:.0}, torso {torso:.0} deg/s"
                );
                assert!(peak_rate > 1000.0, "swing rate {peak_rate}");
            }
            GestureKind::ArmRoll => {
                assert!(peak_rate < 300.0, "slow gesture rate {peak_rate}");
                let abd = table
                    .samples
                    .iter()
                    .map(|x| x.angles.shoulder_abduction_rad * DEG)
                    .fold(0.0, f64::max);
                assert!((80.0..=100.0).contains(&abd), "arm raised to {abd}");
            }
            GestureKind::Pitch => assert!(peak_rate > 5000.0),
        }
    }
    // Gestures do not overlap, and the athlete walks smoothly from one
    // rest pose to the next: the session motion never jumps.
    for w in s.truth.windows(2) {
        assert!(w[0].instants().end_s < w[1].instants().start_s);
    }
    let mut prev = s.motion.kinematics(0.0);
    let mut t = 0.0;
    while t < s.duration_s {
        t += 1e-3;
        let k = s.motion.kinematics(t);
        for (a, b) in prev.iter().zip(&k) {
            assert!((a.com_pos_m - b.com_pos_m).norm() < 0.06, "jump at {t}");
        }
        prev = k;
    }
}

#[test]
fn truth_on_a_node_clock_matches_the_node_kinematics() {
    let s = Scenario {
        gestures: vec![GestureKind::Pitch],
        ..Scenario::default()
    }
    .build();
    let node = s.node(NodeId::Hand).expect("hand");
    let g = &s.truth[0];
    let grid = g.on_node_clock(&node.clock);
    assert!(grid.len() > 2000);
    for (node_ms, sample) in grid.iter().step_by(97) {
        let t = node.clock.session_s(node_ms * 1000);
        assert!((sample.t_s - t).abs() < 1e-12);
        let kin = node.kinematics(node_ms * 1000);
        let w_seg = sample.segments[4].omega_world_rad_s;
        let w_node_world = kin.rot * kin.omega_node_rad_s;
        assert!((w_node_world - nalgebra::Vector3::from(w_seg)).norm() < 1e-9);
    }
}
