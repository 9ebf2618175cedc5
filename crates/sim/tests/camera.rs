//! The optical baseline: exact when noise-free and unfiltered on a slow
//! gesture, and blunted on a pitch the way the thesis says cameras are.

use inkine_sim::camera::{CameraConfig, camera_estimate};
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use inkine_sim::sensor::SensorErrors;

const DEG: f64 = 180.0 / std::f64::consts::PI;

fn session(kind: GestureKind) -> inkine_sim::scenario::Session {
    Scenario {
        gestures: vec![kind],
        lead_in_s: 0.5,
        rest_s: 0.5,
        errors: SensorErrors::all(),
        ..Scenario::default()
    }
    .build()
}

#[test]
fn noise_free_camera_tracks_a_slow_gesture() {
    let s = session(GestureKind::ArmRoll);
    let g = &s.truth[0];
    let cfg = CameraConfig {
        rate_hz: 400.0,
        noise_m: 0.0,
        cutoff_hz: None,
        ..CameraConfig::default()
    };
    let est = camera_estimate(&s, g, &cfg);
    assert!(est.samples.len() > 1000);
    let mut worst_angle: f64 = 0.0;
    let mut worst_moment: f64 = 0.0;
    let mut peak_moment: f64 = 0.0;
    for c in &est.samples {
        let t = g.at(c.t_s);
        worst_angle =
            worst_angle.max((c.angles.elbow_flexion_rad - t.angles.elbow_flexion_rad).abs() * DEG);
        worst_angle = worst_angle
            .max((c.angles.shoulder_abduction_rad - t.angles.shoulder_abduction_rad).abs() * DEG);
        let (mc, mt) = (c.joints[2].moment_world_n_m, t.joints[2].moment_world_n_m);
        let d =
            ((mc[0] - mt[0]).powi(2) + (mc[1] - mt[1]).powi(2) + (mc[2] - mt[2]).powi(2)).sqrt();
        worst_moment = worst_moment.max(d);
        peak_moment = peak_moment.max((mt[0].powi(2) + mt[1].powi(2) + mt[2].powi(2)).sqrt());
    }
    assert!(worst_angle < 0.01, "angle error {worst_angle} deg");
    assert!(
        worst_moment < 0.01 * peak_moment,
        "shoulder moment error {worst_moment} of {peak_moment} N m"
    );
}

#[test]
fn camera_blunts_the_pitch() {
    let s = session(GestureKind::Pitch);
    let g = &s.truth[0];
    let truth = g.table(1000.0);
    let true_peak_ir = truth
        .samples
        .iter()
        .map(|x| x.clinical.shoulder_ir_moment_n_m.abs())
        .fold(0.0, f64::max);
    let true_peak_w = truth
        .samples
        .iter()
        .map(|x| x.segments[2].omega_body_rad_s[1].abs())
        .fold(0.0, f64::max);
    for rate in [100.0, 400.0] {
        let est = camera_estimate(
            &s,
            g,
            &CameraConfig {
                rate_hz: rate,
                ..CameraConfig::default()
            },
        );
        let cam_ir = est
            .samples
            .iter()
            .map(|x| x.clinical.shoulder_ir_moment_n_m.abs())
            .fold(0.0, f64::max);
        let cam_w = est
            .samples
            .iter()
            .map(|x| x.segments[2].omega_body_rad_s[1].abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{rate} Hz: IR moment {cam_ir:.0} of {true_peak_ir:.0} N m, humerus axial rate {:.0} of {:.0} deg/s",
            cam_w * DEG,
            true_peak_w * DEG
        );
        assert!(
            cam_w < 0.85 * true_peak_w && cam_w > 0.3 * true_peak_w,
            "{rate} Hz"
        );
        assert!(cam_ir < true_peak_ir, "{rate} Hz");
    }
}
