//! A whole simulated session (the simulator's athlete and sensor model,
//! logged through this crate's host port) decodes with every sample
//! accounted for: each node's log holds exactly one high-range record per
//! node millisecond, a low-range record every third, a compass record per
//! period, each equal to what the sensor model reads at that node time, and
//! with SD stalls every record is on the card or counted lost.

use inkine_protocol::{LogAccount, Meta, MetaRecord, Record, RecordKind, TimedRecord, decode_all};
use inkine_sim::gesture::GestureKind;
use inkine_sim::log::LogConfig;
use inkine_sim::scenario::{Scenario, Session};
use inkine_sim::sensor::{NodeSensor, Sensor, SensorErrors};

fn session(log: LogConfig) -> Session {
    Scenario {
        gestures: vec![GestureKind::Pitch],
        lead_in_s: 0.3,
        rest_s: 0.3,
        errors: SensorErrors::all(),
        log,
        ..Scenario::default()
    }
    .build()
}

fn decode(image: &[u8]) -> (Vec<TimedRecord>, LogAccount) {
    let (recs, acc) = decode_all(image).expect("in-memory image");
    assert!(acc.issues.is_empty(), "{:?}", acc.issues);
    (recs, acc)
}

/// The node milliseconds `write_node_log` samples for the whole session.
fn window(s: &Session, node: &NodeSensor) -> (u64, u64) {
    let k0 = node.clock.node_us(0.0).max(0.0).ceil() as u64 / 1000 + 1;
    let k1 = (node.clock.node_us(s.duration_s) / 1000.0).floor() as u64;
    (k0, k1)
}

#[test]
fn every_node_logs_every_sample_as_the_sensor_model_reads_it() {
    let s = session(LogConfig::default());
    let logs = s.logs();
    assert_eq!(logs.len(), s.nodes.len());
    for (node, log) in s.nodes.iter().zip(&logs) {
        let (recs, acc) = decode(&log.image);
        let na = &acc.nodes[&node.node.id()];
        assert_eq!(na.records_lost_on_node, 0);
        assert_eq!(na.missing_sequences, 0);
        let (k0, k1) = window(&s, node);
        let mut highs = 0u64;
        let mut lows = 0u64;
        let mut compass = 0u64;
        let mut beacons = 0u64;
        for r in &recs {
            let t = r.time_ms;
            match r.record {
                Record::High(h) => {
                    assert_eq!(t, k0 + highs, "{:?}: high records in order", node.node);
                    let full = node.read_all(t * 1000);
                    assert_eq!(h.gyro, full.counts[Sensor::HighGyro as usize]);
                    assert_eq!(h.acc, full.counts[Sensor::HighAcc as usize]);
                    highs += 1;
                }
                Record::Low(l) => {
                    assert_eq!(t % 3, 2);
                    for axis in 0..3 {
                        let full = node.read_all((t - 2 + axis as u64) * 1000);
                        assert_eq!(l.gyro[axis], full.counts[Sensor::LowGyro as usize][axis]);
                        assert_eq!(l.acc[axis], full.counts[Sensor::LowAcc as usize][axis]);
                    }
                    lows += 1;
                }
                Record::Compass(c) => {
                    assert_eq!(t % 150, 5);
                    let want = node.read_compass((t - 5) * 1000);
                    assert_eq!(
                        (c.heading_decideg, c.pitch_decideg, c.roll_decideg),
                        (want.heading_decideg, want.pitch_decideg, want.roll_decideg)
                    );
                    compass += 1;
                }
                Record::Meta(MetaRecord {
                    meta: Meta::Magnetometer { raw },
                    ..
                }) => {
                    assert_eq!(t % 150, 11);
                    assert_eq!(raw, node.read_compass((t - 5) * 1000).mag_raw);
                }
                Record::Meta(MetaRecord {
                    meta: Meta::BeaconSync { .. },
                    ..
                }) => beacons += 1,
                Record::Meta(_) => {}
            }
        }
        // Every node millisecond of the session, every complete low set,
        // every compass transaction inside the window.
        assert_eq!(highs, k1 - k0 + 1, "{:?}", node.node);
        let want_lows = (k0 + 2..=k1).filter(|t| t % 3 == 2).count() as u64;
        assert_eq!(lows, want_lows);
        let want_compass = (k0 + 5..=k1).filter(|t| t % 150 == 5).count() as u64;
        assert_eq!(compass, want_compass);
        // A beacon every 100 ms, each logged.
        assert!(
            (beacons as f64 - s.duration_s * 10.0).abs() <= 2.0,
            "{beacons}"
        );
        assert_eq!(log.stats.lost_stall + log.stats.lost_card_full, 0);
    }
}

#[test]
fn with_a_stalling_card_every_record_is_written_or_counted() {
    let s = session(LogConfig {
        sd_stall_probability: 0.1,
        ..LogConfig::default()
    });
    let node = &s.nodes[0];
    let log = s.log(node, 0.0, s.duration_s);
    let (recs, acc) = decode(&log.image);
    let na = &acc.nodes[&node.node.id()];
    assert!(log.stats.lost_stall > 0, "stalls should have cost records");
    assert_eq!(na.records_lost_on_node, log.stats.lost_stall);
    assert_eq!(na.missing_sequences, 0);
    // Samples: on the card or lost, nothing else.
    let (k0, k1) = window(&s, node);
    let highs_on_card = recs
        .iter()
        .filter(|r| r.record.kind() == RecordKind::High)
        .count() as u64;
    assert_eq!(highs_on_card, log.stats.written[RecordKind::High as usize]);
    assert!(highs_on_card < k1 - k0 + 1);
    // Written plus lost high-range records: one per node millisecond.
    assert_eq!(log.stats.generated[RecordKind::High as usize], k1 - k0 + 1);
    // What survived is exactly what the sensor model read.
    for r in &recs {
        if let Record::High(h) = r.record {
            let full = node.read_all(r.time_ms * 1000);
            assert_eq!(h.acc, full.counts[Sensor::HighAcc as usize]);
        }
    }
}
