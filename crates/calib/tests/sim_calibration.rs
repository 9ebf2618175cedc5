//! The calibration procedures against the simulator's calibration
//! sessions, for every node of a session, every sensor and axis:
//! recovered slopes within 0.2 % (turntable, static poses) and 1 % (drill),
//! offsets within one LSB of the truth.
//!
//! The sessions run with every sensor error on (spread, noise, turn-on
//! bias, LED spikes, saturation, clock drift) except thermal drift; the
//! truth offset is the sim's offset moved by the node's turn-on bias, which
//! is what a calibration measures. Poses and runs last 3 s (the thesis
//! used 8 s; 3 s already averages the noise far below an LSB).

mod common;

use common::{calibration_errors, records, session, true_channel};
use inkine_calib::procedure::{
    RateFitSettings, RateRun, SpinFitSettings, SpinRun, StaticFitSettings, StaticPose,
    fit_acc_centripetal, fit_acc_static, fit_gyro_rate,
};
use inkine_calib::recording::channel_counts;
use inkine_calib::{Sensor, Sign};
use inkine_sim::calibration::{
    CalibrationRecording, StepReference, drill, static_poses, turntable,
};

const STEP_S: f64 = 3.0;

/// The thesis hardware: the low-range accelerometer's y axis is mounted
/// reversed; every other channel rises with its value.
fn expected_sign(sensor: Sensor, axis: usize) -> Sign {
    if sensor == Sensor::LowAcc && axis == 1 {
        Sign::Negative
    } else {
        Sign::Positive
    }
}

/// The node-ms window of step `i`, trimmed of the edges where the rig moves
/// (and the 2 ms of a low record's earlier axes).
fn window(rec: &CalibrationRecording, i: usize) -> std::ops::Range<u64> {
    let (a, b) = rec.step_window_ms(&rec.steps[i]);
    a + 50..b.saturating_sub(5)
}

struct Check {
    what: String,
    slope_rel_err: f64,
    offset_err_lsb: f64,
}

fn check(what: String, fit: &inkine_calib::ChannelCal, truth: &inkine_calib::ChannelCal) -> Check {
    Check {
        what,
        slope_rel_err: (fit.slope_counts_per_si / truth.slope_counts_per_si - 1.0).abs(),
        offset_err_lsb: (fit.offset_counts - truth.offset_counts).abs(),
    }
}

fn assert_all(checks: &[Check], max_slope_rel: f64) {
    let worst_slope = checks.iter().map(|c| c.slope_rel_err).fold(0.0, f64::max);
    let worst_offset = checks.iter().map(|c| c.offset_err_lsb).fold(0.0, f64::max);
    eprintln!(
        "{} channels: worst slope error {:.4} %, worst offset error {:.3} LSB",
        checks.len(),
        100.0 * worst_slope,
        worst_offset
    );
    for c in checks {
        assert!(
            c.slope_rel_err < max_slope_rel && c.offset_err_lsb < 1.0,
            "{}: slope off by {:.4} %, offset by {:.3} LSB",
            c.what,
            100.0 * c.slope_rel_err,
            c.offset_err_lsb
        );
    }
}

#[test]
fn static_poses_give_the_low_range_accelerometer() {
    let s = session(calibration_errors(), 11);
    let mut checks = Vec::new();
    for node in &s.nodes {
        let rec = static_poses(node, STEP_S, 1);
        let recs = records(&rec.log);
        let id = node.node.id();
        for axis in 0..3 {
            let data: Vec<(f64, Vec<u16>)> = rec
                .steps
                .iter()
                .enumerate()
                .filter_map(|(i, st)| match st.reference {
                    StepReference::Pose {
                        axis: a,
                        g_along_axis,
                    } if a == axis => Some((
                        g_along_axis,
                        channel_counts(&recs, id, Sensor::LowAcc, axis, window(&rec, i)),
                    )),
                    _ => None,
                })
                .collect();
            let poses: Vec<StaticPose> = data
                .iter()
                .map(|(g, c)| StaticPose {
                    reference_g: *g,
                    counts: c,
                })
                .collect();
            let what = format!("node {id} low acc axis {axis}");
            let settings =
                StaticFitSettings::default().expecting(expected_sign(Sensor::LowAcc, axis));
            let fit = fit_acc_static(&what, &poses, &settings).unwrap_or_else(|e| panic!("{e}"));
            checks.push(check(
                what,
                &fit.channel,
                &true_channel(node, Sensor::LowAcc, axis),
            ));
        }
    }
    assert_all(&checks, 0.002);
}

#[test]
fn turntable_gives_the_low_range_gyroscope() {
    let s = session(calibration_errors(), 12);
    let mut checks = Vec::new();
    for node in &s.nodes {
        let rec = turntable(node, STEP_S, 4);
        let recs = records(&rec.log);
        let id = node.node.id();
        for axis in 0..3 {
            let data: Vec<(f64, u32, Vec<u16>)> = rec
                .steps
                .iter()
                .enumerate()
                .filter_map(|(i, st)| match st.reference {
                    StepReference::Turntable {
                        axis: a,
                        tachometer_rpm,
                        stripes,
                    } if a == axis => Some((
                        tachometer_rpm,
                        stripes,
                        channel_counts(&recs, id, Sensor::LowGyro, axis, window(&rec, i)),
                    )),
                    _ => None,
                })
                .collect();
            let runs: Vec<RateRun> = data
                .iter()
                .map(|(t, n, c)| RateRun {
                    tach_per_min: *t,
                    stripes: *n,
                    counts: c,
                })
                .collect();
            let what = format!("node {id} low gyro axis {axis}");
            let settings =
                RateFitSettings::turntable().expecting(expected_sign(Sensor::LowGyro, axis));
            let fit = fit_gyro_rate(&what, &runs, &settings).unwrap_or_else(|e| panic!("{e}"));
            assert!(fit.quality.precision_pct < 0.2, "{what}: {:?}", fit.quality);
            checks.push(check(
                what,
                &fit.channel,
                &true_channel(node, Sensor::LowGyro, axis),
            ));
        }
    }
    assert_all(&checks, 0.002);
}

#[test]
fn drill_gives_the_high_range_gyroscope_and_accelerometer() {
    let s = session(calibration_errors(), 13);
    let mut gyro = Vec::new();
    let mut acc = Vec::new();
    for node in &s.nodes {
        let rec = drill(node, STEP_S, 0.032);
        let recs = records(&rec.log);
        let id = node.node.id();
        for axis in 0..3 {
            // The gyro axis on the spin axis, with the tachometer over one stripe.
            let data: Vec<(f64, Vec<u16>)> = rec
                .steps
                .iter()
                .enumerate()
                .filter_map(|(i, st)| match st.reference {
                    StepReference::Drill {
                        axis: a,
                        tachometer_rpm,
                        ..
                    } if a == axis => Some((
                        tachometer_rpm,
                        channel_counts(&recs, id, Sensor::HighGyro, axis, window(&rec, i)),
                    )),
                    _ => None,
                })
                .collect();
            let runs: Vec<RateRun> = data
                .iter()
                .map(|(t, c)| RateRun {
                    tach_per_min: *t,
                    stripes: 1,
                    counts: c,
                })
                .collect();
            let what = format!("node {id} high gyro axis {axis}");
            let settings =
                RateFitSettings::drill().expecting(expected_sign(Sensor::HighGyro, axis));
            let fit = fit_gyro_rate(&what, &runs, &settings).unwrap_or_else(|e| panic!("{e}"));
            gyro.push(check(
                what,
                &fit.channel,
                &true_channel(node, Sensor::HighGyro, axis),
            ));

            // The accelerometer axis pointing radially outward.
            let data: Vec<(f64, f64, Vec<u16>)> = rec
                .steps
                .iter()
                .enumerate()
                .filter_map(|(i, st)| match st.reference {
                    StepReference::Drill {
                        radial_axis,
                        tachometer_rpm,
                        radius_m,
                        ..
                    } if radial_axis == axis => Some((
                        tachometer_rpm.abs(),
                        radius_m,
                        channel_counts(&recs, id, Sensor::HighAcc, axis, window(&rec, i)),
                    )),
                    _ => None,
                })
                .collect();
            let runs: Vec<SpinRun> = data
                .iter()
                .map(|(rpm, r, c)| SpinRun {
                    rpm: *rpm,
                    radius_m: *r,
                    axis_toward_centre: Sign::Negative,
                    static_m_s2: 0.0,
                    counts: c,
                })
                .collect();
            let what = format!("node {id} high acc axis {axis}");
            let settings =
                SpinFitSettings::default().expecting(expected_sign(Sensor::HighAcc, axis));
            let fit =
                fit_acc_centripetal(&what, &runs, &settings).unwrap_or_else(|e| panic!("{e}"));
            acc.push(check(
                what,
                &fit.channel,
                &true_channel(node, Sensor::HighAcc, axis),
            ));
        }
    }
    assert_all(&gyro, 0.01);
    assert_all(&acc, 0.01);
}
