//! The columnar fast path against the record path: on random logs, damaged
//! or not, both yield exactly the same records, times and account.

mod strategies;

use inkine_protocol::{
    BLOCK_LEN, BlockBuilder, BlockColumns, LogAccount, LogDecoder, Record, TimedRecord, decode_all,
    parse_block,
};
use proptest::prelude::*;
use strategies::record;

/// Everything the fast path delivers, as the record path would.
fn decode_columns(bytes: &[u8]) -> (Vec<TimedRecord>, LogAccount) {
    let mut dec = LogDecoder::new(bytes);
    let mut out = Vec::new();
    while let Some(block) = dec.next_columns().expect("in-memory reads do not fail") {
        let columns = block.columns();
        // the columns agree with themselves: lengths and log order
        assert_eq!(columns.len(), usize::from(block.header().record_count));
        assert_eq!(columns.records().len(), columns.len());
        out.extend(block.records());
    }
    (out, dec.finish().expect("in-memory reads do not fail"))
}

fn assert_same_as_record_path(bytes: &[u8]) -> Result<(), TestCaseError> {
    let (want, want_account) = decode_all(bytes).expect("in-memory reads do not fail");
    let (got, got_account) = decode_columns(bytes);
    prop_assert_eq!(got, want);
    prop_assert_eq!(got_account, want_account);
    Ok(())
}

/// One block as written: node, sequence, anchor and its records.
#[derive(Debug, Clone)]
struct BlockPlan {
    node: u8,
    sequence: u32,
    anchor_ms: u32,
    records: Vec<Record>,
}

/// Writes the records into as many blocks as they need, every block
/// starting at a time near its predecessor (or far off, to test unwrapping
/// of the 32-bit anchors), and the records' timestamps near the anchor.
fn build(plans: &[BlockPlan]) -> Vec<u8> {
    let mut image = Vec::new();
    for plan in plans {
        let mut sector = [0u8; BLOCK_LEN];
        let mut b = BlockBuilder::new(&mut sector, plan.node, plan.sequence, plan.anchor_ms);
        for r in &plan.records {
            if b.push(r).is_err() {
                break;
            }
        }
        b.finish();
        image.extend_from_slice(&sector);
    }
    image
}

fn plan() -> impl Strategy<Value = BlockPlan> {
    (
        0u8..3,
        0u32..40,
        prop_oneof![0u32..70_000, any::<u32>(), (u32::MAX - 70_000)..=u32::MAX],
        proptest::collection::vec((record(), -40_000i32..40_000), 0..60),
    )
        .prop_map(|(node, sequence, anchor_ms, records)| BlockPlan {
            node,
            sequence,
            anchor_ms,
            // timestamps within ±40 s of the anchor: both unwrap directions
            records: records
                .into_iter()
                .map(|(r, dt)| r.with_timestamp(anchor_ms.wrapping_add(dt as u32) as u16))
                .collect(),
        })
}

/// A damage to an image: which byte, what to do.
#[derive(Debug, Clone)]
enum Damage {
    Flip(usize, u8),
    Truncate(usize),
    Insert(usize, Vec<u8>),
    ZeroBlock(usize),
    DuplicateBlock(usize),
    /// A new record count with a matching CRC: a block that passes its CRC
    /// but whose layout may no longer fit.
    Recount(usize, u16),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (any::<usize>(), 1u8..=255).prop_map(|(at, x)| Damage::Flip(at, x)),
        any::<usize>().prop_map(Damage::Truncate),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 1..20)
        )
            .prop_map(|(at, b)| Damage::Insert(at, b)),
        any::<usize>().prop_map(Damage::ZeroBlock),
        any::<usize>().prop_map(Damage::DuplicateBlock),
        (any::<usize>(), 0u16..80).prop_map(|(at, n)| Damage::Recount(at, n)),
    ]
}

fn apply(image: &mut Vec<u8>, d: &Damage) {
    let len = image.len();
    if len == 0 {
        return;
    }
    let blocks = len / BLOCK_LEN;
    match d {
        Damage::Flip(at, x) => image[at % len] ^= x,
        Damage::Truncate(at) => image.truncate(at % len),
        Damage::Insert(at, bytes) => {
            let at = at % len;
            image.splice(at..at, bytes.iter().copied());
        }
        Damage::ZeroBlock(at) if blocks > 0 => {
            let b = at % blocks * BLOCK_LEN;
            image[b..b + BLOCK_LEN].fill(0);
        }
        Damage::DuplicateBlock(at) if blocks > 0 => {
            let b = at % blocks * BLOCK_LEN;
            let copy = image[b..b + BLOCK_LEN].to_vec();
            image.splice(b..b, copy);
        }
        Damage::Recount(at, n) if blocks > 0 => {
            let b = at % blocks * BLOCK_LEN;
            let sector = &mut image[b..b + BLOCK_LEN];
            sector[14..16].copy_from_slice(&n.to_be_bytes());
            let crc = crc32(&sector[..BLOCK_LEN - 4]);
            sector[BLOCK_LEN - 4..].copy_from_slice(&crc.to_be_bytes());
        }
        _ => {}
    }
}

/// CRC-32 (IEEE), bitwise: the test's own, independent of the crate's.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn a_full_mixed_log_decodes_the_same_both_ways() {
    // a long, in-order log of one node across many 16-bit wraps
    let mut plans = Vec::new();
    let mut t = 10u32;
    for sequence in 0..1200 {
        let anchor_ms = t;
        let records = (0..60)
            .map(|k| {
                t += 1;
                let r = match t % 150 {
                    0 => "compass",
                    75 => "meta",
                    x if x % 3 == 0 => "low",
                    _ => "high",
                };
                let v = (t % 1024) as u16;
                let imu = inkine_protocol::ImuRecord {
                    gyro: [v, 1023 - v, k],
                    acc: [k * 3, v, 1023 - v],
                    timestamp_ms: t as u16,
                };
                match r {
                    "compass" => Record::Compass(inkine_protocol::CompassRecord {
                        heading_decideg: (t % 3600) as u16,
                        pitch_decideg: -((t % 900) as i16),
                        roll_decideg: (t % 900) as i16,
                        timestamp_ms: t as u16,
                    }),
                    "meta" => Record::Meta(inkine_protocol::MetaRecord {
                        timestamp_ms: t as u16,
                        meta: inkine_protocol::Meta::Loss {
                            reason: inkine_protocol::LossReason::SdStall,
                            count: t,
                        },
                    }),
                    "low" => Record::Low(imu),
                    _ => Record::High(imu),
                }
            })
            .collect();
        plans.push(BlockPlan {
            node: 1,
            sequence,
            anchor_ms,
            records,
        });
    }
    let image = build(&plans);
    let (records, account) = decode_columns(&image);
    assert!(account.issues.is_empty());
    assert!(account.nodes[&1].records_lost_on_node > 0);
    assert_eq!(records.len() as u64, account.records_decoded);
    // absolute times rise by one millisecond per record, across wraps
    for w in records.windows(2) {
        assert!(w[1].time_ms >= w[0].time_ms, "{w:?}");
    }
    assert!(records.last().map_or(0, |r| r.time_ms) > 65_536);
    let (want, want_account) = decode_all(&image[..]).expect("in memory");
    assert_eq!(records, want);
    assert_eq!(account, want_account);
}

#[test]
fn decode_sector_agrees_with_parse_block() {
    let plans = [BlockPlan {
        node: 2,
        sequence: 5,
        anchor_ms: 123_456,
        records: vec![Record::High(inkine_protocol::ImuRecord::default()); 50],
    }];
    let image = build(&plans);
    let sector: &[u8; BLOCK_LEN] = image[..BLOCK_LEN].try_into().expect("one block");
    let view = parse_block(sector).expect("valid");
    let mut columns = BlockColumns::new();
    let header = columns.decode_sector(sector).expect("valid");
    assert_eq!(header, view.header);
    let records: Vec<Record> = columns.records().map(|(_, r)| r).collect();
    assert_eq!(records, view.records().collect::<Vec<_>>());
    let t = inkine_protocol::unwrap_near(123_456, 0, 16);
    assert_eq!(columns.time_span_ms(), Some((t, t)));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn random_logs_decode_the_same_both_ways(plans in proptest::collection::vec(plan(), 0..12)) {
        assert_same_as_record_path(&build(&plans))?;
    }

    #[test]
    fn damaged_logs_decode_the_same_both_ways(
        plans in proptest::collection::vec(plan(), 1..10),
        damages in proptest::collection::vec(damage(), 1..6),
    ) {
        let mut image = build(&plans);
        for d in &damages {
            apply(&mut image, d);
        }
        assert_same_as_record_path(&image)?;
    }

    #[test]
    fn arbitrary_bytes_decode_the_same_both_ways(
        chunks in proptest::collection::vec((any::<bool>(), proptest::collection::vec(any::<u8>(), 0..600)), 0..10)
    ) {
        let mut bytes = Vec::new();
        for (magic, chunk) in chunks {
            if magic { bytes.extend_from_slice(b"IKLG\x01"); }
            bytes.extend(chunk);
        }
        assert_same_as_record_path(&bytes)?;
    }
}
