//! The host port end to end: whole sessions decode with every sample
//! accounted for, in order, at the right times; SD stalls, a full card and
//! sensor faults are counted and logged.

mod common;

use common::*;
use inkine_firmware::NodeConfig;
use inkine_firmware::host::{Faults, HostNode, RING, SimCard, record_session};
use inkine_protocol::{
    Command, CompassRecord, ConfigKey, Frame, LossReason, Meta, MetaRecord, Record, RecordKind,
    decode_all,
};

const START: u64 = 1000;

/// Checks a session sampled in counter values `first..=last`: every
/// sample present, in order, at its time, with the value fed.
fn check_full_session(recs: &[inkine_protocol::TimedRecord], first: u64, last: u64) {
    let highs = of_kind(recs, |r| matches!(r, Record::High(_)));
    assert_eq!(highs.len() as u64, last - first + 1);
    for (i, (t, r)) in highs.iter().enumerate() {
        let want_t = first + i as u64;
        assert_eq!(*t, want_t);
        assert_eq!(*r, Record::High(expected_high(want_t)));
    }
    // Low sets follow the counter: x at ≡ 0, z (the record) at ≡ 2 mod 3.
    let lows = of_kind(recs, |r| matches!(r, Record::Low(_)));
    let want_lows: Vec<u64> = (first + 2..=last).filter(|t| t % 3 == 2).collect();
    assert_eq!(lows.iter().map(|l| l.0).collect::<Vec<_>>(), want_lows);
    for (t, r) in &lows {
        assert_eq!(*r, Record::Low(expected_low(*t)));
    }
    // Requests at multiples of 150, records stamped at RxData (+5) with
    // the answer to the request.
    let compass = of_kind(recs, |r| matches!(r, Record::Compass(_)));
    let want_compass: Vec<u64> = (first + 5..=last).filter(|t| t % 150 == 5).collect();
    assert_eq!(
        compass.iter().map(|c| c.0).collect::<Vec<_>>(),
        want_compass
    );
    for (t, r) in &compass {
        let h = heading(t - 5);
        assert_eq!(
            *r,
            Record::Compass(CompassRecord {
                heading_decideg: h.heading_decideg,
                pitch_decideg: h.pitch_decideg,
                roll_decideg: h.roll_decideg,
                timestamp_ms: *t as u16,
            })
        );
    }
}

/// Every sample a session sampling `first..=last` should log.
fn sample_count(first: u64, last: u64) -> u64 {
    let highs = last - first + 1;
    let lows = (first + 2..=last).filter(|t| t % 3 == 2).count() as u64;
    let compass = (first + 5..=last).filter(|t| t % 150 == 5).count() as u64;
    highs + lows + compass
}

#[test]
fn a_whole_session_decodes_with_every_sample_accounted_for() {
    // 70 s: the 16-bit timestamps wrap once.
    let slots = 70_000;
    let image = record_session(CodedFeed, NodeConfig::new(3), START, slots, &[]);
    let (recs, acc) = decode_all(&image[..]).unwrap();
    assert!(acc.issues.is_empty(), "{:?}", acc.issues);
    let node = &acc.nodes[&3];
    assert_eq!(node.missing_sequences, 0);
    assert_eq!(node.records_lost_on_node, 0);
    assert_eq!(node.first_sequence, Some(0));
    check_full_session(&recs, START + 1, START + slots);
    // The recording describes itself: configuration first, stop last.
    let metas = of_kind(&recs, |r| matches!(r, Record::Meta(_)));
    let keys: Vec<_> = metas
        .iter()
        .filter_map(|(_, r)| match r {
            Record::Meta(MetaRecord {
                meta: Meta::Config { key, value },
                ..
            }) => Some((*key, *value)),
            _ => None,
        })
        .collect();
    assert_eq!(keys[0], (ConfigKey::FIRMWARE_VERSION, 1 << 16));
    assert!(keys.contains(&(ConfigKey::COMPASS_PERIOD_MS, 150)));
    assert_eq!(keys[keys.len() - 2], (ConfigKey::SAMPLING, 1));
    assert_eq!(keys[keys.len() - 1], (ConfigKey::SAMPLING, 0));
    assert_eq!(metas.last().map(|m| m.0), Some(START + slots));
    // Blocks are full except the last: a node writes ~27 blocks/s.
    assert_eq!(node.blocks, image.len() as u64 / 512);
    assert!(node.blocks < slots / 36, "{} blocks", node.blocks);
}

#[test]
fn the_image_is_deterministic() {
    let a = record_session(CodedFeed, NodeConfig::new(1), 0, 2000, &[]);
    let b = record_session(CodedFeed, NodeConfig::new(1), 0, 2000, &[]);
    assert_eq!(a, b);
}

#[test]
fn magnetometer_mode_logs_the_raw_field_at_the_compass_rate() {
    let mut cfg = NodeConfig::new(2);
    cfg.schedule.magnetometer = true;
    let image = record_session(CodedFeed, cfg, START, 1500, &[]);
    let (recs, _) = decode_all(&image[..]).unwrap();
    let mags: Vec<_> = of_kind(&recs, |r| {
        matches!(
            r,
            Record::Meta(MetaRecord {
                meta: Meta::Magnetometer { .. },
                ..
            })
        )
    });
    // 0x45 at offset 6 of each period, read (and stamped) at 11.
    let want: Vec<u64> = (START + 1..=START + 1500)
        .filter(|t| t % 150 == 11)
        .collect();
    assert_eq!(mags.iter().map(|m| m.0).collect::<Vec<_>>(), want);
    assert_eq!(mags.len(), 10);
    for (t, r) in &mags {
        assert_eq!(
            *r,
            Record::Meta(MetaRecord {
                timestamp_ms: *t as u16,
                meta: Meta::Magnetometer { raw: field(t - 5) }
            })
        );
    }
    check_full_session(&recs, START + 1, START + 1500);
}

fn stalled_session(
    stall_ms: u64,
) -> (
    Vec<inkine_protocol::TimedRecord>,
    inkine_protocol::LogAccount,
    u32,
) {
    let mut node = HostNode::new(CodedFeed, NodeConfig::new(5), SimCard::new(10_000));
    node.card_mut().stalls_ms.push((500, 500 + stall_ms));
    // Handled in the background of ms 1 (the first after power-up): slot 0
    // is tick 2, and the stop in ms 3000 ends after 2999 slots.
    node.command(0, Command::StartSampling);
    node.command(3000, Command::StopSampling);
    node.run_until(3001);
    node.drain(10_000);
    let lost = node.shared().records_lost();
    let (recs, acc) = decode_all(&node.image()[..]).unwrap();
    (recs, acc, lost)
}

#[test]
fn a_stall_shorter_than_the_ring_loses_nothing() {
    // RING slots plus the block being written: (RING + 1) blocks of about
    // 36 ms each ride out a stall of 150 ms.
    assert_eq!(RING, 4);
    let (recs, acc, lost) = stalled_session(150);
    assert_eq!(lost, 0);
    assert_eq!(acc.nodes[&5].records_lost_on_node, 0);
    check_full_session(&recs, 2, 3000);
}

#[test]
fn a_long_stall_is_counted_and_logged_and_everything_else_survives() {
    let (recs, acc, lost) = stalled_session(600);
    assert!(lost > 100, "lost {lost}");
    let node = &acc.nodes[&5];
    assert_eq!(node.records_lost_on_node, u64::from(lost));
    assert_eq!(node.missing_sequences, 0);
    let losses: Vec<_> = of_kind(&recs, |r| {
        matches!(
            r,
            Record::Meta(MetaRecord {
                meta: Meta::Loss {
                    reason: LossReason::SdStall,
                    ..
                },
                ..
            })
        )
    });
    assert_eq!(losses.len(), 1);
    // Every sample is either decoded or counted as lost.
    let samples = recs
        .iter()
        .filter(|r| r.record.kind() != RecordKind::Meta)
        .count() as u64;
    assert_eq!(samples + u64::from(lost), sample_count(2, 3000));
    // What survived is exactly what was fed, and the gap is contiguous.
    let highs = of_kind(&recs, |r| matches!(r, Record::High(_)));
    let mut gaps = 0;
    for w in highs.windows(2) {
        if w[1].0 != w[0].0 + 1 {
            gaps += 1;
        }
    }
    assert_eq!(gaps, 1);
    for (t, r) in &highs {
        assert_eq!(*r, Record::High(expected_high(*t)));
    }
}

#[test]
fn a_full_card_stops_at_its_end_and_counts_the_rest() {
    let mut node = HostNode::new(CodedFeed, NodeConfig::new(1), SimCard::new(20));
    node.command(0, Command::StartSampling);
    node.command(2000, Command::StopSampling);
    node.run_until(2001);
    node.drain(10_000);
    assert_eq!(node.image().len(), 20 * 512);
    let sh = node.shared();
    assert_eq!(sh.stats.blocks_written, 20);
    let lost = sh.records_lost();
    assert_eq!(lost, sh.stats.card_full_lost);
    drop(sh);
    let (recs, _) = decode_all(&node.image()[..]).unwrap();
    // Every record is on the card or counted: the samples of 2..=2000 plus
    // seven configuration records at the start and one at the stop.
    assert_eq!(
        recs.len() as u64 + u64::from(lost),
        sample_count(2, 2000) + 8
    );
    let highs = of_kind(&recs, |r| matches!(r, Record::High(_)));
    for (i, (t, r)) in highs.iter().enumerate() {
        assert_eq!(*t, 2 + i as u64);
        assert_eq!(*r, Record::High(expected_high(*t)));
    }
}

#[test]
fn compass_and_adc_faults_are_logged_as_loss_records() {
    let faults = Faults {
        // The request at 300 and its retry at 302 fall in the window.
        compass_nack_ms: vec![(300, 305)],
        adc_fault_ms: vec![(400, 402)],
    };
    let mut node = HostNode::with_faults(CodedFeed, NodeConfig::new(1), SimCard::new(100), faults);
    // Handled in ms 9: sampling from tick 10.
    node.command(9, Command::StartSampling);
    node.command(1000, Command::StopSampling);
    node.run_until(1001);
    node.drain(1000);
    let (recs, _) = decode_all(&node.image()[..]).unwrap();
    let losses: Vec<_> = recs
        .iter()
        .filter_map(|r| match r.record {
            Record::Meta(MetaRecord {
                meta: Meta::Loss { reason, count },
                ..
            }) => Some((r.time_ms, reason, count)),
            _ => None,
        })
        .collect();
    // Conversions fail in ms 400 and 401: two high records, and the low set
    // 399..=401 (its y and z pairs), reported at its z slot. The heading
    // requested at 300 is due at 305: lost.
    assert_eq!(
        losses,
        vec![
            (305, LossReason::CompassTimeout, 1),
            (400, LossReason::AdcFault, 1),
            (401, LossReason::AdcFault, 1),
            (401, LossReason::AdcFault, 1),
        ]
    );
    let compass_times: Vec<u64> = of_kind(&recs, |r| matches!(r, Record::Compass(_)))
        .iter()
        .map(|c| c.0)
        .collect();
    assert_eq!(compass_times, [155, 455, 605, 755, 905]);
    assert_eq!(node.shared().stats.fault_lost, 4);
}

#[test]
fn a_restarted_node_appends_after_its_last_block() {
    let first = record_session(CodedFeed, NodeConfig::new(1), 0, 1000, &[]);
    let blocks = first.len() / 512;
    let card = SimCard::new(1000).with_image(&first);
    let mut node = HostNode::new(CodedFeed, NodeConfig::new(1), card);
    node.command(5, Command::StartSampling);
    node.command(1005, Command::StopSampling);
    node.run_until(1006);
    node.drain(1000);
    let image = node.image();
    assert_eq!(&image[..first.len()], &first[..]);
    let (_, acc) = decode_all(&image[..]).unwrap();
    assert_eq!(acc.nodes[&1].missing_sequences, 0);
    assert!(acc.nodes[&1].blocks as usize > blocks);
    // Node time restarts at power-up: the second session's blocks are
    // older in node time, which the decoder notes but keeps.
    let _ = Frame::Beacon {
        base_time_ms: 0,
        seq: 0,
    };
}
