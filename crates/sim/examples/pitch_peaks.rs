//! Prints the peaks of one simulated pitch, raw and after a 20 Hz low-pass.
use inkine_sim::body::{Anthropometrics, BspTable};
use inkine_sim::filter::Butterworth;
use inkine_sim::gesture::{Gesture, GestureParams};
use inkine_sim::skeleton::{Handedness, Held};
use inkine_sim::truth::{AthleteModel, GestureTruth};
use std::sync::Arc;

fn main() {
    let model = Arc::new(AthleteModel::new(
        Anthropometrics::default(),
        BspTable::DeLeva,
        Handedness::Right,
    ));
    let p = GestureParams {
        variability: 0.0,
        ..Default::default()
    };
    let g = model.released(Gesture::pitch(3.0, &p, 1));
    let release_s = g.instants.release_s.unwrap_or(3.0);
    let gt = GestureTruth {
        model,
        gesture: g,
        index: 0,
        held: Held::Ball { release_s },
        margin_s: 0.2,
    };
    let tab = gt.table(1000.0);
    let f = Butterworth::lowpass(2, 20.0, 1000.0);
    let d = 180.0 / std::f64::consts::PI;
    let series = |name: &str, v: Vec<f64>| {
        let fv = f.filtfilt(&v);
        let (imax, max) =
            v.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |a, (i, &x)| if x > a.1 { (i, x) } else { a },
            );
        let (jmax, fmax) =
            fv.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |a, (i, &x)| if x > a.1 { (i, x) } else { a },
            );
        println!(
            "{name:>28}: raw {max:9.1} at {:+.3}  filt {fmax:9.1} at {:+.3}",
            tab.samples[imax].t_s - release_s,
            tab.samples[jmax].t_s - release_s
        );
    };
    let s = &tab.samples;
    series(
        "ER deg",
        s.iter()
            .map(|x| x.angles.shoulder_external_rotation_rad * d)
            .collect(),
    );
    let er: Vec<f64> = s
        .iter()
        .map(|x| x.angles.shoulder_external_rotation_rad)
        .collect();
    let ird: Vec<f64> = inkine_sim::filter::derivative(&er, 0.001)
        .iter()
        .map(|x| -x * d)
        .collect();
    series("IR vel deg/s", ird);
    let el: Vec<f64> = s.iter().map(|x| x.angles.elbow_flexion_rad).collect();
    series(
        "elbow ext vel deg/s",
        inkine_sim::filter::derivative(&el, 0.001)
            .iter()
            .map(|x| -x * d)
            .collect(),
    );
    series(
        "torso yaw vel deg/s",
        s.iter()
            .map(|x| x.segments[1].omega_world_rad_s[1] * d)
            .collect(),
    );
    series(
        "pelvis yaw vel deg/s",
        s.iter()
            .map(|x| x.segments[0].omega_world_rad_s[1] * d)
            .collect(),
    );
    series(
        "elbow varus N m",
        s.iter()
            .map(|x| x.clinical.elbow_varus_moment_n_m)
            .collect(),
    );
    series(
        "shoulder IR moment N m",
        s.iter()
            .map(|x| x.clinical.shoulder_ir_moment_n_m)
            .collect(),
    );
    series(
        "shoulder -IR moment N m",
        s.iter()
            .map(|x| -x.clinical.shoulder_ir_moment_n_m)
            .collect(),
    );
    series(
        "shoulder compression N",
        s.iter()
            .map(|x| x.clinical.shoulder_compression_n)
            .collect(),
    );
    series(
        "held speed m/s",
        s.iter().map(|x| x.held_speed_m_s).collect(),
    );
    series(
        "hand |a| g",
        s.iter()
            .map(|x| {
                let a = x.segments[4].com_acc_m_s2;
                (a[0] * a[0] + a[1] * a[1] + (a[2]) * a[2]).sqrt() / 9.81
            })
            .collect(),
    );
    for t in [-0.06, -0.03, -0.015, -0.001] {
        let x = gt.at(release_s + t);
        let sh = x.segments[2].origin_m;
        let hd = x.segments[4].com_m;
        println!(
            "t {t:+.3}: hand-sh {:+.2} {:+.2} {:+.2}  hand v {:+.1} {:+.1} {:+.1}  held {:.1}  ER {:.0} el {:.0}",
            hd[0] - sh[0],
            hd[1] - sh[1],
            hd[2] - sh[2],
            x.segments[4].com_vel_m_s[0],
            x.segments[4].com_vel_m_s[1],
            x.segments[4].com_vel_m_s[2],
            x.held_speed_m_s,
            x.angles.shoulder_external_rotation_rad * d,
            x.angles.elbow_flexion_rad * d
        );
    }
    series(
        "abduction deg",
        s.iter()
            .map(|x| x.angles.shoulder_abduction_rad * d)
            .collect(),
    );
    series(
        "horiz abd deg",
        s.iter()
            .map(|x| x.angles.shoulder_horizontal_abduction_rad * d)
            .collect(),
    );
    series(
        "elbow flex deg",
        s.iter().map(|x| x.angles.elbow_flexion_rad * d).collect(),
    );
}
