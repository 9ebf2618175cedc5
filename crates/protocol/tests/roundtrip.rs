//! Property tests: every record, block and frame round-trips, and
//! timestamps unwrap exactly across many wraps.

mod strategies;

use inkine_protocol::radio::{CHUNK_LEN, CHUNKS_PER_BLOCK};
use inkine_protocol::{
    AckStatus, BLOCK_LEN, BlockBuilder, Command, Frame, MAX_FRAME_LEN, NodeStatus, PushError,
    Record, Unwrapper16, decode_all, parse_block, unwrap_near,
};
use proptest::prelude::*;
use strategies::{event, record};

fn frame() -> impl Strategy<Value = Frame> {
    let command = prop_oneof![
        Just(Command::StartSampling),
        Just(Command::StopSampling),
        Just(Command::EraseLog),
        (any::<u16>(), any::<u32>()).prop_map(|(key, value)| Command::Reconfigure { key, value }),
        any::<u32>().prop_map(|sequence| Command::RequestBlock { sequence }),
        (event(), any::<u32>()).prop_map(|(event, value)| Command::MarkEvent { event, value }),
    ];
    let status = prop_oneof![
        Just(AckStatus::Ok),
        Just(AckStatus::Rejected),
        Just(AckStatus::Busy),
        Just(AckStatus::NotFound)
    ];
    prop_oneof![
        (any::<u32>(), any::<u16>())
            .prop_map(|(base_time_ms, seq)| Frame::Beacon { base_time_ms, seq }),
        (any::<u8>(), any::<u8>(), command).prop_map(|(target, cmd_seq, command)| Frame::Command {
            target,
            cmd_seq,
            command
        }),
        (any::<u8>(), any::<u8>(), status).prop_map(|(node, cmd_seq, status)| Frame::Ack {
            node,
            cmd_seq,
            status
        }),
        (
            any::<u8>(),
            any::<bool>(),
            any::<u32>(),
            any::<u32>(),
            any::<u32>(),
            any::<u16>()
        )
            .prop_map(
                |(node, sampling, node_time_ms, blocks_written, records_lost, battery_mv)| {
                    Frame::Status(NodeStatus {
                        node,
                        sampling,
                        node_time_ms,
                        blocks_written,
                        records_lost,
                        battery_mv,
                    })
                }
            ),
        (
            any::<u8>(),
            any::<u32>(),
            0..CHUNKS_PER_BLOCK,
            any::<[u8; CHUNK_LEN]>()
        )
            .prop_map(|(node, sequence, chunk, data)| Frame::BlockChunk {
                node,
                sequence,
                chunk,
                data
            }),
    ]
}

proptest! {
    #[test]
    fn record_round_trips(r in record()) {
        let mut out = [0u8; 16];
        let n = r.encode_standalone(&mut out).unwrap();
        prop_assert_eq!(n, r.bit_len().div_ceil(8));
        prop_assert_eq!(Record::decode_standalone(&out[..n]), Some(r));
    }

    #[test]
    fn block_round_trips(records in proptest::collection::vec(record(), 0..70), node: u8, seq: u32, anchor: u32) {
        let mut buf = [0u8; BLOCK_LEN];
        let mut b = BlockBuilder::new(&mut buf, node, seq, anchor);
        let mut kept = Vec::new();
        for r in &records {
            match b.push(r) {
                Ok(()) => kept.push(*r),
                Err(PushError::Full) => break,
                Err(e) => panic!("{e}"),
            }
        }
        let header = b.finish();
        let view = parse_block(&buf).unwrap();
        prop_assert_eq!(view.header, header);
        prop_assert_eq!(view.records().collect::<Vec<_>>(), kept);
    }

    #[test]
    fn frame_round_trips(f in frame()) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = f.encode(&mut buf);
        prop_assert!(n <= MAX_FRAME_LEN);
        prop_assert_eq!(Frame::decode(&buf[..n]), Ok(f));
    }

    #[test]
    fn frame_with_any_flipped_bit_is_rejected(f in frame(), bit in 0usize..200) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = f.encode(&mut buf);
        let bit = bit % (n * 8);
        buf[bit / 8] ^= 1 << (bit % 8);
        prop_assert!(Frame::decode(&buf[..n]).is_err());
    }

    #[test]
    fn unwrapping_is_exact_across_many_wraps(start in 0u64..(1 << 40), steps in proptest::collection::vec(0u64..32_768, 1..2000)) {
        let mut u = Unwrapper16::starting_at(start);
        let mut t = start;
        for s in steps {
            t += s;
            prop_assert_eq!(u.push(t as u16), t);
        }
    }

    #[test]
    fn unwrap_near_finds_the_nearest(reference in 0u64..(1 << 50), delta in -32_767i64..32_767) {
        let t = reference as i64 + delta;
        prop_assume!(t >= 0);
        prop_assert_eq!(unwrap_near(reference, t as u64 & 0xFFFF, 16), t as u64);
    }

    #[test]
    fn image_times_are_absolute(gaps in proptest::collection::vec(3u32..40_000, 1..40)) {
        // blocks far apart in time (beyond a 16-bit wrap) still decode to exact node time
        let mut image = Vec::new();
        let mut t: u32 = u32::MAX - 100_000;
        let mut want = Vec::new();
        for (seq, g) in gaps.iter().enumerate() {
            t = t.wrapping_add(*g);
            let mut buf = [0u8; BLOCK_LEN];
            let mut b = BlockBuilder::new(&mut buf, 1, seq as u32, t);
            for k in 0..3u32 {
                let tt = t.wrapping_add(k);
                b.push(&Record::High(Default::default()).with_timestamp(tt as u16)).unwrap();
                want.push(tt);
            }
            b.finish();
            image.extend_from_slice(&buf);
        }
        let (records, account) = decode_all(&image[..]).unwrap();
        prop_assert!(account.issues.is_empty());
        let start = u64::from(u32::MAX - 100_000);
        let mut expected = start;
        let got: Vec<u64> = records.iter().map(|r| r.time_ms).collect();
        let mut exp = Vec::new();
        let mut prev = u32::MAX - 100_000;
        for w in want {
            expected += u64::from(w.wrapping_sub(prev));
            prev = w;
            exp.push(expected);
        }
        prop_assert_eq!(got, exp);
    }
}
