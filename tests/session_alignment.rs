//! End to end through the whole front of the pipeline: the simulator's
//! five-node pitch, logged by the firmware's host port onto SD images, decoded
//! by the protocol crate and put on the base station's clock by the beacons.
//! Judged against the simulator's true node clocks: every node must line up
//! within a millisecond, and every sample must be accounted for.

use inkine::decode_cards;
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use inkine_sim::sensor::SensorErrors;

#[test]
fn five_drifting_nodes_line_up_within_a_millisecond() {
    let session = Scenario {
        gestures: vec![GestureKind::Pitch],
        errors: SensorErrors::all(),
        seed: 11,
        lead_in_s: 1.0,
        rest_s: 1.0,
        ..Scenario::default()
    }
    .build();
    let logs = session.logs();
    assert_eq!(logs.len(), 5);
    let decoded = decode_cards(logs.iter().map(|l| &l.image[..])).expect("in-memory cards");

    for (log, account) in logs.iter().zip(&decoded.accounts) {
        assert!(
            account.issues.is_empty(),
            "node {}: {:?}",
            log.node_id,
            account.issues
        );
        let node = &account.nodes[&log.node_id];
        assert_eq!(node.missing_sequences, 0);
    }

    let mut offsets_s = Vec::new();
    for log in &logs {
        let sensor = session
            .nodes
            .iter()
            .find(|n| n.node.id() == log.node_id)
            .expect("node of the log");
        let clock = decoded.alignment.node(log.node_id).expect("beacons logged");
        offsets_s.push(sensor.clock.power_on_s);
        let times: Vec<u64> = decoded
            .records
            .iter()
            .filter(|r| r.node == log.node_id)
            .map(|r| r.time_ms)
            .step_by(97)
            .collect();
        assert!(times.len() > 20);
        let worst = times
            .iter()
            .map(|&t| {
                // counter reading t means the millisecond [t, t + 1) of node time
                let truth_ms = sensor.clock.session_s(t * 1000 + 500) * 1000.0;
                (clock.to_base_ms(t) - truth_ms).abs()
            })
            .fold(0.0, f64::max);
        assert!(
            worst < 1.0,
            "node {}: worst alignment error {worst:.3} ms",
            log.node_id
        );
    }
    // the nodes' counters started seconds apart: unaligned, they would not line up
    let spread = offsets_s.iter().cloned().fold(f64::MIN, f64::max)
        - offsets_s.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 1.0, "power-on spread {spread} s");
}
