//! End-to-end orientation accuracy and framing on the simulator's pitch, against its
//! exact truth: every node under 2° RMS over the framed gesture with the full sensor
//! model (through the logs, the decoder and calibration, with the sim's true
//! calibration), noise-free under 0.1°. The 6-axis, compass-mode, forward,
//! compass-alone and gyro-alone figures are printed beside (run with `--nocapture`).
//! Framing is tested in `sim_framing.rs`, the comparison with VQF in `sim_vqf.rs`.

#[allow(dead_code)]
mod sim_support;

use inkine_fusion::frames::{CompassFrame, Orientation, angle_between};
use inkine_fusion::framing::{
    FramingSettings, NodeSignals, find_gestures, frame_gesture, initial_orientation,
};
use inkine_fusion::orientation::{
    GyroIntegrator, HeadingInput, OrientationFilter, Sample, Settings, smooth, smooth_stream,
};
use inkine_sim::gesture::GestureKind;
use inkine_sim::sensor::SensorErrors;
use nalgebra::Vector3;
use sim_support::{DT, Exact, TrueSignals, exact, session, stream_of, true_boundaries, truth_of};
/// Rest included before and after a framed gesture when smoothing, samples.
const MARGIN: usize = 1400;
/// Framing boundary tolerance against the true boundaries
/// ([`sim_support::true_boundaries`]), ms.
const BOUNDARY_TOLERANCE_MS: f64 = 20.0;
/// Noise-free accuracy bound, degrees RMS (the target; the worst node
/// measures 0.008°).
const NOISE_FREE_LIMIT_DEG: f64 = 0.1;

fn rms_deg(est: &[Orientation], truth: &[Orientation]) -> f64 {
    let sq: f64 = est
        .iter()
        .zip(truth)
        .map(|(a, b)| angle_between(a, b).to_degrees().powi(2))
        .sum();
    (sq / est.len().max(1) as f64).sqrt()
}

#[test]
fn noise_free_pitch_every_node_accuracy() {
    let s = session(GestureKind::Pitch, SensorErrors::none(), 3);
    let nodes: Vec<Exact> = s.nodes.iter().map(|n| exact(&s, n)).collect();
    let signals: Vec<NodeSignals<'_>> = nodes
        .iter()
        .map(|e| NodeSignals {
            gyro_rad_s: &e.gyro,
            acc_m_s2: &e.acc,
        })
        .collect();
    let framing = FramingSettings::default();
    let gestures = find_gestures(&signals, &framing).unwrap();
    assert_eq!(gestures.len(), 1, "{gestures:?}");
    let g = gestures[0];
    let inst = s.truth[0].instants();
    let truth_signals: Vec<TrueSignals<'_>> = nodes
        .iter()
        .map(|e| TrueSignals {
            gyro_rad_s: &e.gyro,
            acc_m_s2: &e.acc,
        })
        .collect();
    let (t_start, t_end) = true_boundaries(
        &truth_signals,
        (inst.start_s / DT).round() as usize,
        (inst.end_s / DT).round() as usize,
        framing.initial_tolerance,
        framing.initial_tolerance * framing.rest_rate_per_tolerance_rad_s,
    );
    eprintln!(
        "noise-free framing: start {} (truth {t_start}, parametric {:.0}), end {} (truth {t_end}, parametric {:.0})",
        g.start,
        inst.start_s / DT,
        g.end,
        inst.end_s / DT
    );
    assert!(
        g.start.abs_diff(t_start) as f64 <= BOUNDARY_TOLERANCE_MS
            && g.end.abs_diff(t_end) as f64 <= BOUNDARY_TOLERANCE_MS,
        "framed {g:?} vs truth {t_start}..{t_end}"
    );
    let lo = g.start.saturating_sub(MARGIN);
    let hi = (g.end + MARGIN).min(nodes[0].truth.len());
    for (node, e) in s.nodes.iter().zip(&nodes) {
        let samples: Vec<Sample> = (lo..hi)
            .map(|k| Sample {
                gyro_rad_s: e.gyro[k],
                acc_m_s2: Some(e.acc[k]),
                heading: (k % 150 == 0).then_some(HeadingInput::Magnetometer(e.mag[k])),
                dt_s: DT,
            })
            .collect();
        let q = smooth(&Settings::default(), &samples);
        let framed = (g.start - lo)..(g.end - lo);
        let err = rms_deg(&q[framed.clone()], &e.truth[g.start..g.end]);
        // Gyro alone from the true start orientation (the rectangle rule, the thesis').
        let mut gi = GyroIntegrator::new(e.truth[g.start]);
        let gyro_only: Vec<Orientation> = (g.start..g.end)
            .map(|k| {
                gi.update(&e.gyro[k], DT);
                gi.orientation()
            })
            .collect();
        // And as the filter integrates instantaneous samples.
        let mut gi = GyroIntegrator::instantaneous(e.truth[g.start], &e.gyro[g.start]);
        let gyro_inst: Vec<Orientation> = (g.start + 1..=g.end)
            .map(|k| {
                gi.update(&e.gyro[k], DT);
                gi.orientation()
            })
            .collect();
        eprintln!(
            "noise-free {:?}: smoothed {err:.4}° RMS, gyro-only {:.4}° (rectangle), {:.4}° (instantaneous)",
            node.node,
            rms_deg(&gyro_only, &e.truth[g.start..g.end]),
            rms_deg(&gyro_inst, &e.truth[g.start + 1..=g.end])
        );
        // The sim's gyro samples are instantaneous rates: the rectangle rule above
        // reaches 0.42° from the true start; the trapezoid with its coning term
        // 0.02–0.04°, the filter's parabola-Simpson-coning step 0.001°. The rest of the
        // former 0.22–0.30° was gravity updates during slow motion, whose horizontal
        // acceleration the |f| gate cannot see; the smoother takes gravity only where
        // the node is quasi-static on both sides of the sample.
        assert!(err < NOISE_FREE_LIMIT_DEG, "{:?}: {err}° RMS", node.node);
    }
}

// ---- the full sensor model, through logs, decoder and calibration ----

#[test]
fn full_sensor_model_pitch_every_node_under_two_degrees() {
    full_sensor_model(GestureKind::Pitch, 7);
}

#[test]
fn full_sensor_model_swing_every_node_under_two_degrees() {
    full_sensor_model(GestureKind::Swing, 8);
}

fn full_sensor_model(kind: GestureKind, seed: u64) {
    let s = session(kind, SensorErrors::all(), seed);
    let framing = FramingSettings::default();
    let cf = CompassFrame::default();
    let mut worst = 0.0f64;
    for node in &s.nodes {
        let stream = stream_of(&s, node);
        let truth = truth_of(node, &stream);
        let gyro: Vec<Vector3<f64>> = stream
            .samples
            .iter()
            .map(|x| x.angular_rate_rad_s)
            .collect();
        let acc: Vec<Vector3<f64>> = stream
            .samples
            .iter()
            .map(|x| x.specific_force_m_s2)
            .collect();
        let sig = NodeSignals {
            gyro_rad_s: &gyro,
            acc_m_s2: &acc,
        };
        let g = frame_gesture(&[sig], &framing).expect("framed");
        let lo = g.start.saturating_sub(MARGIN);
        let hi = (g.end + MARGIN).min(truth.len());
        let framed = (g.start - lo)..(g.end - lo);
        let t = &truth[g.start..g.end];
        let nine = smooth_stream(&Settings::default(), &stream, lo..hi);
        let e9 = rms_deg(&nine[framed.clone()], t);
        let six = smooth_stream(&Settings::six_axis(), &stream, lo..hi);
        // 6-axis: heading is unobservable, so its figure is the tilt error (the angle
        // between the estimated and true directions of world up in node axes).
        let e6 = {
            let est = &six[framed.clone()];
            let sq: f64 = est
                .iter()
                .zip(t)
                .map(|(a, b)| {
                    (a.inverse() * Vector3::y())
                        .angle(&(b.inverse() * Vector3::y()))
                        .to_degrees()
                        .powi(2)
                })
                .sum();
            (sq / est.len() as f64).sqrt()
        };
        let comp = smooth_stream(&Settings::compass(), &stream, lo..hi);
        let ec = rms_deg(&comp[framed.clone()], t);
        // Forward (online) 9-axis filter, started at lo.
        let mut f = OrientationFilter::new(Settings::default());
        let fwd: Vec<Orientation> = stream.samples[lo..hi]
            .iter()
            .map(|x| {
                let h = x.magnetic_field_node_ut.map(HeadingInput::Magnetometer);
                f.update(
                    &x.angular_rate_rad_s,
                    Some(&x.specific_force_m_s2),
                    h.as_ref(),
                    DT,
                );
                f.orientation()
            })
            .collect();
        let ef = rms_deg(&fwd[framed.clone()], t);
        // The compass alone: its latest reading held.
        let mut last = None;
        let compass_only: Vec<Orientation> = stream.samples[..g.end]
            .iter()
            .map(|x| {
                last = x.compass_orientation.or(last);
                last.unwrap_or_else(Orientation::identity)
            })
            .collect();
        let ecomp = rms_deg(&compass_only[g.start..], t);
        // Gyro alone from the framed initial orientation (gravity + magnetometer at rest).
        let mag = stream.samples[..=g.start]
            .iter()
            .rev()
            .find_map(|x| x.magnetic_field_node_ut);
        let q0 = initial_orientation(
            &sig,
            g.start,
            mag.map(HeadingInput::Magnetometer).as_ref(),
            &cf,
            &framing,
        )
        .expect("initial orientation");
        let e0 = angle_between(&q0, &truth[g.start]).to_degrees();
        let mut gi = GyroIntegrator::instantaneous(q0, &gyro[g.start]);
        let gyro_only: Vec<Orientation> = gyro[g.start + 1..=g.end]
            .iter()
            .map(|w| {
                gi.update(w, DT);
                gi.orientation()
            })
            .collect();
        let eg = rms_deg(&gyro_only, &truth[g.start + 1..=g.end]);
        eprintln!(
            "{kind:?} full model {:?}: gesture {}..{} (tol {:.2}/{:.2}); RMS smoothed 9-axis {e9:.3}°, 6-axis tilt {e6:.3}°, compass mode {ec:.3}°, forward 9-axis {ef:.3}°, compass alone {ecomp:.3}°, gyro alone {eg:.3}° (initial {e0:.3}°)",
            node.node, g.start, g.end, g.start_tolerance, g.end_tolerance
        );
        worst = worst.max(e9);
    }
    assert!(worst < 2.0, "worst node {worst}° RMS");
}
