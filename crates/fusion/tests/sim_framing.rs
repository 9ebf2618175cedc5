//! Gesture framing on simulated sessions with the full sensor model (through the
//! logs, the decoder and calibration): every gesture of a multi-pitch and of a
//! multi-swing session found, for the whole body and for every node alone, no
//! gesture in the rests between them, each boundary within 20 ms of the true one
//! ([`sim_support::true_boundaries`] says how the truth is defined, and why not the
//! simulator's parametric instants), and the initial orientation from gravity and
//! the magnetometer at the framed start close to the truth.

#[allow(dead_code)]
mod sim_support;

use inkine_fusion::frames::{CompassFrame, angle_between};
use inkine_fusion::framing::{FramingSettings, NodeSignals, find_gestures, initial_orientation};
use inkine_fusion::orientation::HeadingInput;
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use inkine_sim::sensor::SensorErrors;
use sim_support::{DT, OnGrid, TrueSignals, on_grid, stream_of, to_orientation, true_boundaries};

/// Boundary tolerance against the truth, ms (the issue's).
const BOUNDARY_TOLERANCE_MS: usize = 20;
/// Initial orientation at the framed start against the truth, degrees.
const INITIAL_LIMIT_DEG: f64 = 1.5;

fn check_session(kind: GestureKind, count: usize, seed: u64) {
    let s = Scenario {
        gestures: vec![kind; count],
        errors: SensorErrors::all(),
        seed,
        lead_in_s: 2.0,
        rest_s: 2.0,
        ..Scenario::default()
    }
    .build();
    let len = (s.duration_s / DT) as usize;
    let streams: Vec<_> = s.nodes.iter().map(|n| stream_of(&s, n)).collect();
    let grids: Vec<OnGrid> = s
        .nodes
        .iter()
        .zip(&streams)
        .map(|(n, st)| on_grid(n, st, len))
        .collect();
    let framing = FramingSettings::default();
    let tol = framing.initial_tolerance;
    let rate = tol * framing.rest_rate_per_tolerance_rad_s;
    let parametric: Vec<(usize, usize)> = s
        .truth
        .iter()
        .map(|t| {
            let i = t.instants();
            (
                (i.start_s / DT).round() as usize,
                (i.end_s / DT).round() as usize,
            )
        })
        .collect();
    let mut worst_ms = 0usize;
    // The whole body, then every node alone.
    let groups: Vec<(String, Vec<usize>)> =
        std::iter::once(("whole body".to_string(), (0..5).collect()))
            .chain(
                s.nodes
                    .iter()
                    .enumerate()
                    .map(|(i, n)| (format!("{:?}", n.node), vec![i])),
            )
            .collect();
    for (name, members) in &groups {
        let signals: Vec<NodeSignals<'_>> = members
            .iter()
            .map(|&i| NodeSignals {
                gyro_rad_s: &grids[i].gyro,
                acc_m_s2: &grids[i].acc,
            })
            .collect();
        let truths: Vec<TrueSignals<'_>> = members
            .iter()
            .map(|&i| TrueSignals {
                gyro_rad_s: &grids[i].true_gyro,
                acc_m_s2: &grids[i].true_acc,
            })
            .collect();
        let found = find_gestures(&signals, &framing).expect("framing");
        assert_eq!(found.len(), count, "{kind:?} {name}: {found:?}");
        for (g, &(p0, p1)) in found.iter().zip(&parametric) {
            let (t0, t1) = true_boundaries(&truths, p0, p1, tol, rate);
            eprintln!(
                "{kind:?} {name}: framed {}..{} (tol {:.2}/{:.2}), truth {t0}..{t1}, parametric {p0}..{p1}",
                g.start, g.end, g.start_tolerance, g.end_tolerance
            );
            let err = g.start.abs_diff(t0).max(g.end.abs_diff(t1));
            worst_ms = worst_ms.max(err);
            assert!(
                err <= BOUNDARY_TOLERANCE_MS,
                "{kind:?} {name}: framed {g:?} vs truth {t0}..{t1}"
            );
            if members.len() == 1 {
                let i = members[0];
                let node = &s.nodes[i];
                let stream = &streams[i];
                // The magnetometer sample at or before the start, on the node's clock.
                let t_start = g.start as f64 * DT;
                let mag = stream
                    .samples
                    .iter()
                    .take_while(|x| node.clock.session_s(x.time_ms * 1000) <= t_start)
                    .filter_map(|x| x.magnetic_field_node_ut)
                    .last();
                let q0 = initial_orientation(
                    &signals[0],
                    g.start,
                    mag.map(HeadingInput::Magnetometer).as_ref(),
                    &CompassFrame::default(),
                    &framing,
                )
                .expect("initial orientation");
                let truth =
                    to_orientation(&node.motion.node_kinematics(&node.placement, t_start).rot);
                let e0 = angle_between(&q0, &truth).to_degrees();
                eprintln!("{kind:?} {name}: initial orientation {e0:.3}° from the truth");
                assert!(e0 < INITIAL_LIMIT_DEG, "{kind:?} {name}: initial {e0}°");
            }
        }
    }
    eprintln!("{kind:?}: worst boundary error {worst_ms} ms");
}

#[test]
fn full_sensor_model_multi_pitch_every_gesture_within_20_ms() {
    check_session(GestureKind::Pitch, 3, 11);
}

#[test]
fn full_sensor_model_multi_swing_every_gesture_within_20_ms() {
    check_session(GestureKind::Swing, 3, 12);
}
