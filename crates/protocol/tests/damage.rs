//! Damaged images: flipped bits, truncation, zeroed, duplicated, reordered
//! and shifted blocks. Every intact block's records come back exactly, every
//! damaged region is in the account with its reason, nothing panics, and
//! every byte is accounted for.

mod strategies;

use inkine_protocol::{
    BLOCK_LEN, BlockBuilder, BlockProblem, ImuRecord, LogAccount, LogDecoder, Record, TimedRecord,
    decode_all,
};
use proptest::prelude::*;

/// An image of `n` blocks of node 7, and each block's records.
fn image(n: usize) -> (Vec<u8>, Vec<Vec<Record>>) {
    let mut out = Vec::with_capacity(n * BLOCK_LEN);
    let mut per_block = Vec::new();
    let mut t: u32 = 60_000;
    for seq in 0..n {
        let mut buf = [0u8; BLOCK_LEN];
        let mut b = BlockBuilder::new(&mut buf, 7, seq as u32, t);
        let mut recs = Vec::new();
        loop {
            let v = (t % 1024) as u16;
            let r = Record::High(ImuRecord {
                gyro: [v, 1, 2],
                acc: [3, v, 5],
                timestamp_ms: t as u16,
            });
            if b.push(&r).is_err() {
                break;
            }
            recs.push(r);
            t += 1;
        }
        b.finish();
        out.extend_from_slice(&buf);
        per_block.push(recs);
    }
    (out, per_block)
}

/// Decodes through `Read` ([`decode_all`]), checking on the way that the
/// `BufRead` path, fed in 61-byte slices so that blocks straddle them,
/// delivers exactly the same records and account.
fn decode(bytes: &[u8]) -> (Vec<TimedRecord>, LogAccount) {
    let decoded = decode_all(bytes).expect("in-memory reads do not fail");
    let mut dec = LogDecoder::from_buf_read(std::io::BufReader::with_capacity(61, bytes));
    let records: Vec<TimedRecord> = dec
        .records()
        .collect::<std::io::Result<_>>()
        .expect("in-memory reads do not fail");
    assert_eq!(records, decoded.0, "BufRead path records");
    let account = dec.finish().expect("in-memory reads do not fail");
    assert_eq!(account, decoded.1, "BufRead path account");
    decoded
}

/// Every byte is in a delivered block, a lost region, or trailing blank space.
fn assert_bytes_accounted(a: &LogAccount) {
    let lost: u64 = a
        .issues
        .iter()
        .filter(|i| !i.records_kept())
        .map(|i| i.len)
        .sum();
    assert_eq!(
        a.blocks_read * BLOCK_LEN as u64 + lost + a.trailing_blank_bytes,
        a.bytes_read,
        "{a:#?}"
    );
}

fn records_of(blocks: &[Vec<Record>], which: impl Iterator<Item = usize>) -> Vec<Record> {
    which.flat_map(|i| blocks[i].iter().copied()).collect()
}

fn plain(records: &[TimedRecord]) -> Vec<Record> {
    records.iter().map(|r| r.record).collect()
}

#[test]
fn clean_image_decodes_exactly_with_absolute_times() {
    let (img, blocks) = image(40);
    let (recs, acc) = decode(&img);
    assert!(acc.issues.is_empty());
    assert_eq!(plain(&recs), records_of(&blocks, 0..40));
    // 60 000 + k: the 16-bit timestamps wrap at 65 536 and are unwrapped
    for (k, r) in recs.iter().enumerate() {
        assert_eq!(r.time_ms, 60_000 + k as u64);
        assert_eq!(r.node, 7);
    }
    let node = &acc.nodes[&7];
    assert_eq!(node.blocks, 40);
    assert_eq!(node.missing_sequences, 0);
    assert_eq!(node.first_time_ms, Some(60_000));
    assert_bytes_accounted(&acc);
}

#[test]
fn flipped_bit_costs_one_block() {
    let (mut img, blocks) = image(10);
    img[3 * BLOCK_LEN + 200] ^= 0x04;
    img[6 * BLOCK_LEN + 1] ^= 0x80; // in the magic
    let (recs, acc) = decode(&img);
    assert_eq!(
        plain(&recs),
        records_of(&blocks, (0..10).filter(|&i| i != 3 && i != 6))
    );
    assert_eq!(acc.issues.len(), 2);
    assert_eq!(acc.issues[0].problem, BlockProblem::BadCrc);
    assert_eq!(acc.issues[0].offset, 3 * BLOCK_LEN as u64);
    assert_eq!(acc.issues[0].len, BLOCK_LEN as u64);
    assert_eq!(acc.issues[1].problem, BlockProblem::BadMagic);
    assert_eq!(acc.blocks_lost(), 2);
    assert_eq!(acc.nodes[&7].missing_sequences, 2);
    assert_bytes_accounted(&acc);
}

#[test]
fn truncation_loses_only_the_partial_block() {
    let (img, blocks) = image(5);
    for cut in [1, 100, BLOCK_LEN - 1, BLOCK_LEN, 3 * BLOCK_LEN + 17] {
        let part = &img[..img.len() - cut];
        let (recs, acc) = decode(part);
        let whole = part.len() / BLOCK_LEN;
        assert_eq!(plain(&recs), records_of(&blocks, 0..whole), "cut {cut}");
        if part.len() % BLOCK_LEN != 0 {
            let last = acc.issues.last().expect("an issue");
            assert_eq!(last.problem, BlockProblem::Truncated);
            assert_eq!(last.len, (part.len() % BLOCK_LEN) as u64);
        } else {
            assert!(acc.issues.is_empty());
        }
        assert_bytes_accounted(&acc);
    }
}

#[test]
fn zeroed_block_inside_is_lost_but_trailing_blank_space_is_not() {
    let (mut img, blocks) = image(6);
    img[2 * BLOCK_LEN..3 * BLOCK_LEN].fill(0);
    img.extend(std::iter::repeat_n(0xFF, 4 * BLOCK_LEN + 100)); // erased card after the log
    let (recs, acc) = decode(&img);
    assert_eq!(
        plain(&recs),
        records_of(&blocks, [0, 1, 3, 4, 5].into_iter())
    );
    assert_eq!(acc.issues.len(), 1);
    assert_eq!(acc.issues[0].problem, BlockProblem::Blank);
    assert_eq!(acc.trailing_blank_bytes, 4 * BLOCK_LEN as u64 + 100);
    assert_eq!(acc.nodes[&7].missing_sequences, 1);
    assert_bytes_accounted(&acc);
}

#[test]
fn duplicated_block_is_dropped_once() {
    let (img, blocks) = image(5);
    let mut dup = img[..3 * BLOCK_LEN].to_vec();
    dup.extend_from_slice(&img[2 * BLOCK_LEN..3 * BLOCK_LEN]); // block 2 written twice
    dup.extend_from_slice(&img[3 * BLOCK_LEN..]);
    let (recs, acc) = decode(&dup);
    assert_eq!(plain(&recs), records_of(&blocks, 0..5));
    assert_eq!(acc.issues.len(), 1);
    assert_eq!(acc.issues[0].problem, BlockProblem::Duplicate);
    assert_eq!(acc.issues[0].sequence, Some(2));
    assert_bytes_accounted(&acc);
}

#[test]
fn reordered_blocks_are_kept_and_flagged() {
    let (img, blocks) = image(5);
    let order = [0, 1, 3, 2, 4];
    let swapped: Vec<u8> = order
        .iter()
        .flat_map(|&i| img[i * BLOCK_LEN..(i + 1) * BLOCK_LEN].to_vec())
        .collect();
    let (recs, acc) = decode(&swapped);
    assert_eq!(plain(&recs), records_of(&blocks, order.into_iter()));
    assert_eq!(acc.issues.len(), 1);
    assert_eq!(acc.issues[0].problem, BlockProblem::OutOfSequence);
    assert!(acc.issues[0].records_kept());
    assert_eq!(acc.blocks_lost(), 0);
    assert_eq!(acc.nodes[&7].missing_sequences, 0);
    // a late block still carries its own absolute time
    let late = &recs[3 * blocks[0].len()];
    assert_eq!(late.time_ms, 60_000 + 2 * blocks[0].len() as u64);
    assert_bytes_accounted(&acc);
}

#[test]
fn shifted_image_resynchronises() {
    let (img, blocks) = image(6);
    let mut shifted = img[..2 * BLOCK_LEN].to_vec();
    shifted.extend_from_slice(b"garbage!!"); // bytes inserted by a bad copy
    shifted.extend_from_slice(&img[2 * BLOCK_LEN..4 * BLOCK_LEN + 300]); // and some lost
    shifted.extend_from_slice(&img[5 * BLOCK_LEN..]);
    let (recs, acc) = decode(&shifted);
    assert_eq!(
        plain(&recs),
        records_of(&blocks, [0, 1, 2, 3, 5].into_iter())
    );
    assert_eq!(acc.nodes[&7].missing_sequences, 1);
    assert_bytes_accounted(&acc);
}

#[test]
fn streams_through_a_reader_in_small_pieces() {
    // a reader that returns at most 7 bytes per call
    struct Trickle<'a>(&'a [u8]);
    impl std::io::Read for Trickle<'_> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = buf.len().min(7).min(self.0.len());
            buf[..n].copy_from_slice(&self.0[..n]);
            self.0 = &self.0[n..];
            Ok(n)
        }
    }
    let (img, blocks) = image(300);
    let mut dec = LogDecoder::new(Trickle(&img));
    let got: Vec<Record> = dec.records().map(|r| r.expect("read").record).collect();
    assert_eq!(got, records_of(&blocks, 0..300));
    assert_eq!(dec.account().bytes_read, img.len() as u64);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn arbitrary_bytes_never_panic_and_are_accounted(bytes in proptest::collection::vec(any::<u8>(), 0..4000)) {
        let (_, acc) = decode(&bytes);
        assert_bytes_accounted(&acc);
    }

    #[test]
    fn arbitrary_bytes_with_magic_never_panic(chunks in proptest::collection::vec((any::<bool>(), proptest::collection::vec(any::<u8>(), 0..600)), 0..12)) {
        let mut bytes = Vec::new();
        for (magic, chunk) in chunks {
            if magic { bytes.extend_from_slice(b"IKLG\x01"); }
            bytes.extend(chunk);
        }
        let (_, acc) = decode(&bytes);
        assert_bytes_accounted(&acc);
    }

    #[test]
    fn random_damage_spares_every_intact_block(hits in proptest::collection::vec((0usize..20 * BLOCK_LEN, any::<u8>()), 1..8)) {
        let (mut img, blocks) = image(20);
        let pristine = img.clone();
        for (pos, x) in hits {
            img[pos] ^= x | 1;
        }
        let (recs, acc) = decode(&img);
        let intact: Vec<usize> = (0..20)
            .filter(|&i| img[i * BLOCK_LEN..(i + 1) * BLOCK_LEN] == pristine[i * BLOCK_LEN..(i + 1) * BLOCK_LEN])
            .collect();
        prop_assert_eq!(plain(&recs), records_of(&blocks, intact.iter().copied()));
        prop_assert_eq!(acc.nodes.get(&7).map_or(0, |n| n.blocks) as usize, intact.len());
        assert_bytes_accounted(&acc);
    }
}

/// An endless source of one byte pattern, like `/dev/zero` or `/dev/urandom`.
struct Endless {
    /// The xorshift state, or 0 for zeros.
    state: u64,
}

impl std::io::Read for Endless {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        for b in buf.iter_mut() {
            if self.state != 0 {
                self.state ^= self.state << 13;
                self.state ^= self.state >> 7;
                self.state ^= self.state << 17;
            }
            *b = (self.state >> 32) as u8;
        }
        Ok(buf.len())
    }
}

#[test]
fn endless_zeros_stop_at_the_documented_limit() {
    let acc = LogDecoder::new(Endless { state: 0 }).finish().unwrap();
    let limit = inkine_protocol::DEFAULT_MAX_BYTES_WITHOUT_BLOCK;
    assert_eq!(limit, 64 << 20);
    let stopped = acc.stopped.expect("stopped");
    assert_eq!((stopped.from_offset, stopped.offset), (0, limit));
    assert_eq!(stopped.blank_bytes, limit);
    assert!(stopped.to_string().contains("blank space"), "{stopped}");
    assert_eq!(acc.trailing_blank_bytes, limit);
    assert_eq!(acc.bytes_read, limit);
    assert!(acc.issues.is_empty());
    assert_bytes_accounted(&acc);
}

#[test]
fn a_log_followed_by_endless_zeros_is_read_whole_then_stops() {
    let (img, blocks) = image(10);
    let limit = 1 << 20;
    let zeros = std::io::Read::chain(&img[..], Endless { state: 0 });
    let mut dec = LogDecoder::new(zeros).max_bytes_without_block(limit);
    let records: Vec<TimedRecord> = dec.records().collect::<std::io::Result<_>>().unwrap();
    assert_eq!(plain(&records), records_of(&blocks, 0..10));
    let acc = dec.finish().unwrap();
    let stopped = acc.stopped.expect("stopped");
    let end = 10 * BLOCK_LEN as u64;
    assert_eq!((stopped.from_offset, stopped.offset), (end, end + limit));
    assert_eq!(acc.trailing_blank_bytes, limit);
    assert_eq!(acc.blocks_read, 10);
    assert_bytes_accounted(&acc);
}

#[test]
fn endless_garbage_stops_at_the_limit_on_both_paths() {
    let limit = 4 << 20;
    let acc = LogDecoder::new(Endless {
        state: 0x9E37_79B9_7F4A_7C15,
    })
    .max_bytes_without_block(limit)
    .finish()
    .unwrap();
    let stopped = acc.stopped.expect("stopped");
    assert_eq!(stopped.offset, limit);
    assert_eq!(stopped.blank_bytes, 0);
    assert!(stopped.to_string().contains("undecodable"), "{stopped}");
    assert_eq!(acc.blocks_read, 0);
    assert_eq!(acc.bytes_read, limit);
    assert_bytes_accounted(&acc);
    // the same bytes through BufRead in odd slices stop at the same byte
    let buffered = std::io::BufReader::with_capacity(
        61,
        Endless {
            state: 0x9E37_79B9_7F4A_7C15,
        },
    );
    let again = LogDecoder::from_buf_read(buffered)
        .max_bytes_without_block(limit)
        .finish()
        .unwrap();
    assert_eq!(again, acc);
}

#[test]
fn blank_space_up_to_the_limit_is_read_through() {
    // a gap a sector short of the limit between blocks, and a log that
    // ends in exactly the limit of blank space: neither stops the decoder
    let (img, _) = image(4);
    let limit = 64 * BLOCK_LEN as u64;
    let gap = vec![0u8; limit as usize - BLOCK_LEN];
    let tail = vec![0u8; limit as usize];
    let bytes = [&img[..2 * BLOCK_LEN], &gap, &img[2 * BLOCK_LEN..], &tail].concat();
    let mut dec = LogDecoder::new(&bytes[..]).max_bytes_without_block(limit);
    while dec.next_columns().unwrap().is_some() {}
    let acc = dec.finish().unwrap();
    assert_eq!(acc.stopped, None);
    assert_eq!(acc.blocks_read, 4);
    assert_eq!(acc.issues.len(), 1, "one range for the whole gap");
    assert_eq!(acc.issues[0].len, gap.len() as u64);
    assert_eq!(acc.trailing_blank_bytes, limit);
    assert_bytes_accounted(&acc);
    // a gap as long as the limit, and the later blocks are not read
    let acc = LogDecoder::new(&bytes[..])
        .max_bytes_without_block(gap.len() as u64)
        .finish()
        .unwrap();
    assert_eq!(acc.blocks_read, 2);
    assert!(acc.stopped.is_some());
    assert_bytes_accounted(&acc);
}

#[test]
fn duplicated_blocks_lose_nothing() {
    // every one of blocks 100..200 written twice
    let (img, blocks) = image(300);
    let sector = |i: usize| &img[i * BLOCK_LEN..(i + 1) * BLOCK_LEN];
    let mut dup = Vec::new();
    for i in 0..300 {
        dup.extend_from_slice(sector(i));
        if (100..200).contains(&i) {
            dup.extend_from_slice(sector(i));
        }
    }
    let (recs, acc) = decode(&dup);
    assert_eq!(plain(&recs), records_of(&blocks, 0..300));
    assert_eq!(acc.blocks_lost(), 0);
    assert_eq!(acc.blocks_duplicate(), 100);
    assert_eq!(acc.blocks_garbage(), 0);
    assert_bytes_accounted(&acc);
}

#[test]
fn torn_blocks_are_counted_one_each_even_side_by_side() {
    // 1000 of 3000 blocks torn (the write cut short: the rest of the sector
    // missing from the image, the next block following at once), chosen
    // pseudo-randomly so that many are adjacent; never the first or last
    let n = 3000;
    let (img, blocks) = image(n);
    let mut torn = std::collections::BTreeSet::new();
    let mut x: u64 = 0x2545_F491_4F6C_DD1D;
    while torn.len() < 1000 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        torn.insert(1 + (x % (n as u64 - 2)) as usize);
    }
    let mut out = Vec::new();
    for i in 0..n {
        let sector = &img[i * BLOCK_LEN..(i + 1) * BLOCK_LEN];
        if torn.contains(&i) {
            // cut somewhere past the header, so the magic is intact
            let cut = 16 + (i * 7919) % (BLOCK_LEN - 32);
            out.extend_from_slice(&sector[..cut]);
        } else {
            out.extend_from_slice(sector);
        }
    }
    let (recs, acc) = decode(&out);
    assert_eq!(
        plain(&recs),
        records_of(&blocks, (0..n).filter(|i| !torn.contains(i)))
    );
    assert_eq!(acc.blocks_lost(), 1000);
    assert_eq!(acc.nodes[&7].missing_sequences, 1000);
    assert_eq!(acc.blocks_duplicate(), 0);
    assert!(acc.blocks_garbage() > 0);
    assert_bytes_accounted(&acc);
}

#[test]
fn corrupted_blocks_are_lost_one_each() {
    // 1000 of 3000 blocks with a flipped bit, many of them adjacent
    let n = 3000;
    let (mut img, blocks) = image(n);
    let hit: Vec<usize> = (0..n).filter(|i| i % 3 != 0).take(1000).collect();
    for &i in &hit {
        img[i * BLOCK_LEN + 100] ^= 0x10;
    }
    let (recs, acc) = decode(&img);
    assert_eq!(
        plain(&recs),
        records_of(&blocks, (0..n).filter(|i| !hit.contains(i)))
    );
    assert_eq!(acc.blocks_lost(), 1000);
    assert_eq!(acc.blocks_garbage(), 1000);
    assert_bytes_accounted(&acc);
}

#[test]
fn appended_garbage_loses_nothing_and_is_counted() {
    let (img, blocks) = image(20);
    let mut out = img.clone();
    let mut x: u32 = 0x1234_5678;
    out.extend((0..10_000).map(|_| {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        (x >> 24) as u8
    }));
    let (recs, acc) = decode(&out);
    assert_eq!(plain(&recs), records_of(&blocks, 0..20));
    assert_eq!(acc.blocks_lost(), 0);
    assert_eq!(acc.blocks_duplicate(), 0);
    assert_eq!(acc.bytes_garbage(), 10_000);
    assert_eq!(acc.blocks_garbage(), 20);
    assert_bytes_accounted(&acc);
}
