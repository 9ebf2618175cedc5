//! Golden vectors: the exact bytes of every record type, a block and every
//! radio frame, stored as hex in `tests/golden/`. If a layout changes, these
//! fail; regenerate deliberately with `INKINE_BLESS=1 cargo test -p inkine-protocol --test golden`.

use inkine_protocol::radio::CHUNK_LEN;
use inkine_protocol::{
    AckStatus, BLOCK_LEN, BlockBuilder, Command, CompassRecord, ConfigKey, EventKind, Frame,
    ImuRecord, LossReason, MAX_FRAME_LEN, Meta, MetaRecord, NodeStatus, Record, parse_block,
};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// Reads `name  hex` lines (comments start with #).
fn read_fixture(name: &str) -> BTreeMap<String, Vec<u8>> {
    let text = std::fs::read_to_string(golden_path(name)).expect("fixture file");
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (k, v) = l.split_once(char::is_whitespace).expect("name and hex");
            (k.to_string(), hex::decode(v.trim()).expect("hex"))
        })
        .collect()
}

fn check_or_bless(name: &str, header: &str, cases: &[(String, Vec<u8>)]) {
    if std::env::var_os("INKINE_BLESS").is_some() {
        let mut text = String::from(header);
        for (k, v) in cases {
            text.push_str(&format!("{k} {}\n", hex::encode(v)));
        }
        std::fs::write(golden_path(name), text).expect("write fixture");
        return;
    }
    let fixture = read_fixture(name);
    assert_eq!(fixture.len(), cases.len(), "{name}: case count");
    for (k, v) in cases {
        let want = fixture
            .get(k)
            .unwrap_or_else(|| panic!("{name}: no case {k}"));
        assert_eq!(hex::encode(v), hex::encode(want), "{name}: {k}");
    }
}

fn records() -> Vec<(&'static str, Record)> {
    let ts = 0xBEEF;
    vec![
        (
            "high",
            Record::High(ImuRecord {
                gyro: [0, 1023, 512],
                acc: [1, 2, 1022],
                timestamp_ms: ts,
            }),
        ),
        (
            "low",
            Record::Low(ImuRecord {
                gyro: [511, 512, 513],
                acc: [0x155, 0x2AA, 0x3FF],
                timestamp_ms: 3,
            }),
        ),
        (
            "compass",
            Record::Compass(CompassRecord {
                heading_decideg: 3599,
                pitch_decideg: -900,
                roll_decideg: 455,
                timestamp_ms: ts,
            }),
        ),
        (
            "meta_beacon",
            meta(Meta::BeaconSync {
                base_time_ms: 0x1234_5678,
                beacon_seq: 0x9ABC,
            }),
        ),
        (
            "meta_event",
            meta(Meta::Event {
                event: EventKind::NewGesture,
                value: 17,
            }),
        ),
        (
            "meta_config",
            meta(Meta::Config {
                key: ConfigKey::COMPASS_PERIOD_MS,
                value: 150,
            }),
        ),
        (
            "meta_mag",
            meta(Meta::Magnetometer {
                raw: [-1, 300, -32768],
            }),
        ),
        (
            "meta_loss",
            meta(Meta::Loss {
                reason: LossReason::SdStall,
                count: 42,
            }),
        ),
        (
            "meta_unknown",
            meta(Meta::Unknown {
                kind: 63,
                payload: [0xFF, 0xFF, 0, 0, 0xFF, 0xFF],
            }),
        ),
    ]
}

fn meta(m: Meta) -> Record {
    Record::Meta(MetaRecord {
        timestamp_ms: 0x0102,
        meta: m,
    })
}

#[test]
fn record_vectors() {
    let cases: Vec<(String, Vec<u8>)> = records()
        .into_iter()
        .map(|(k, r)| {
            let mut out = [0u8; 16];
            let n = r.encode_standalone(&mut out).expect("valid record");
            assert_eq!(
                Record::decode_standalone(&out[..n]),
                Some(r),
                "{k} round trip"
            );
            (k.to_string(), out[..n].to_vec())
        })
        .collect();
    check_or_bless(
        "records.hex",
        "# one record each, left-aligned, zero padded to whole bytes\n",
        &cases,
    );
    // and decoding the stored bytes gives the values back
    if std::env::var_os("INKINE_BLESS").is_none() {
        let fixture = read_fixture("records.hex");
        for (k, r) in records() {
            assert_eq!(Record::decode_standalone(&fixture[k]), Some(r), "{k}");
        }
    }
}

fn block() -> [u8; BLOCK_LEN] {
    let mut buf = [0u8; BLOCK_LEN];
    let mut b = BlockBuilder::new(&mut buf, 5, 0x0102_0304, 0x0001_FFF0);
    for (_, r) in records() {
        b.push(&r).expect("fits");
    }
    b.finish();
    buf
}

#[test]
fn block_vector() {
    let buf = block();
    check_or_bless(
        "block.hex",
        "# one 512-byte block: node 5, sequence 0x01020304, the record vectors in order\n",
        &[("block".to_string(), buf.to_vec())],
    );
    if std::env::var_os("INKINE_BLESS").is_none() {
        let fixture = read_fixture("block.hex");
        let stored: [u8; BLOCK_LEN] = fixture["block"].as_slice().try_into().expect("512 bytes");
        let view = parse_block(&stored).expect("valid");
        assert_eq!(view.header.node_id, 5);
        assert_eq!(view.header.sequence, 0x0102_0304);
        let got: Vec<Record> = view.records().collect();
        let want: Vec<Record> = records().into_iter().map(|(_, r)| r).collect();
        assert_eq!(got, want);
    }
}

fn frames() -> Vec<(&'static str, Frame)> {
    let cmd = |command| Frame::Command {
        target: 3,
        cmd_seq: 9,
        command,
    };
    let mut data = [0u8; CHUNK_LEN];
    for (i, d) in data.iter_mut().enumerate() {
        *d = i as u8 * 17;
    }
    vec![
        (
            "beacon",
            Frame::Beacon {
                base_time_ms: 123_456_789,
                seq: 4242,
            },
        ),
        ("start", cmd(Command::StartSampling)),
        ("stop", cmd(Command::StopSampling)),
        (
            "reconfigure",
            cmd(Command::Reconfigure {
                key: ConfigKey::BEACON_LOG_DIVIDER.0,
                value: 20,
            }),
        ),
        (
            "erase",
            Frame::Command {
                target: 0xFF,
                cmd_seq: 1,
                command: Command::EraseLog,
            },
        ),
        ("request_block", cmd(Command::RequestBlock { sequence: 77 })),
        (
            "mark_event",
            cmd(Command::MarkEvent {
                event: EventKind::NewPlayer,
                value: 12,
            }),
        ),
        (
            "ack",
            Frame::Ack {
                node: 3,
                cmd_seq: 9,
                status: AckStatus::NotFound,
            },
        ),
        (
            "status",
            Frame::Status(NodeStatus {
                node: 3,
                sampling: true,
                node_time_ms: 3_600_000,
                blocks_written: 90_000,
                records_lost: 0,
                battery_mv: 3_700,
            }),
        ),
        (
            "block_chunk",
            Frame::BlockChunk {
                node: 3,
                sequence: 77,
                chunk: 31,
                data,
            },
        ),
    ]
}

#[test]
fn frame_vectors() {
    let cases: Vec<(String, Vec<u8>)> = frames()
        .into_iter()
        .map(|(k, f)| {
            let mut buf = [0u8; MAX_FRAME_LEN];
            let n = f.encode(&mut buf);
            assert_eq!(Frame::decode(&buf[..n]), Ok(f), "{k} round trip");
            (k.to_string(), buf[..n].to_vec())
        })
        .collect();
    check_or_bless(
        "frames.hex",
        "# every radio frame: kind, body, CRC-16/CCITT-FALSE\n",
        &cases,
    );
    if std::env::var_os("INKINE_BLESS").is_none() {
        let fixture = read_fixture("frames.hex");
        for (k, f) in frames() {
            assert_eq!(Frame::decode(&fixture[k]), Ok(f), "{k}");
        }
    }
}
