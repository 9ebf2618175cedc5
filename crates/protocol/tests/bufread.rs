//! The `BufRead` path ([`LogDecoder::from_buf_read`]) against the `Read`
//! path ([`LogDecoder::new`]): on random, damaged and arbitrary images, fed
//! whole or through readers whose `fill_buf` returns tiny, odd-sized
//! slices (so blocks and magic scans straddle slices and go through the
//! carry), both deliver exactly the same blocks at the same offsets, the
//! same records and times, and the same account.

mod images;
mod strategies;

use images::{BlockPlan, apply, build, damage, plan};
use inkine_protocol::{
    BLOCK_LEN, BlockHeader, ImuRecord, LogAccount, LogDecoder, Record, Source, TimedRecord,
};
use proptest::prelude::*;
use std::io::{self, BufRead, BufReader, Read};

/// A `BufRead` over bytes whose `fill_buf` hands them out in pieces of the
/// given lengths, cycled; a length of 0 is an `Interrupted` error where the
/// next piece would start (as a `BufReader` can return when it refills).
/// Like any `BufRead`, it shows the same bytes until they are consumed.
struct Pieces<'a> {
    data: &'a [u8],
    lens: Vec<usize>,
    next: usize,
    pos: usize,
    piece_end: usize,
}

impl<'a> Pieces<'a> {
    fn new(data: &'a [u8], lens: &[usize]) -> Self {
        let lens = if lens.iter().all(|&n| n == 0) {
            vec![1]
        } else {
            lens.to_vec()
        };
        Self {
            data,
            lens,
            next: 0,
            pos: 0,
            piece_end: 0,
        }
    }
}

impl Read for Pieces<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = {
            let piece = self.fill_buf()?;
            let n = piece.len().min(buf.len());
            buf[..n].copy_from_slice(&piece[..n]);
            n
        };
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for Pieces<'_> {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        while self.pos == self.piece_end && self.pos < self.data.len() {
            let len = self.lens[self.next % self.lens.len()];
            self.next += 1;
            if len == 0 {
                return Err(io::ErrorKind::Interrupted.into());
            }
            self.piece_end = (self.pos + len).min(self.data.len());
        }
        Ok(&self.data[self.pos..self.piece_end])
    }

    fn consume(&mut self, n: usize) {
        assert!(self.pos + n <= self.piece_end, "consumed past fill_buf");
        self.pos += n;
    }
}

/// A `Read` returning at most `n` bytes per call, for a `BufReader` to wrap.
struct Trickle<'a>(&'a [u8], usize);

impl Read for Trickle<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = buf.len().min(self.1).min(self.0.len());
        buf[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        Ok(n)
    }
}

/// One delivered block: header, offset, anchor and records.
type Delivered = (BlockHeader, u64, u64, Vec<TimedRecord>);

/// Everything the columnar path delivers.
fn by_columns<S: Source>(mut dec: LogDecoder<S>) -> (Vec<Delivered>, LogAccount) {
    let mut out = Vec::new();
    while let Some(b) = dec.next_columns().expect("in-memory reads do not fail") {
        out.push((
            *b.header(),
            b.offset(),
            b.anchor_ms(),
            b.records().collect(),
        ));
    }
    (out, dec.finish().expect("in-memory reads do not fail"))
}

/// Everything the record path delivers.
fn by_blocks<S: Source>(mut dec: LogDecoder<S>) -> (Vec<Delivered>, LogAccount) {
    let mut out = Vec::new();
    while let Some(b) = dec.next_block().expect("in-memory reads do not fail") {
        out.push((
            *b.header(),
            b.offset(),
            b.anchor_ms(),
            b.records().collect(),
        ));
    }
    (out, dec.finish().expect("in-memory reads do not fail"))
}

/// Every record through the `records` iterator.
fn by_records<S: Source>(mut dec: LogDecoder<S>) -> (Vec<TimedRecord>, LogAccount) {
    let records = dec
        .records()
        .collect::<io::Result<Vec<_>>>()
        .expect("in-memory reads do not fail");
    (records, dec.finish().expect("in-memory reads do not fail"))
}

fn flat(blocks: &[Delivered]) -> Vec<TimedRecord> {
    blocks.iter().flat_map(|b| b.3.iter().copied()).collect()
}

/// The `BufRead` path, over the whole slice, over `lens`-sized pieces and
/// through a `BufReader` of capacity `capacity`, every way out, against
/// the `Read` path.
fn assert_same_as_read_path(
    bytes: &[u8],
    lens: &[usize],
    capacity: usize,
) -> Result<(), TestCaseError> {
    let want = by_blocks(LogDecoder::new(bytes));
    prop_assert_eq!(&by_columns(LogDecoder::new(bytes)), &want);
    prop_assert_eq!(&by_columns(LogDecoder::from_buf_read(bytes)), &want);
    prop_assert_eq!(&by_blocks(LogDecoder::from_buf_read(bytes)), &want);
    prop_assert_eq!(
        &by_columns(LogDecoder::from_buf_read(Pieces::new(bytes, lens))),
        &want
    );
    prop_assert_eq!(
        &by_blocks(LogDecoder::from_buf_read(Pieces::new(bytes, lens))),
        &want
    );
    let (records, account) = by_records(LogDecoder::from_buf_read(Pieces::new(bytes, lens)));
    prop_assert_eq!(&records, &flat(&want.0));
    prop_assert_eq!(&account, &want.1);
    let buffered = BufReader::with_capacity(capacity, Trickle(bytes, lens.len() * 37 + 1));
    prop_assert_eq!(&by_columns(LogDecoder::from_buf_read(buffered)), &want);
    let cursor = io::Cursor::new(bytes.to_vec());
    prop_assert_eq!(&by_columns(LogDecoder::from_buf_read(cursor)), &want);
    Ok(())
}

/// Piece lengths: mostly tiny (down to one byte), some around a block,
/// some Interrupted errors.
fn lens() -> impl Strategy<Value = Vec<usize>> {
    proptest::collection::vec(
        prop_oneof![3 => 1usize..8, 3 => 8usize..1000, 1 => Just(0usize)],
        1..8,
    )
}

/// Bytes with block magics among them, so that scans for the next block
/// find and miss them across piece boundaries.
fn magic_soup() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(
        (
            any::<bool>(),
            proptest::collection::vec(any::<u8>(), 0..600),
        ),
        0..10,
    )
    .prop_map(|chunks| {
        let mut bytes = Vec::new();
        for (magic, chunk) in chunks {
            if magic {
                bytes.extend_from_slice(b"IKLG\x01");
            }
            bytes.extend(chunk);
        }
        bytes
    })
}

/// `n` full blocks of node 3 with a record per ms from 65 000 ms.
fn clean_image(n: usize) -> (Vec<u8>, Vec<Record>) {
    let mut plans = Vec::new();
    let mut records = Vec::new();
    let mut t = 65_000u32;
    for sequence in 0..n as u32 {
        let anchor_ms = t;
        let block: Vec<Record> = (0..50)
            .map(|_| {
                t += 1;
                let v = (t % 1024) as u16;
                Record::High(ImuRecord {
                    gyro: [v, 2, 3],
                    acc: [4, v, 6],
                    timestamp_ms: t as u16,
                })
            })
            .collect();
        records.extend(block.iter().copied());
        plans.push(BlockPlan {
            node: 3,
            sequence,
            anchor_ms,
            records: block,
        });
    }
    (build(&plans), records)
}

#[test]
fn blocks_straddling_every_slice_decode_exactly() {
    // pieces of 100 and 7 bytes: almost every block straddles two or more
    let (image, records) = clean_image(40);
    for lens in [[100usize], [7], [511], [513], [1]] {
        let (blocks, account) = by_columns(LogDecoder::from_buf_read(Pieces::new(&image, &lens)));
        let got: Vec<Record> = flat(&blocks).iter().map(|r| r.record).collect();
        assert_eq!(got, records, "pieces of {lens:?}");
        for (k, r) in flat(&blocks).iter().enumerate() {
            assert_eq!(r.time_ms, 65_001 + k as u64);
        }
        assert!(account.issues.is_empty(), "{account:#?}");
        assert_eq!(account.bytes_read, image.len() as u64);
        assert_eq!(account.blocks_read, 40);
    }
}

#[test]
fn bytes_read_stays_within_a_block_of_the_decoder() {
    let (image, _) = clean_image(20);
    for lens in [100usize, 700, image.len()] {
        let mut dec = LogDecoder::from_buf_read(Pieces::new(&image, &[lens]));
        let mut blocks = 0;
        while let Some(end) = dec
            .next_columns()
            .expect("in-memory reads do not fail")
            .map(|b| b.offset() + BLOCK_LEN as u64)
        {
            let read = dec.account().bytes_read;
            assert!(
                (end..end + BLOCK_LEN as u64).contains(&read),
                "{read} for a block ending at {end}, pieces of {lens}"
            );
            blocks += 1;
        }
        assert_eq!(blocks, 20);
    }
}

#[test]
fn a_magic_split_at_any_byte_still_resynchronises() {
    // garbage, then two blocks: the scan for the first magic crosses a
    // slice boundary at every position from 1 to 600 bytes in
    let (blocks, records) = clean_image(2);
    let mut image = vec![0x5Au8; 333];
    image.extend_from_slice(&blocks);
    for split in 1..=600 {
        for rest in [1usize, 3, 4096] {
            let lens = [split, rest];
            let (got, account) = by_columns(LogDecoder::from_buf_read(Pieces::new(&image, &lens)));
            let got: Vec<Record> = flat(&got).iter().map(|r| r.record).collect();
            assert_eq!(got, records, "split at {split}, then {rest}");
            assert_eq!(account.issues.len(), 1);
            assert_eq!((account.issues[0].offset, account.issues[0].len), (0, 333));
            assert_eq!(
                account,
                by_blocks(LogDecoder::new(&image[..])).1,
                "split {split}"
            );
        }
    }
}

#[test]
fn a_read_error_is_returned_not_swallowed() {
    struct Failing<'a>(&'a [u8]);
    impl Read for Failing<'_> {
        fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
            unreachable!("read through fill_buf")
        }
    }
    impl BufRead for Failing<'_> {
        fn fill_buf(&mut self) -> io::Result<&[u8]> {
            if self.0.is_empty() {
                Err(io::Error::other("card removed"))
            } else {
                Ok(self.0)
            }
        }
        fn consume(&mut self, n: usize) {
            self.0 = &self.0[n..];
        }
    }
    let (image, _) = clean_image(3);
    let mut dec = LogDecoder::from_buf_read(Failing(&image[..2 * BLOCK_LEN + 100]));
    assert!(dec.next_columns().expect("first").is_some());
    assert!(dec.next_columns().expect("second").is_some());
    let err = dec.next_columns().err().expect("the error");
    assert_eq!(err.to_string(), "card removed");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_logs_decode_the_same_from_a_buf_read(
        plans in proptest::collection::vec(plan(), 0..12),
        lens in lens(),
        capacity in 1usize..1000,
    ) {
        assert_same_as_read_path(&build(&plans), &lens, capacity)?;
    }

    #[test]
    fn damaged_logs_decode_the_same_from_a_buf_read(
        plans in proptest::collection::vec(plan(), 1..10),
        damages in proptest::collection::vec(damage(), 1..6),
        lens in lens(),
        capacity in 1usize..1000,
    ) {
        let mut image = build(&plans);
        for d in &damages {
            apply(&mut image, d);
        }
        assert_same_as_read_path(&image, &lens, capacity)?;
    }

    #[test]
    fn arbitrary_bytes_decode_the_same_from_a_buf_read(
        bytes in magic_soup(),
        lens in lens(),
        capacity in 1usize..1000,
    ) {
        assert_same_as_read_path(&bytes, &lens, capacity)?;
    }
}
