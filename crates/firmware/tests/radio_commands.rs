//! Radio handling through the host port: every command and its ack, lost
//! beacons, duplicate commands, and block requests while sampling.

mod common;

use common::*;
use inkine_firmware::NodeConfig;
use inkine_firmware::host::{HostNode, SimCard};
use inkine_protocol::radio::CHUNKS_PER_BLOCK;
use inkine_protocol::{
    AckStatus, Command, ConfigKey, EventKind, Frame, Meta, MetaRecord, Record, decode_all,
};

fn node() -> HostNode<CodedFeed> {
    HostNode::new(CodedFeed, NodeConfig::new(7), SimCard::new(1000))
}

fn ack_of(node: &HostNode<CodedFeed>, seq: u8) -> Vec<AckStatus> {
    node.sent()
        .iter()
        .filter_map(|(_, f)| match f {
            Frame::Ack {
                node: 7,
                cmd_seq,
                status,
            } if *cmd_seq == seq => Some(*status),
            _ => None,
        })
        .collect()
}

fn metas(image: &[u8]) -> Vec<(u64, Meta)> {
    let (recs, _) = decode_all(image).unwrap();
    recs.iter()
        .filter_map(|r| match r.record {
            Record::Meta(MetaRecord { meta, .. }) => Some((r.time_ms, meta)),
            _ => None,
        })
        .collect()
}

#[test]
fn start_stop_event_and_status() {
    let mut n = node();
    let start = n.command(10, Command::StartSampling);
    let ev = n.command(
        500,
        Command::MarkEvent {
            event: EventKind::NewPlayer,
            value: 42,
        },
    );
    let ev2 = n.command(
        600,
        Command::MarkEvent {
            event: EventKind::NewGesture,
            value: 3,
        },
    );
    let stop = n.command(1000, Command::StopSampling);
    let late_event = n.command(
        1100,
        Command::MarkEvent {
            event: EventKind::NewActivity,
            value: 1,
        },
    );
    n.run_until(1200);
    n.drain(1000);
    assert_eq!(ack_of(&n, start), [AckStatus::Ok]);
    assert_eq!(ack_of(&n, ev), [AckStatus::Ok]);
    assert_eq!(ack_of(&n, ev2), [AckStatus::Ok]);
    assert_eq!(ack_of(&n, stop), [AckStatus::Ok]);
    // Events outside a recording have nothing to mark.
    assert_eq!(ack_of(&n, late_event), [AckStatus::Rejected]);
    let events: Vec<_> = metas(&n.image())
        .into_iter()
        .filter(|(_, m)| matches!(m, Meta::Event { .. }))
        .collect();
    assert_eq!(
        events,
        [
            (
                500,
                Meta::Event {
                    event: EventKind::NewPlayer,
                    value: 42
                }
            ),
            (
                600,
                Meta::Event {
                    event: EventKind::NewGesture,
                    value: 3
                }
            ),
        ]
    );
    // Every ack is followed by a status frame.
    let statuses: Vec<_> = n
        .sent()
        .into_iter()
        .filter_map(|(t, f)| match f {
            Frame::Status(s) => Some((t, s)),
            _ => None,
        })
        .collect();
    assert_eq!(statuses.len(), 5);
    assert!(statuses[0].1.sampling);
    assert!(!statuses[3].1.sampling);
    assert_eq!(statuses[3].1.node_time_ms, 1000);
    assert_eq!(
        statuses[4].1.blocks_written,
        n.shared().stats.blocks_written
    );
}

#[test]
fn reconfigure_applies_when_stopped_and_is_logged_at_start() {
    let mut n = node();
    let a = n.command(
        1,
        Command::Reconfigure {
            key: ConfigKey::COMPASS_PERIOD_MS.0,
            value: 100,
        },
    );
    let b = n.command(
        2,
        Command::Reconfigure {
            key: ConfigKey::MAGNETOMETER.0,
            value: 1,
        },
    );
    let c = n.command(
        3,
        Command::Reconfigure {
            key: ConfigKey::COMPASS_PERIOD_MS.0,
            value: 5,
        },
    );
    let d = n.command(4, Command::Reconfigure { key: 999, value: 1 });
    let e = n.command(
        5,
        Command::Reconfigure {
            key: ConfigKey::NODE_ID.0,
            value: 9,
        },
    );
    n.run_until(8);
    // The node is now 9: commands to 7 are not for it.
    n.inject(
        9,
        Frame::Command {
            target: 9,
            cmd_seq: 100,
            command: Command::StartSampling,
        },
    );
    n.inject(
        300,
        Frame::Command {
            target: 9,
            cmd_seq: 101,
            command: Command::Reconfigure {
                key: ConfigKey::COMPASS_PERIOD_MS.0,
                value: 150,
            },
        },
    );
    n.inject(
        310,
        Frame::Command {
            target: 9,
            cmd_seq: 102,
            command: Command::Reconfigure {
                key: ConfigKey::BEACON_LOG_DIVIDER.0,
                value: 4,
            },
        },
    );
    n.inject(
        320,
        Frame::Command {
            target: 7,
            cmd_seq: 103,
            command: Command::StopSampling,
        },
    );
    n.inject(
        400,
        Frame::Command {
            target: 9,
            cmd_seq: 104,
            command: Command::StopSampling,
        },
    );
    n.run_until(401);
    n.drain(1000);
    let acks: Vec<_> = n
        .sent()
        .into_iter()
        .filter_map(|(_, f)| match f {
            Frame::Ack {
                cmd_seq, status, ..
            } => Some((cmd_seq, status)),
            _ => None,
        })
        .collect();
    use AckStatus::*;
    assert_eq!(
        acks,
        [
            (a, Ok),
            (b, Ok),
            (c, Rejected),
            (d, Rejected),
            (e, Ok),
            (100, Ok),
            (101, Rejected),
            (102, Ok),
            (104, Ok)
        ]
    );
    let (recs, acc) = decode_all(&n.image()[..]).unwrap();
    assert!(acc.nodes.contains_key(&9));
    let cfg: Vec<_> = recs
        .iter()
        .filter_map(|r| match r.record {
            Record::Meta(MetaRecord {
                meta: Meta::Config { key, value },
                ..
            }) => Some((r.time_ms, key, value)),
            _ => None,
        })
        .collect();
    assert!(cfg.contains(&(9, ConfigKey::COMPASS_PERIOD_MS, 100)));
    assert!(cfg.contains(&(9, ConfigKey::MAGNETOMETER, 1)));
    assert!(cfg.contains(&(9, ConfigKey::NODE_ID, 9)));
    assert!(cfg.contains(&(310, ConfigKey::BEACON_LOG_DIVIDER, 4)));
    // The 100 ms compass period took effect: requests at 100, 200, 300,
    // records at RxData, 5 ms later (sampling ran 10..=400).
    let compass: Vec<u64> = recs
        .iter()
        .filter(|r| matches!(r.record, Record::Compass(_)))
        .map(|r| r.time_ms)
        .collect();
    assert_eq!(compass, [105, 205, 305]);
}

#[test]
fn a_repeated_command_is_acked_again_but_runs_once() {
    let mut n = node();
    n.command(1, Command::StartSampling);
    let ev = Frame::Command {
        target: 7,
        cmd_seq: 50,
        command: Command::MarkEvent {
            event: EventKind::NewGesture,
            value: 1,
        },
    };
    n.inject(100, ev);
    n.inject(105, ev); // the ack was lost, the base retries
    n.command(200, Command::StopSampling);
    n.run_until(201);
    n.drain(1000);
    assert_eq!(ack_of(&n, 50), [AckStatus::Ok, AckStatus::Ok]);
    let events = metas(&n.image())
        .into_iter()
        .filter(|(_, m)| matches!(m, Meta::Event { .. }))
        .count();
    assert_eq!(events, 1);
}

#[test]
fn beacons_are_logged_every_nth_received_and_lost_ones_are_skipped() {
    let mut n = node();
    n.command(0, Command::StartSampling);
    // 4 s of 200 Hz beacons from ms 2; every third one is lost.
    n.beacons(2, 4002, 1_000_000, |k| k % 3 == 1);
    n.command(4005, Command::StopSampling);
    n.run_until(4006);
    n.drain(1000);
    let received: Vec<u64> = (0..800u64).filter(|k| k % 3 != 1).collect();
    let expected: Vec<(u64, Meta)> = received
        .iter()
        .step_by(10)
        .map(|&k| {
            (
                2 + 5 * k,
                Meta::BeaconSync {
                    base_time_ms: 1_000_000 + 5 * k as u32,
                    beacon_seq: k as u16,
                },
            )
        })
        .collect();
    let got: Vec<_> = metas(&n.image())
        .into_iter()
        .filter(|(_, m)| matches!(m, Meta::BeaconSync { .. }))
        .collect();
    assert_eq!(got, expected);
    let st = n.shared().stats;
    assert_eq!(st.beacons_received as usize, received.len());
    assert_eq!(st.beacons_logged as usize, expected.len());
}

#[test]
fn beacons_while_stopped_are_not_logged_and_bad_frames_are_counted() {
    let mut n = node();
    n.beacons(0, 100, 0, |_| false);
    n.inject_bytes(50, &[0x01, 0, 0, 0, 0, 0, 0, 0, 0]); // bad CRC
    n.inject_bytes(60, &[0x77, 1, 2]); // unknown kind
    n.run_until(200);
    assert_eq!(n.shared().stats.beacons_received, 0);
    assert_eq!(n.shared().stats.bad_frames, 2);
    assert!(n.image().is_empty());
}

#[test]
fn block_requests_during_sampling_return_the_card_sector_and_lose_nothing() {
    let mut n = node();
    n.command(0, Command::StartSampling);
    let missing = n.command(50, Command::RequestBlock { sequence: 500 });
    let r1 = n.command(400, Command::RequestBlock { sequence: 2 });
    let busy = n.command(401, Command::RequestBlock { sequence: 3 });
    let r2 = n.command(800, Command::RequestBlock { sequence: 5 });
    n.command(2000, Command::StopSampling);
    n.run_until(2001);
    n.drain(1000);
    assert_eq!(ack_of(&n, missing), [AckStatus::NotFound]);
    assert_eq!(ack_of(&n, r1), [AckStatus::Ok]);
    assert_eq!(ack_of(&n, busy), [AckStatus::Busy]);
    assert_eq!(ack_of(&n, r2), [AckStatus::Ok]);
    let image = n.image();
    for seq in [2u32, 5] {
        let mut block = vec![0u8; 512];
        let mut got = vec![false; CHUNKS_PER_BLOCK as usize];
        for (_, f) in n.sent() {
            if let Frame::BlockChunk {
                node: 7,
                sequence,
                chunk,
                data,
            } = f
                && sequence == seq
            {
                let c = chunk as usize;
                block[c * 16..c * 16 + 16].copy_from_slice(&data);
                got[c] = true;
            }
        }
        assert!(got.iter().all(|&g| g), "block {seq} incomplete");
        let s = seq as usize * 512;
        assert_eq!(block, image[s..s + 512]);
    }
    // Sampling was not disturbed.
    let (recs, acc) = decode_all(&image[..]).unwrap();
    assert_eq!(acc.nodes[&7].records_lost_on_node, 0);
    let highs: Vec<u64> = recs
        .iter()
        .filter(|r| matches!(r.record, Record::High(_)))
        .map(|r| r.time_ms)
        .collect();
    assert_eq!(highs, (2..=2000).collect::<Vec<_>>());
    for r in &recs {
        if let Record::High(h) = r.record {
            assert_eq!(h, expected_high(r.time_ms));
        }
    }
}

#[test]
fn erase_is_refused_while_sampling_then_blanks_the_log() {
    let mut n = node();
    n.command(0, Command::StartSampling);
    let refused = n.command(300, Command::EraseLog);
    n.command(1000, Command::StopSampling);
    let erase = n.command(1100, Command::EraseLog);
    let busy = n.command(1101, Command::StartSampling);
    n.run_until(1200);
    n.drain(1000);
    let start = n.command(n.now_ms(), Command::StartSampling);
    let t0 = n.now_ms();
    n.command(t0 + 300, Command::StopSampling);
    n.run_until(t0 + 301);
    n.drain(1000);
    assert_eq!(ack_of(&n, refused), [AckStatus::Rejected]);
    assert_eq!(ack_of(&n, erase), [AckStatus::Ok]);
    assert_eq!(ack_of(&n, busy), [AckStatus::Busy]);
    assert_eq!(ack_of(&n, start), [AckStatus::Ok]);
    let (recs, acc) = decode_all(&n.image()[..]).unwrap();
    // Only the second recording remains, numbered from 0 again.
    assert_eq!(acc.nodes[&7].first_sequence, Some(0));
    assert!(recs.iter().all(|r| r.time_ms >= t0));
    // Delivered in ms t0, whose background already ran: handled in t0 + 1,
    // first slot t0 + 2, last t0 + 300.
    assert_eq!(
        recs.iter()
            .filter(|r| matches!(r.record, Record::High(_)))
            .count(),
        299
    );
}

#[test]
fn commands_are_served_while_the_card_stalls() {
    let mut n = node();
    n.card_mut().stalls_ms.push((300, 460));
    n.command(0, Command::StartSampling);
    let ev = n.command(
        350,
        Command::MarkEvent {
            event: EventKind::NewPlayer,
            value: 1,
        },
    );
    let stop = n.command(400, Command::StopSampling);
    n.run_until(1000);
    n.drain(2000);
    let acks: Vec<(u64, u8)> = n
        .sent()
        .into_iter()
        .filter_map(|(t, f)| match f {
            Frame::Ack { cmd_seq, .. } => Some((t, cmd_seq)),
            _ => None,
        })
        .collect();
    assert!(acks.contains(&(350, ev)), "{acks:?}");
    assert!(acks.contains(&(400, stop)), "{acks:?}");
    // Sampling stopped on time although the card was busy, and the ring
    // held everything meanwhile.
    let (recs, acc) = decode_all(&n.image()[..]).unwrap();
    assert_eq!(acc.nodes[&7].records_lost_on_node, 0);
    assert_eq!(n.shared().records_lost(), 0);
    let last_high = recs
        .iter()
        .filter(|r| matches!(r.record, Record::High(_)))
        .map(|r| r.time_ms)
        .max();
    assert_eq!(last_high, Some(400));
}
