//! The columnar fast path against the record path: on random logs, damaged
//! or not, both yield exactly the same records, times and account.

mod images;
mod strategies;

use images::{BlockPlan, apply, build, damage, plan};
use inkine_protocol::{
    BLOCK_LEN, BlockColumns, LogAccount, LogDecoder, Record, TimedRecord, decode_all, parse_block,
};
use proptest::prelude::*;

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
