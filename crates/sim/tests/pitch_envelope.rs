//! The default fastball lands inside the college-pitcher envelope of the
//! issue (within two standard deviations of each mean) once low-passed at
//! 20 Hz (a 2nd-order Butterworth run forward and backward: the labs'
//! zero-lag 4th order), with sharper raw peaks; its timing (kinematic
//! sequence, 30–50 ms arm acceleration, distraction after release), ball
//! and hand speeds, and the nodes' sensors stay inside their ranges.

use inkine_sim::body::{Anthropometrics, BspTable};
use inkine_sim::filter::{Butterworth, derivative};
use inkine_sim::gesture::{Gesture, GestureParams};
use inkine_sim::math::G0;
use inkine_sim::sensor::{NodeId, NodeKinematics, nominal_placement};
use inkine_sim::skeleton::{Handedness, Held};
use inkine_sim::truth::{AthleteModel, GestureTruth, TruthSample, TruthTable};
use std::sync::Arc;

const DEG: f64 = 180.0 / std::f64::consts::PI;

fn table(hand: Handedness) -> TruthTable {
    table_seeded(hand, 7)
}

fn table_seeded(hand: Handedness, seed: u64) -> TruthTable {
    let model = Arc::new(AthleteModel::new(
        Anthropometrics::default(),
        BspTable::DeLeva,
        hand,
    ));
    let release = 2.0;
    let gesture = Gesture::pitch(release, &GestureParams::default(), seed);
    // Only the throw itself is needed for the peaks.
    let gt = GestureTruth {
        model,
        gesture,
        index: 0,
        held: Held::Ball { release_s: release },
        margin_s: 0.0,
    };
    let mut t = gt.table(0.5);
    t.samples = (-600..=600)
        .map(|k| gt.at(release + k as f64 * 1e-3))
        .collect();
    t
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(f64::NEG_INFINITY, |a, &x| a.max(x))
}

struct Peaks {
    raw: f64,
    filtered: f64,
}

fn peaks(v: Vec<f64>) -> Peaks {
    let f = Butterworth::lowpass(2, 20.0, 1000.0).filtfilt(&v);
    Peaks {
        raw: peak(&v),
        filtered: peak(&f),
    }
}

fn within(name: &str, x: f64, mean: f64, sd: f64, k: f64) {
    assert!(
        (x - mean).abs() <= k * sd,
        "{name}: {x:.1} outside {mean} ± {k}·{sd}"
    );
}

#[test]
fn pitch_is_inside_the_college_envelope() {
    // Three pitches of a session: the seed varies rates and angles by ±3 %.
    for seed in [7, 8, 9] {
        check_envelope(&table_seeded(Handedness::Right, seed), seed);
    }
}

/// Index of the largest value.
fn argmax(v: &[f64]) -> usize {
    v.iter()
        .enumerate()
        .fold(0, |b, (i, &x)| if x > v[b] { i } else { b })
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn check_envelope(t: &TruthTable, seed: u64) {
    let s = &t.samples;
    let dt = 1e-3;
    let release = t.instants.release_s.unwrap_or(0.0);
    let time = |i: usize| s[i].t_s - release;
    let lab = |v: &[f64]| Butterworth::lowpass(2, 20.0, 1000.0).filtfilt(v);
    let er: Vec<f64> = s
        .iter()
        .map(|x| x.angles.shoulder_external_rotation_rad * DEG)
        .collect();
    within(
        "max external rotation (deg)",
        peak(&lab(&er)),
        169.0,
        10.0,
        2.0,
    );
    let ir_vel: Vec<f64> = derivative(&er, dt).iter().map(|x| -x).collect();
    let ir = peaks(ir_vel.clone());
    within("IR velocity (deg/s)", ir.filtered, 4531.0, 316.0, 2.0);
    assert!(
        ir.raw >= 7000.0,
        "raw IR velocity {:.0} should be sharper",
        ir.raw
    );
    let el: Vec<f64> = s.iter().map(|x| x.angles.elbow_flexion_rad * DEG).collect();
    let ext_vel: Vec<f64> = derivative(&el, dt).iter().map(|x| -x).collect();
    let ext = peaks(ext_vel.clone());
    within(
        "elbow extension velocity (deg/s)",
        ext.filtered,
        2465.0,
        239.0,
        2.0,
    );
    assert!(ext.raw > ext.filtered);
    let torso_vel: Vec<f64> = s
        .iter()
        .map(|x| x.segments[1].omega_world_rad_s[1] * DEG)
        .collect();
    let torso = peaks(torso_vel.clone());
    within(
        "torso rotation velocity (deg/s)",
        torso.filtered,
        1055.0,
        88.0,
        2.0,
    );
    let pelvis_vel: Vec<f64> = s
        .iter()
        .map(|x| x.segments[0].omega_world_rad_s[1] * DEG)
        .collect();
    let pelvis = peaks(pelvis_vel.clone());
    within(
        "pelvis rotation velocity (deg/s)",
        pelvis.filtered,
        752.0,
        94.0,
        2.0,
    );
    let varus_n_m: Vec<f64> = s
        .iter()
        .map(|x| x.clinical.elbow_varus_moment_n_m)
        .collect();
    let varus = peaks(varus_n_m.clone());
    within("elbow varus moment (N m)", varus.filtered, 111.0, 20.0, 2.0);
    assert!(varus.raw > varus.filtered);
    let irm_n_m: Vec<f64> = s
        .iter()
        .map(|x| x.clinical.shoulder_ir_moment_n_m)
        .collect();
    let irm = peaks(irm_n_m.clone());
    within("shoulder IR moment (N m)", irm.filtered, 106.0, 19.0, 2.0);
    assert!(irm.raw > irm.filtered);
    // The lab's moment peaks fall in late cocking / arm acceleration.
    for (name, v) in [("varus", &varus_n_m), ("IR moment", &irm_n_m)] {
        let at = time(argmax(&lab(v)));
        assert!((-0.1..=0.0).contains(&at), "{name} peaks at {at:+.3} s");
    }
    // Timing: the kinematic sequence pelvis, torso, elbow extension, then
    // internal rotation peaking at release; arm acceleration (maximum
    // external rotation to release) of 30–50 ms.
    let (t_pelvis, t_torso, t_ext, t_ir) = (
        time(argmax(&pelvis_vel)),
        time(argmax(&torso_vel)),
        time(argmax(&ext_vel)),
        time(argmax(&ir_vel)),
    );
    assert!(
        t_pelvis < t_torso && t_torso < t_ext && t_ext < t_ir,
        "sequence pelvis {t_pelvis:+.3}, torso {t_torso:+.3}, elbow {t_ext:+.3}, IR {t_ir:+.3}"
    );
    assert!(t_ir.abs() <= 0.01, "IR velocity peaks at {t_ir:+.3} s");
    let phase = -time(argmax(&er));
    assert!(
        (0.03..=0.05).contains(&phase),
        "arm acceleration phase {phase:.3} s"
    );
    // Ball speed 84.7 ± 4.7 mph at release, the hand nearly as fast.
    let in_hand: Vec<&TruthSample> = s.iter().filter(|x| x.ball_in_hand).collect();
    let ball: Vec<f64> = in_hand.iter().map(|x| x.held_speed_m_s).collect();
    let i_ball = argmax(&ball);
    within("ball speed (m/s)", ball[i_ball], 37.9, 2.1, 2.0);
    assert!(
        in_hand[i_ball].t_s > release - 0.005,
        "ball fastest {:.3} s before release",
        release - in_hand[i_ball].t_s
    );
    let last = in_hand[in_hand.len() - 1];
    let hand = norm(last.segments[4].com_vel_m_s);
    assert!(
        hand >= 0.75 * last.held_speed_m_s,
        "hand {hand:.1} m/s vs ball {:.1} m/s at release",
        last.held_speed_m_s
    );
    // Shoulder distraction: about 1000 N after release (arm deceleration),
    // more than at any instant before.
    let distraction = |after: bool| {
        peak(
            &s.iter()
                .filter(|x| (x.t_s >= release) == after && x.t_s < release + 0.1)
                .map(|x| x.clinical.shoulder_compression_n)
                .collect::<Vec<_>>(),
        )
    };
    let (before, after) = (distraction(false), distraction(true));
    // The envelope report (20 Hz figures, raw in parentheses): run with --nocapture.
    eprintln!(
        "seed {seed}: ER {:.0}°, IR {:.0} ({:.0} raw) °/s, elbow {:.0}, torso {:.0}, pelvis {:.0} °/s, \
         varus {:.0} ({:.0} raw), IR moment {:.0} ({:.0} raw) N·m, ball {:.1} m/s (hand {hand:.1}), \
         distraction {after:.0} N after / {before:.0} N before, arm acceleration {:.0} ms",
        peak(&lab(&er)),
        ir.filtered,
        ir.raw,
        ext.filtered,
        torso.filtered,
        pelvis.filtered,
        varus.filtered,
        varus.raw,
        irm.filtered,
        irm.raw,
        ball[i_ball],
        phase * 1e3
    );
    assert!(
        (800.0..=1600.0).contains(&after) && after > before,
        "seed {seed}: distraction {after:.0} N after release, {before:.0} N before"
    );
}

/// The nodes' specific force and rate at their nominal places: inside the
/// high-range sensors (±120 g, ±10000 °/s), the hand node under ~110 g.
#[test]
fn default_pitch_stays_inside_the_high_range_sensors() {
    for seed in [7, 8, 9] {
        let model = Arc::new(AthleteModel::new(
            Anthropometrics::default(),
            BspTable::DeLeva,
            Handedness::Right,
        ));
        let release = 2.0;
        let gesture = Gesture::pitch(release, &GestureParams::default(), seed);
        for node in NodeId::ALL {
            let seg = node.segment();
            let place = nominal_placement(node, model.body.segment(seg).length_m);
            let (mut f_max, mut axis_max, mut w_max) = (0.0f64, 0.0f64, 0.0f64);
            for k in -300..=300 {
                let kin = model.kinematics(&gesture, release + k as f64 * 1e-3);
                let nk = NodeKinematics::from_link(&kin[seg.index()], &place, &model.gravity_m_s2);
                f_max = f_max.max(nk.specific_force_node_m_s2.norm() / G0);
                axis_max = axis_max.max(nk.specific_force_node_m_s2.amax() / G0);
                w_max = w_max.max(nk.omega_node_rad_s.amax() * DEG);
            }
            eprintln!(
                "seed {seed} {node:?}: |f| {f_max:.0} g, one axis {axis_max:.0} g, {w_max:.0} deg/s"
            );
            assert!(
                axis_max < 115.0 && w_max < 9500.0,
                "seed {seed} {node:?}: {axis_max:.0} g, {w_max:.0} deg/s on one axis"
            );
            if node == NodeId::Hand {
                assert!(
                    (60.0..=110.0).contains(&f_max),
                    "seed {seed}: hand node {f_max:.0} g"
                );
            }
        }
    }
}

#[test]
fn left_hander_is_the_mirror_image() {
    let r = table(Handedness::Right);
    let l = table(Handedness::Left);
    for (a, b) in r.samples.iter().zip(&l.samples).step_by(37) {
        // Positions mirror in world x; clinical angles and moments agree.
        for k in 0..5 {
            let (pa, pb) = (a.segments[k].com_m, b.segments[k].com_m);
            assert!(
                (pa[0] + pb[0]).abs() < 1e-9
                    && (pa[1] - pb[1]).abs() < 1e-9
                    && (pa[2] - pb[2]).abs() < 1e-9
            );
        }
        let d = (a.angles.shoulder_external_rotation_rad - b.angles.shoulder_external_rotation_rad)
            .abs();
        assert!(d < 1e-9, "ER differs by {d}");
        assert!(
            (a.clinical.elbow_varus_moment_n_m - b.clinical.elbow_varus_moment_n_m).abs() < 1e-6
        );
        assert!(
            (a.clinical.shoulder_ir_moment_n_m - b.clinical.shoulder_ir_moment_n_m).abs() < 1e-6
        );
        for k in 0..3 {
            assert!((a.angles.shoulder_yxy_rad[k] - b.angles.shoulder_yxy_rad[k]).abs() < 1e-6);
        }
    }
}

#[test]
fn truth_exports_round_trip() {
    let mut t = table(Handedness::Right);
    t.samples.truncate(20);
    let bytes = t.to_bytes().expect("serialise");
    let back = TruthTable::from_bytes(&bytes).expect("deserialise");
    assert_eq!(back, t);
    let mut csv = Vec::new();
    t.write_csv(&mut csv).expect("csv");
    let text = String::from_utf8(csv).expect("utf8");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 21);
    let ncol = TruthTable::csv_header().len();
    assert!(lines.iter().all(|l| l.split(',').count() == ncol));
    assert!(lines[0].contains("shoulder_moment_world_x_n_m"));
}
