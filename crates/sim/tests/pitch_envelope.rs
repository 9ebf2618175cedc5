//! The default fastball lands inside the college-pitcher envelope of the
//! issue once low-passed at 20 Hz (zero-lag 2nd-order Butterworth run
//! forward and backward, as optical labs process), with sharper raw peaks.

use inkine_sim::body::{Anthropometrics, BspTable};
use inkine_sim::filter::{Butterworth, derivative};
use inkine_sim::gesture::{Gesture, GestureParams};
use inkine_sim::skeleton::{Handedness, Held};
use inkine_sim::truth::{AthleteModel, GestureTruth, TruthTable};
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
        check_envelope(&table_seeded(Handedness::Right, seed));
    }
}

fn check_envelope(t: &TruthTable) {
    let s = &t.samples;
    let dt = 1e-3;
    let er: Vec<f64> = s
        .iter()
        .map(|x| x.angles.shoulder_external_rotation_rad * DEG)
        .collect();
    let er_f = Butterworth::lowpass(2, 20.0, 1000.0).filtfilt(&er);
    within("max external rotation (deg)", peak(&er_f), 169.0, 10.0, 2.0);
    let ir = peaks(derivative(&er, dt).iter().map(|x| -x).collect());
    within("IR velocity (deg/s)", ir.filtered, 4531.0, 316.0, 2.0);
    assert!(
        ir.raw >= 6500.0,
        "raw IR velocity {:.0} should be sharper",
        ir.raw
    );
    let el: Vec<f64> = s.iter().map(|x| x.angles.elbow_flexion_rad * DEG).collect();
    let ext = peaks(derivative(&el, dt).iter().map(|x| -x).collect());
    within(
        "elbow extension velocity (deg/s)",
        ext.filtered,
        2465.0,
        239.0,
        2.0,
    );
    let torso = peaks(
        s.iter()
            .map(|x| x.segments[1].omega_world_rad_s[1] * DEG)
            .collect(),
    );
    within(
        "torso rotation velocity (deg/s)",
        torso.filtered,
        1055.0,
        88.0,
        2.0,
    );
    let pelvis = peaks(
        s.iter()
            .map(|x| x.segments[0].omega_world_rad_s[1] * DEG)
            .collect(),
    );
    within(
        "pelvis rotation velocity (deg/s)",
        pelvis.filtered,
        752.0,
        94.0,
        2.0,
    );
    let varus = peaks(
        s.iter()
            .map(|x| x.clinical.elbow_varus_moment_n_m)
            .collect(),
    );
    within("elbow varus moment (N m)", varus.filtered, 111.0, 20.0, 2.0);
    assert!(varus.raw > varus.filtered);
    let irm = peaks(
        s.iter()
            .map(|x| x.clinical.shoulder_ir_moment_n_m)
            .collect(),
    );
    within("shoulder IR moment (N m)", irm.filtered, 106.0, 19.0, 2.0);
    // Arm acceleration (MER to release) of 30–50 ms.
    let release = t.instants.release_s.unwrap_or(0.0);
    let i_mer = er
        .iter()
        .enumerate()
        .fold(0, |b, (i, &x)| if x > er[b] { i } else { b });
    let phase = release - s[i_mer].t_s;
    assert!(
        (0.02..=0.06).contains(&phase),
        "arm acceleration phase {phase:.3} s"
    );
    // Ball speed near release, hand specific force of order 100 g, shoulder
    // compression of order 1000 N after release.
    let ball = peak(
        &s.iter()
            .filter(|x| x.ball_in_hand)
            .map(|x| x.held_speed_m_s)
            .collect::<Vec<_>>(),
    );
    assert!((27.0..=42.0).contains(&ball), "ball speed {ball:.1} m/s");
    let hand_g = peak(
        &s.iter()
            .map(|x| {
                let a = x.segments[4].com_acc_m_s2;
                ((a[0]).powi(2) + (a[1] + 9.81).powi(2) + a[2].powi(2)).sqrt() / 9.81
            })
            .collect::<Vec<_>>(),
    );
    assert!(
        (60.0..=400.0).contains(&hand_g),
        "hand specific force {hand_g:.0} g"
    );
    let comp = peak(
        &s.iter()
            .filter(|x| (x.t_s - release).abs() < 0.05)
            .map(|x| x.clinical.shoulder_compression_n)
            .collect::<Vec<_>>(),
    );
    assert!(
        (500.0..=2500.0).contains(&comp),
        "compression around release {comp:.0} N"
    );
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
