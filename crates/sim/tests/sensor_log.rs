//! Sensor model and SD logs: saturation, quantisation, the low-range
//! multiplex order, compass timing, and a generated log that decodes with
//! the protocol crate with every sample accounted for.

use inkine_protocol::{EventKind, Meta, Record, RecordKind, decode_all};
use inkine_sim::gesture::GestureKind;
use inkine_sim::log::LogConfig;
use inkine_sim::scenario::{Scenario, Session};
use inkine_sim::sensor::{AdcChannel, NodeId, Sensor, SensorErrors, quantise};

fn one_pitch(errors: SensorErrors, log: LogConfig) -> Session {
    Scenario {
        gestures: vec![GestureKind::Pitch],
        lead_in_s: 0.3,
        rest_s: 0.3,
        errors,
        log,
        ..Scenario::default()
    }
    .build()
}

#[test]
fn log_decodes_and_every_sample_is_accounted_for() {
    let log = LogConfig {
        sd_stall_probability: 0.05,
        ..LogConfig::default()
    };
    let s = one_pitch(SensorErrors::all(), log);
    let node = s.node(NodeId::Forearm).expect("forearm node");
    let nl = s.log(node, 0.0, s.duration_s);
    let (records, account) = decode_all(&nl.image[..]).expect("decode");
    assert!(account.issues.is_empty(), "{:?}", account.issues);
    let na = &account.nodes[&node.node.id()];
    for kind in RecordKind::ALL {
        assert_eq!(
            na.records(kind),
            nl.stats.written[kind as usize],
            "{kind:?}"
        );
    }
    assert!(
        nl.stats.lost_stall > 0,
        "the stalls should have cost records"
    );
    assert_eq!(na.records_lost_on_node, nl.stats.lost_stall);
    let generated: u64 = nl.stats.generated.iter().sum();
    let written: u64 = nl.stats.written.iter().sum();
    let loss_records = records
        .iter()
        .filter(|r| matches!(r.record, Record::Meta(m) if matches!(m.meta, Meta::Loss { .. })))
        .count() as u64;
    assert_eq!(
        generated + loss_records,
        written + nl.stats.lost_stall + nl.stats.lost_card_full
    );
    // One high record per node millisecond, a low record every third, a
    // compass record every 150 ms, a beacon every 100 ms, one gesture mark.
    let ticks = nl.stats.generated[RecordKind::High as usize];
    let span_ms = node.clock.node_us(s.duration_s) / 1000.0 - node.clock.node_us(0.0) / 1000.0;
    assert!(
        (ticks as f64 - span_ms).abs() <= 2.0,
        "{ticks} vs {span_ms}"
    );
    let low = nl.stats.generated[RecordKind::Low as usize];
    assert!((low as f64 - ticks as f64 / 3.0).abs() <= 1.0);
    let compass = nl.stats.generated[RecordKind::Compass as usize];
    assert!((compass as f64 - ticks as f64 / 150.0).abs() <= 1.0);
    let events: Vec<_> = records
        .iter()
        .filter_map(|r| match r.record {
            Record::Meta(m) => match m.meta {
                Meta::Event {
                    event: EventKind::NewGesture,
                    value,
                } => Some((r.time_ms, value)),
                _ => None,
            },
            _ => None,
        })
        .collect();
    assert_eq!(events.len(), 1);
    let beacons = records
        .iter()
        .filter(
            |r| matches!(r.record, Record::Meta(m) if matches!(m.meta, Meta::BeaconSync { .. })),
        )
        .count() as f64;
    assert!((beacons - s.duration_s * 10.0).abs() <= 2.0);
}

#[test]
fn low_range_records_multiplex_one_axis_pair_per_slot_and_compass_follows_fig_2_5() {
    let s = one_pitch(SensorErrors::none(), LogConfig::default());
    let node = s.node(NodeId::Hand).expect("hand node");
    let nl = s.log(node, 0.0, 1.0);
    let (records, _) = decode_all(&nl.image[..]).expect("decode");
    let mut lows = 0;
    let mut compasses = 0;
    for r in &records {
        match r.record {
            Record::Low(l) => {
                let k = r.time_ms;
                assert_eq!(k % 3, 2, "low record logged at the z slot");
                for axis in 0..3 {
                    let slot = (k - 2 + axis as u64) * 1000;
                    let full = node.read_all(slot);
                    assert_eq!(l.acc[axis], full.counts[Sensor::LowAcc as usize][axis]);
                    assert_eq!(l.gyro[axis], full.counts[Sensor::LowGyro as usize][axis]);
                }
                lows += 1;
            }
            Record::Compass(c) => {
                assert_eq!(r.time_ms % 150, 5, "data 5 ms after the request");
                let expect = node.read_compass((r.time_ms - 5) * 1000);
                assert_eq!(c.heading_decideg, expect.heading_decideg);
                assert_eq!(c.pitch_decideg, expect.pitch_decideg);
                compasses += 1;
            }
            Record::High(h) => {
                let full = node.read_all(r.time_ms * 1000);
                assert_eq!(h.acc, full.counts[Sensor::HighAcc as usize]);
                assert_eq!(h.gyro, full.counts[Sensor::HighGyro as usize]);
            }
            Record::Meta(_) => {}
        }
    }
    assert!(lows >= 300 && compasses >= 6, "{lows} {compasses}");
}

#[test]
fn counts_are_the_rounded_transfer_and_saturate() {
    let errors = SensorErrors {
        saturation: true,
        ..SensorErrors::none()
    };
    let s = one_pitch(errors, LogConfig::default());
    let node = s.node(NodeId::Hand).expect("hand node");
    let release = s.truth[0].instants().release_s.unwrap_or(0.0);
    let mut saturated_low = 0;
    let mut max_high_acc_g: f64 = 0.0;
    for k in -300..100 {
        let t_us = node.clock.node_us(release + k as f64 * 1e-3).round() as u64;
        let kin = node.kinematics(t_us);
        for sensor in Sensor::ALL {
            for axis in 0..3 {
                let ch = AdcChannel { sensor, axis };
                let cal = node.calibration.channel(sensor, axis);
                let is_acc = matches!(sensor, Sensor::HighAcc | Sensor::LowAcc);
                let v = if is_acc {
                    kin.specific_force_node_m_s2[axis]
                } else {
                    kin.omega_node_rad_s[axis]
                };
                let r = sensor.range_si() * 1.05;
                let expected =
                    quantise(cal.offset_counts + cal.slope_counts_per_si * v.clamp(-r, r));
                assert_eq!(node.read_adc(ch, t_us), expected);
                if sensor == Sensor::LowAcc && v.abs() > r {
                    saturated_low += 1;
                    let rail =
                        quantise(cal.offset_counts + cal.slope_counts_per_si * r * v.signum());
                    assert_eq!(node.read_adc(ch, t_us), rail);
                }
                if sensor == Sensor::HighAcc {
                    max_high_acc_g = max_high_acc_g.max(v.abs() / 9.81);
                }
            }
        }
    }
    assert!(
        saturated_low > 50,
        "the ±6 g sensor must saturate during a pitch"
    );
    assert!(max_high_acc_g > 30.0, "hand peak {max_high_acc_g:.0} g");
    // At rest, without errors, the counts are 512 + slope × value exactly
    // rounded: gravity on the low-range accelerometer is 64 counts/g.
    let t0 = node.clock.node_us(0.05).round() as u64;
    let kin = node.kinematics(t0);
    for axis in 0..3 {
        let c = node.read_adc(
            AdcChannel {
                sensor: Sensor::LowAcc,
                axis,
            },
            t0,
        );
        let sign = if axis == 1 { -1.0 } else { 1.0 };
        let expect =
            (512.0 + sign * 64.0 * kin.specific_force_node_m_s2[axis] / 9.806_65).round() as u16;
        assert_eq!(c, expect);
    }
}

#[test]
fn noise_is_seeded_and_switchable() {
    let a = one_pitch(SensorErrors::all(), LogConfig::default());
    let b = one_pitch(SensorErrors::all(), LogConfig::default());
    let (na, nb) = (
        a.node(NodeId::Sternum).expect("node"),
        b.node(NodeId::Sternum).expect("node"),
    );
    let ch = AdcChannel {
        sensor: Sensor::LowAcc,
        axis: 0,
    };
    let xs: Vec<u16> = (0..200)
        .map(|k| na.read_adc(ch, 10_000_000 + k * 1000))
        .collect();
    let ys: Vec<u16> = (0..200)
        .map(|k| nb.read_adc(ch, 10_000_000 + k * 1000))
        .collect();
    assert_eq!(xs, ys, "same seed, same counts");
    let distinct = xs.iter().collect::<std::collections::BTreeSet<_>>().len();
    assert!(distinct > 1, "noise should move the counts at rest");
    let quiet = one_pitch(SensorErrors::none(), LogConfig::default());
    let nq = quiet.node(NodeId::Sternum).expect("node");
    let zs: Vec<u16> = (0..50)
        .map(|k| nq.read_adc(ch, 100_000 + k * 1000))
        .collect();
    assert!(
        zs.windows(2).all(|w| w[0] == w[1]),
        "no noise at rest: {zs:?}"
    );
}

#[test]
fn beacons_let_the_protocol_aligner_recover_each_node_clock() {
    let s = Scenario {
        gestures: vec![GestureKind::Pitch; 2],
        ..Scenario::default()
    }
    .build();
    let mut aligner = inkine_protocol::Aligner::default();
    let logs = s.logs();
    for log in &logs {
        let (records, _) = decode_all(&log.image[..]).expect("decode");
        for r in &records {
            aligner.observe(r);
        }
    }
    let alignment = aligner.finish();
    let mut drifts = Vec::new();
    for node in &s.nodes {
        drifts.push(node.clock.drift);
        for t in [1.0, s.duration_s / 2.0, s.duration_s - 1.0] {
            let node_ms = (node.clock.node_us(t) / 1000.0).round() as u64;
            let base = alignment
                .to_base_ms(node.node.id(), node_ms)
                .expect("aligned");
            let truth_ms = node.clock.session_s(node_ms * 1000) * 1000.0;
            // Beacons are logged at the next whole node ms after arrival:
            // the fit carries that up-to-1-ms quantisation bias.
            assert!(
                (base - truth_ms).abs() < 1.5,
                "{:?} at {t}: {base} vs {truth_ms}",
                node.node
            );
        }
    }
    // The clocks differ: offsets of seconds, drifts of tens of ppm.
    assert!(drifts.iter().any(|d| d.abs() > 5e-6));
}
