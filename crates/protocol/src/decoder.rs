//! The streaming host decoder: a log image of any size in, records with
//! unwrapped node time out, and an exact account of every byte.
//!
//! The image is never held whole. Two ways in, one block state machine
//! (see [`crate::source`]):
//!
//! - [`LogDecoder::new`] over any [`std::io::Read`]: the image is copied in
//!   64 KiB chunks into the decoder's buffer and decoded from there.
//! - [`LogDecoder::from_buf_read`] over any [`std::io::BufRead`]: blocks are
//!   decoded straight out of the reader's own buffer, so an in-memory image
//!   (`&[u8]`, `Cursor<Vec<u8>>`) is never copied and a
//!   `BufReader<File>` costs only the kernel's copy. The faster way in
//!   wherever the source is, or can be, a `BufRead`.
//!
//! A sector that fails its checks costs only itself: the decoder records the
//! problem, scans forward for the next magic (at any byte offset, so images
//! with inserted or missing bytes resynchronise too) and carries on.
//!
//! Two ways out, with the same blocks, checks and account: record values
//! ([`LogDecoder::records`], [`LogDecoder::next_block`]), or, several times
//! faster, each block's records in columns ([`LogDecoder::next_columns`]).
//!
//! Memory does not grow with the image: a run of blank sectors is held as
//! one range, and a long stretch without any valid block (by default
//! [`DEFAULT_MAX_BYTES_WITHOUT_BLOCK`], 64 MiB; see
//! [`LogDecoder::max_bytes_without_block`]) ends the decoding, with the
//! reason in [`LogAccount::stopped`]. A node writes its blocks to
//! consecutive sectors (the sequence number is the sector index), so such a
//! stretch is the unused rest of a raw card dump, or not a log at all
//! (`/dev/zero`, `/dev/urandom`), never a gap inside a log.

use crate::block::{
    BLOCK_LEN, BlockError, BlockHeader, MAGIC, RecordCursor, check_sector, is_blank, parse_block,
};
use crate::columns::BlockColumns;
use crate::record::{Record, RecordKind};
use crate::source::{BufSource, ReadSource, Source};
use crate::time::unwrap_near;
use std::collections::BTreeMap;
use std::fmt;
use std::io::{self, BufRead, Read};

/// How many consecutive bytes without a delivered block (blank, damaged,
/// not a block, or duplicates) the decoder reads before it stops: 64 MiB,
/// 131 072 sectors. The firmware writes a session's blocks to consecutive
/// sectors and never skips one, so real logs have no such gap; a raw dump of
/// a card's unused space, or an endless source, does.
pub const DEFAULT_MAX_BYTES_WITHOUT_BLOCK: u64 = 64 << 20;

/// A record with the node that logged it and its unwrapped node time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TimedRecord {
    /// Node id from the block header.
    pub node: u8,
    /// Node time in ms since the node's counter started, unwrapped.
    pub time_ms: u64,
    /// The record.
    pub record: Record,
}

/// What was wrong with a region of the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BlockProblem {
    /// Not starting with the block magic.
    BadMagic,
    /// CRC mismatch: a flipped bit or a torn write.
    BadCrc,
    /// CRC-valid but its record count exceeds the payload.
    BadLayout,
    /// A block format version this decoder cannot read.
    UnsupportedVersion(u8),
    /// The image ends inside a block.
    Truncated,
    /// An erased (all 0x00 or 0xFF) sector between valid blocks.
    Blank,
    /// A block whose node and sequence number were already seen; dropped.
    Duplicate,
    /// A valid block older than one already read (its records are kept).
    OutOfSequence,
}

impl BlockProblem {
    fn from_error(e: BlockError) -> Self {
        match e {
            BlockError::Blank => Self::Blank,
            BlockError::BadMagic => Self::BadMagic,
            BlockError::BadCrc => Self::BadCrc,
            BlockError::UnsupportedVersion(v) => Self::UnsupportedVersion(v),
            BlockError::BadLayout => Self::BadLayout,
        }
    }

    /// Whether the region held bytes that are neither a valid block nor
    /// blank space.
    pub fn is_garbage(&self) -> bool {
        match self {
            Self::BadMagic
            | Self::BadCrc
            | Self::BadLayout
            | Self::UnsupportedVersion(_)
            | Self::Truncated => true,
            Self::Blank | Self::Duplicate | Self::OutOfSequence => false,
        }
    }

    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::BadMagic => "bad magic",
            Self::BadCrc => "bad CRC",
            Self::BadLayout => "bad layout",
            Self::UnsupportedVersion(_) => "unsupported version",
            Self::Truncated => "truncated",
            Self::Blank => "blank",
            Self::Duplicate => "duplicate",
            Self::OutOfSequence => "out of sequence",
        }
    }
}

/// One damaged, dropped or misplaced region of the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BlockIssue {
    /// Byte offset of the region in the image.
    pub offset: u64,
    /// Length of the region in bytes.
    pub len: u64,
    /// The node, where the header could be trusted.
    pub node: Option<u8>,
    /// The block sequence number, where the header could be trusted.
    pub sequence: Option<u32>,
    /// What was wrong.
    pub problem: BlockProblem,
}

impl BlockIssue {
    /// Whether the region's records were still delivered.
    pub fn records_kept(&self) -> bool {
        self.problem == BlockProblem::OutOfSequence
    }

    /// The region's size in blocks (at least one).
    pub fn blocks(&self) -> u64 {
        self.len.div_ceil(BLOCK_LEN as u64).max(1)
    }
}

/// What one node's blocks held.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NodeAccount {
    /// Valid blocks delivered.
    pub blocks: u64,
    /// Records delivered, by [`RecordKind`] code.
    pub records_by_kind: [u64; 4],
    /// Earliest record time, ms node time.
    pub first_time_ms: Option<u64>,
    /// Latest record time, ms node time.
    pub last_time_ms: Option<u64>,
    /// Lowest block sequence number seen.
    pub first_sequence: Option<u32>,
    /// Highest block sequence number seen.
    pub last_sequence: Option<u32>,
    /// Sequence numbers between first and last that never arrived intact.
    pub missing_sequences: u64,
    /// Records the node itself reported lost (sum of its loss meta records).
    pub records_lost_on_node: u64,
}

impl NodeAccount {
    /// Records delivered of one kind.
    pub fn records(&self, kind: RecordKind) -> u64 {
        self.records_by_kind[kind as usize]
    }

    /// All records delivered.
    pub fn total_records(&self) -> u64 {
        self.records_by_kind.iter().sum()
    }
}

/// Why the decoder stopped before the end of its source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Stopped {
    /// Where the stretch without a valid block began: just past the last
    /// delivered block, or 0.
    pub from_offset: u64,
    /// Byte offset where reading stopped; nothing from here on was decoded.
    pub offset: u64,
    /// The limit that was reached ([`LogDecoder::max_bytes_without_block`]).
    pub limit_bytes: u64,
    /// Of the bytes since the last delivered block, those in blank sectors
    /// (the rest were damaged, not blocks, or duplicates).
    pub blank_bytes: u64,
}

impl fmt::Display for Stopped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let run = self.offset - self.from_offset;
        let what = if self.blank_bytes >= run {
            "blank space"
        } else if self.blank_bytes == 0 {
            "undecodable data"
        } else {
            "blank space and undecodable data"
        };
        write!(
            f,
            "stopped reading at byte {}: {run} bytes of {what} since byte {} without a valid \
             block (the limit is {} MiB); the rest of the source was not read",
            self.offset,
            self.from_offset,
            self.limit_bytes as f64 / f64::from(1u32 << 20)
        )
    }
}

/// The decoder's account of an image: every byte is in a delivered block,
/// in an issue, or in trailing blank space (up to [`LogAccount::stopped`],
/// where the decoder stopped early).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LogAccount {
    /// Bytes read from the image.
    pub bytes_read: u64,
    /// Valid blocks delivered (including out-of-sequence ones).
    pub blocks_read: u64,
    /// Records delivered.
    pub records_decoded: u64,
    /// Every problem region, in image order.
    pub issues: Vec<BlockIssue>,
    /// Blank sectors after the last valid block (unused card space, not a loss).
    pub trailing_blank_bytes: u64,
    /// Per node.
    pub nodes: BTreeMap<u8, NodeAccount>,
    /// Set when the decoder gave up before the end of its source, after too
    /// long a stretch without a valid block; [`LogAccount::bytes_read`] then
    /// counts the bytes decoded, not those read ahead.
    pub stopped: Option<Stopped>,
}

impl LogAccount {
    /// Blocks lost: the sequence numbers missing between each node's first
    /// and last block (the sum of [`NodeAccount::missing_sequences`]), so
    /// one per block whatever happened to it. Counting damaged regions
    /// instead would count duplicates and data that was never a block, and
    /// undercount torn blocks whose regions merge. A block lost before a
    /// node's first or after its last surviving block leaves no trace in
    /// the numbers; its sector is in [`LogAccount::blocks_garbage`].
    /// Complete once the decoder has returned `None`.
    pub fn blocks_lost(&self) -> u64 {
        self.nodes.values().map(|n| n.missing_sequences).sum()
    }

    /// Valid blocks dropped as second copies of a block already delivered:
    /// no records lost.
    pub fn blocks_duplicate(&self) -> u64 {
        self.issues
            .iter()
            .filter(|i| i.problem == BlockProblem::Duplicate)
            .map(BlockIssue::blocks)
            .sum()
    }

    /// Bytes that were not a valid block and not blank: damaged blocks,
    /// torn writes, foreign data, a truncated tail.
    pub fn bytes_garbage(&self) -> u64 {
        self.issues
            .iter()
            .filter(|i| i.problem.is_garbage())
            .map(|i| i.len)
            .sum()
    }

    /// [`LogAccount::bytes_garbage`] in sectors, each region rounded up: a
    /// size, not a count of blocks lost (see [`LogAccount::blocks_lost`]).
    pub fn blocks_garbage(&self) -> u64 {
        self.issues
            .iter()
            .filter(|i| i.problem.is_garbage())
            .map(BlockIssue::blocks)
            .sum()
    }

    /// Sectors not delivered, per problem (each region rounded up to whole
    /// sectors): where the damage is, not how many blocks were lost.
    pub fn lost_by_problem(&self) -> BTreeMap<BlockProblem, u64> {
        let mut out = BTreeMap::new();
        for i in self.issues.iter().filter(|i| !i.records_kept()) {
            *out.entry(i.problem).or_insert(0) += i.blocks();
        }
        out
    }
}

/// Sequence numbers seen, as disjoint inclusive ranges.
#[derive(Debug, Clone, Default)]
struct SeqSet {
    ranges: BTreeMap<u32, u32>,
}

impl SeqSet {
    fn contains(&self, s: u32) -> bool {
        self.ranges
            .range(..=s)
            .next_back()
            .is_some_and(|(_, &end)| end >= s)
    }

    /// Inserts; false if already present.
    fn insert(&mut self, s: u32) -> bool {
        // the common case: the next block of a growing run
        if let Some(mut last) = self.ranges.last_entry()
            && last.get().checked_add(1) == Some(s)
        {
            *last.get_mut() = s;
            return true;
        }
        if self.contains(s) {
            return false;
        }
        let mut start = s;
        let mut end = s;
        if let Some((&ps, &pe)) = self.ranges.range(..s).next_back()
            && pe.checked_add(1) == Some(s)
        {
            start = ps;
        }
        if let Some(next) = s.checked_add(1)
            && let Some(ne) = self.ranges.remove(&next)
        {
            end = ne;
        }
        self.ranges.insert(start, end);
        true
    }

    fn count(&self) -> u64 {
        self.ranges
            .iter()
            .map(|(&s, &e)| u64::from(e - s) + 1)
            .sum()
    }
}

#[derive(Debug, Default)]
struct NodeState {
    seen: SeqSet,
    max_sequence: Option<u32>,
    last_anchor_ms: Option<u64>,
}

/// Streams records out of a log image. See the module docs.
///
/// `S` is where the bytes come from: a [`ReadSource`] for a decoder made
/// with [`LogDecoder::new`], a [`BufSource`] for one made with
/// [`LogDecoder::from_buf_read`]. Both decode alike.
pub struct LogDecoder<S> {
    source: S,
    offset: u64,
    /// Per node id, indexed by it: one array index per block instead of a
    /// map search.
    nodes: Box<[NodeState; 256]>,
    account: LogAccount,
    /// The blank sectors since the last non-blank one, as one range
    /// (offset, length): a blank run costs the same memory however long.
    pending_blank: Option<(u64, u64)>,
    /// The offset just past the last delivered block (0 before the first).
    last_delivered_end: u64,
    /// Blank bytes since the last delivered block, for [`Stopped`].
    blank_since_delivered: u64,
    max_bytes_without_block: u64,
    current: Option<CurrentBlock>,
    columns: Box<BlockColumns>,
    columns_place: BlockPlace,
    finished: bool,
}

/// Where a delivered block sits and what time it starts at.
#[derive(Debug, Clone, Copy)]
struct BlockPlace {
    header: BlockHeader,
    offset: u64,
    anchor_ms: u64,
}

/// What a checked block holds, however it was decoded.
struct Checked {
    header: BlockHeader,
    anchor_ms: u64,
    by_kind: [u64; 4],
    lost_on_node: u64,
    span: Option<(u64, u64)>,
}

/// How the next block is to be decoded.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Output {
    /// Checked, its records decoded later from a copy of the sector.
    Records,
    /// Decoded into the decoder's columns while its layout is checked.
    Columns,
}

/// The last delivered block, copied out of the read buffer so that it stays
/// valid while the buffer refills.
struct CurrentBlock {
    header: BlockHeader,
    offset: u64,
    anchor_ms: u64,
    sector: [u8; BLOCK_LEN],
}

impl CurrentBlock {
    #[inline]
    fn timed(&self, record: Record) -> TimedRecord {
        TimedRecord {
            node: self.header.node_id,
            time_ms: unwrap_near(self.anchor_ms, u64::from(record.timestamp_ms()), 16),
            record,
        }
    }
}

/// One delivered block, its records already in columns.
#[derive(Clone, Copy)]
pub struct ColumnBlock<'a> {
    place: BlockPlace,
    columns: &'a BlockColumns,
}

impl<'a> ColumnBlock<'a> {
    /// Its header.
    pub fn header(&self) -> &BlockHeader {
        &self.place.header
    }

    /// Byte offset in the image.
    pub fn offset(&self) -> u64 {
        self.place.offset
    }

    /// The node's full time (ms) when the block was opened, unwrapped.
    pub fn anchor_ms(&self) -> u64 {
        self.place.anchor_ms
    }

    /// Its records by kind, each with its unwrapped node time.
    pub fn columns(&self) -> &'a BlockColumns {
        self.columns
    }

    /// Its records in log order, as [`DecodedBlock::records`] yields them.
    pub fn records(&self) -> impl ExactSizeIterator<Item = TimedRecord> + 'a {
        let node = self.place.header.node_id;
        self.columns
            .records()
            .map(move |(time_ms, record)| TimedRecord {
                node,
                time_ms,
                record,
            })
    }
}

/// One delivered block; its records decode as they are iterated.
#[derive(Clone, Copy)]
pub struct DecodedBlock<'a> {
    block: &'a CurrentBlock,
}

impl<'a> DecodedBlock<'a> {
    /// Its header.
    pub fn header(&self) -> &'a BlockHeader {
        &self.block.header
    }

    /// Byte offset in the image.
    pub fn offset(&self) -> u64 {
        self.block.offset
    }

    /// The node's full time (ms) when the block was opened, unwrapped.
    pub fn anchor_ms(&self) -> u64 {
        self.block.anchor_ms
    }

    /// Its records, with unwrapped node time.
    pub fn records(&self) -> impl ExactSizeIterator<Item = TimedRecord> + 'a {
        let block = self.block;
        BlockRecordsOf {
            sector: &block.sector,
            cursor: RecordCursor::new(block.header.record_count),
        }
        .map(move |r| block.timed(r))
    }
}

/// The records of a sector the decoder holds.
struct BlockRecordsOf<'a> {
    sector: &'a [u8; BLOCK_LEN],
    cursor: RecordCursor,
}

impl Iterator for BlockRecordsOf<'_> {
    type Item = Record;

    #[inline]
    fn next(&mut self) -> Option<Record> {
        self.cursor.next(self.sector)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.cursor.left(), Some(self.cursor.left()))
    }
}

impl ExactSizeIterator for BlockRecordsOf<'_> {}

impl<R: Read> LogDecoder<ReadSource<R>> {
    /// A decoder over any reader; wrap files in nothing, it reads in large
    /// chunks (64 KiB) into its own buffer.
    pub fn new(reader: R) -> Self {
        Self::with_source(ReadSource::new(reader))
    }
}

impl<B: BufRead> LogDecoder<BufSource<B>> {
    /// A decoder that parses blocks straight out of the reader's own buffer:
    /// no copy for `&[u8]` or a `Cursor<Vec<u8>>`, and only the kernel's
    /// for a `BufReader<File>` (give it a large capacity, e.g. 256 KiB).
    /// The same blocks, records, times and account as [`LogDecoder::new`];
    /// only [`LogAccount::bytes_read`] differs before the end: it counts the
    /// bytes consumed from the reader (less than a block past the decoder),
    /// not whole 64 KiB chunks read ahead.
    pub fn from_buf_read(reader: B) -> Self {
        Self::with_source(BufSource::new(reader))
    }
}

impl<S: Source> LogDecoder<S> {
    fn with_source(source: S) -> Self {
        Self {
            source,
            offset: 0,
            nodes: Box::new(std::array::from_fn(|_| NodeState::default())),
            account: LogAccount::default(),
            pending_blank: None,
            last_delivered_end: 0,
            blank_since_delivered: 0,
            max_bytes_without_block: DEFAULT_MAX_BYTES_WITHOUT_BLOCK,
            current: None,
            columns: Box::default(),
            columns_place: BlockPlace {
                header: BlockHeader {
                    version: 0,
                    node_id: 0,
                    sequence: 0,
                    anchor_time_ms: 0,
                    record_count: 0,
                },
                offset: 0,
                anchor_ms: 0,
            },
            finished: false,
        }
    }

    /// Stops decoding once `bytes` consecutive bytes have gone by without a
    /// delivered block (default [`DEFAULT_MAX_BYTES_WITHOUT_BLOCK`]), unless
    /// the source ends there; the account then says so in
    /// [`LogAccount::stopped`]. A gap between blocks must be shorter. `u64::MAX` reads to the end,
    /// however long (not for endless sources such as `/dev/zero`).
    pub fn max_bytes_without_block(mut self, bytes: u64) -> Self {
        self.max_bytes_without_block = bytes;
        self
    }

    /// The account so far (complete once the decoder returned `None`).
    pub fn account(&self) -> &LogAccount {
        &self.account
    }

    /// Decodes to the end and returns the account.
    pub fn finish(mut self) -> io::Result<LogAccount> {
        while self.advance(Output::Columns)? {}
        Ok(self.account)
    }

    /// An iterator over all records; I/O errors end it with an `Err`.
    pub fn records(&mut self) -> Records<'_, S> {
        // records of a block already handed out by next_block are not repeated
        Records {
            decoder: self,
            cursor: RecordCursor::exhausted(),
        }
    }

    /// The next valid block, or `None` at the end of the image.
    pub fn next_block(&mut self) -> io::Result<Option<DecodedBlock<'_>>> {
        if !self.advance(Output::Records)? {
            return Ok(None);
        }
        Ok(self.current.as_ref().map(|block| DecodedBlock { block }))
    }

    /// The next valid block with its records decoded into columns, or
    /// `None` at the end of the image. The fast path: the same blocks,
    /// records, times and account as [`LogDecoder::next_block`], without a
    /// [`Record`] value per record.
    pub fn next_columns(&mut self) -> io::Result<Option<ColumnBlock<'_>>> {
        if !self.advance(Output::Columns)? {
            return Ok(None);
        }
        Ok(Some(ColumnBlock {
            place: self.columns_place,
            columns: &self.columns,
        }))
    }

    fn consume(&mut self, n: usize) {
        self.source.consume(n);
        self.offset += n as u64;
    }

    fn add_issue(&mut self, issue: BlockIssue) {
        if let Some(last) = self.account.issues.last_mut()
            && last.problem == issue.problem
            && last.offset + last.len == issue.offset
            && last.node.is_none()
            && issue.node.is_none()
        {
            last.len += issue.len;
            return;
        }
        self.account.issues.push(issue);
    }

    /// Blank sectors followed by a valid block were inside the log: lost.
    fn flush_blanks(&mut self) {
        if let Some((offset, len)) = self.pending_blank.take() {
            self.add_issue(BlockIssue {
                offset,
                len,
                node: None,
                sequence: None,
                problem: BlockProblem::Blank,
            });
        }
    }

    /// One more blank sector at the current offset.
    fn add_blank(&mut self) {
        let sector = BLOCK_LEN as u64;
        match &mut self.pending_blank {
            // every non-blank sector flushes the run, so it is contiguous
            Some((_, len)) => *len += sector,
            None => self.pending_blank = Some((self.offset, sector)),
        }
        self.blank_since_delivered += sector;
    }

    /// Bytes the decoder may still skip before it gives up.
    fn budget(&self) -> u64 {
        let run = self.offset - self.last_delivered_end;
        self.max_bytes_without_block.saturating_sub(run)
    }

    /// Skips a bad region up to the next magic, or until the budget is
    /// spent (so that an endless source of garbage ends); returns bytes
    /// skipped. Capped exactly, so that every source stops at the same byte.
    fn resync(&mut self) -> io::Result<u64> {
        self.consume(1);
        let mut skipped = 1u64;
        loop {
            let left = self.budget();
            if left == 0 {
                return Ok(skipped);
            }
            let hay = self.source.window(MAGIC.len())?;
            if let Some(i) = hay.windows(MAGIC.len()).position(|w| w == MAGIC) {
                self.consume(i);
                return Ok(skipped + i as u64);
            }
            if hay.len() < MAGIC.len() {
                // the end of the image
                let n = hay.len();
                self.consume(n);
                return Ok(skipped + n as u64);
            }
            // a magic may start in the last bytes and end in the next window
            let n =
                (hay.len() - (MAGIC.len() - 1)).min(usize::try_from(left).unwrap_or(usize::MAX));
            self.consume(n);
            skipped += n as u64;
        }
    }

    fn end_of_image(&mut self) {
        self.account.bytes_read = self.source.bytes_read();
        if self.finished {
            return;
        }
        self.finished = true;
        if let Some((_, len)) = self.pending_blank.take() {
            self.account.trailing_blank_bytes += len;
        }
        for (node, acc) in &mut self.account.nodes {
            let state = &self.nodes[usize::from(*node)];
            if let (Some(first), Some(last)) = (acc.first_sequence, acc.last_sequence) {
                acc.missing_sequences = u64::from(last - first) + 1 - state.seen.count();
            }
        }
    }

    /// Gives up: too long without a block. What was pending is trailing.
    fn stop(&mut self) {
        self.account.stopped = Some(Stopped {
            from_offset: self.last_delivered_end,
            offset: self.offset,
            limit_bytes: self.max_bytes_without_block,
            blank_bytes: self.blank_since_delivered,
        });
        self.end_of_image();
        // the source read ahead; the account covers what was decoded
        self.account.bytes_read = self.offset;
    }

    /// Moves to the next valid block; false at the end of the image.
    fn advance(&mut self, output: Output) -> io::Result<bool> {
        if self.account.stopped.is_some() {
            return Ok(false);
        }
        loop {
            // stop only where there is more to read: an image that ends
            // exactly at the limit is complete
            if self.budget() == 0 && !self.source.window(BLOCK_LEN)?.is_empty() {
                self.stop();
                return Ok(false);
            }
            let window = self.source.window(BLOCK_LEN)?;
            let Some(sector) = window.first_chunk::<BLOCK_LEN>() else {
                let avail = window.len();
                if avail == 0 {
                    self.end_of_image();
                    return Ok(false);
                }
                if is_blank(window) {
                    // the image ends in erased space: nothing to lose there
                    self.account.trailing_blank_bytes += avail as u64;
                } else {
                    self.flush_blanks();
                    self.add_issue(BlockIssue {
                        offset: self.offset,
                        len: avail as u64,
                        node: None,
                        sequence: None,
                        problem: BlockProblem::Truncated,
                    });
                }
                self.consume(avail);
                continue;
            };
            let nodes = &self.nodes;
            // a block's anchor unwraps near the last one its node delivered
            let anchor_of = |header: &BlockHeader| {
                let anchor = u64::from(header.anchor_time_ms);
                let state = &nodes[usize::from(header.node_id)];
                let reference = state.last_anchor_ms.unwrap_or(anchor);
                unwrap_near(reference, anchor, 32)
            };
            let checked = match output {
                Output::Records => parse_block(sector).map(|view| {
                    let header = view.header;
                    let anchor_ms = anchor_of(&header);
                    let summary = *view.summary();
                    let span = view.first_and_last().map(|(first, last)| {
                        let t = |r: Record| unwrap_near(anchor_ms, u64::from(r.timestamp_ms()), 16);
                        (t(first), t(last))
                    });
                    Checked {
                        header,
                        anchor_ms,
                        by_kind: summary.by_kind.map(u64::from),
                        lost_on_node: summary.lost_on_node,
                        span,
                    }
                }),
                Output::Columns => check_sector(sector).and_then(|header| {
                    let anchor_ms = anchor_of(&header);
                    let columns = &mut *self.columns;
                    columns.fill(sector, header.record_count, anchor_ms)?;
                    Ok(Checked {
                        header,
                        anchor_ms,
                        by_kind: columns.count_by_kind().map(|n| n as u64),
                        lost_on_node: columns.lost_on_node(),
                        span: columns.time_span_ms(),
                    })
                }),
            };
            match checked {
                Ok(checked) => {
                    let header = checked.header;
                    let state = &mut self.nodes[usize::from(header.node_id)];
                    if !state.seen.insert(header.sequence) {
                        let issue = BlockIssue {
                            offset: self.offset,
                            len: BLOCK_LEN as u64,
                            node: Some(header.node_id),
                            sequence: Some(header.sequence),
                            problem: BlockProblem::Duplicate,
                        };
                        self.flush_blanks();
                        self.add_issue(issue);
                        self.consume(BLOCK_LEN);
                        continue;
                    }
                    let late = state.max_sequence.is_some_and(|m| header.sequence < m);
                    if !late {
                        state.max_sequence = Some(header.sequence);
                        state.last_anchor_ms = Some(checked.anchor_ms);
                    }
                    let place = BlockPlace {
                        header,
                        offset: self.offset,
                        anchor_ms: checked.anchor_ms,
                    };
                    match output {
                        Output::Records => {
                            self.current = Some(CurrentBlock {
                                header,
                                offset: self.offset,
                                anchor_ms: checked.anchor_ms,
                                sector: *sector,
                            });
                        }
                        Output::Columns => self.columns_place = place,
                    }
                    self.flush_blanks();
                    if late {
                        self.add_issue(BlockIssue {
                            offset: self.offset,
                            len: BLOCK_LEN as u64,
                            node: Some(header.node_id),
                            sequence: Some(header.sequence),
                            problem: BlockProblem::OutOfSequence,
                        });
                    }
                    let acc = self.account.nodes.entry(header.node_id).or_default();
                    add_block(acc, &checked);
                    self.account.blocks_read += 1;
                    self.account.records_decoded += u64::from(header.record_count);
                    self.consume(BLOCK_LEN);
                    self.last_delivered_end = self.offset;
                    self.blank_since_delivered = 0;
                    self.account.bytes_read = self.source.bytes_read();
                    return Ok(true);
                }
                Err(BlockError::Blank) => {
                    self.add_blank();
                    self.consume(BLOCK_LEN);
                }
                Err(e) => {
                    self.flush_blanks();
                    let offset = self.offset;
                    let len = self.resync()?;
                    self.add_issue(BlockIssue {
                        offset,
                        len,
                        node: None,
                        sequence: None,
                        problem: BlockProblem::from_error(e),
                    });
                }
            }
        }
    }
}

/// Adds one delivered block to its node's account.
fn add_block(acc: &mut NodeAccount, checked: &Checked) {
    let sequence = checked.header.sequence;
    acc.blocks += 1;
    for (a, b) in acc.records_by_kind.iter_mut().zip(checked.by_kind) {
        *a += b;
    }
    acc.records_lost_on_node += checked.lost_on_node;
    acc.first_sequence = Some(acc.first_sequence.map_or(sequence, |s| s.min(sequence)));
    acc.last_sequence = Some(acc.last_sequence.map_or(sequence, |s| s.max(sequence)));
    if let Some((first, last)) = checked.span {
        acc.first_time_ms = Some(acc.first_time_ms.map_or(first, |t| t.min(first)));
        acc.last_time_ms = Some(acc.last_time_ms.map_or(last, |t| t.max(last)));
    }
}

/// Iterator over every record of an image; see [`LogDecoder::records`].
pub struct Records<'a, S> {
    decoder: &'a mut LogDecoder<S>,
    cursor: RecordCursor,
}

impl<S: Source> Iterator for Records<'_, S> {
    type Item = io::Result<TimedRecord>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(block) = &self.decoder.current
                && let Some(r) = self.cursor.next(&block.sector)
            {
                return Some(Ok(block.timed(r)));
            }
            if self.decoder.finished {
                return None;
            }
            match self.decoder.advance(Output::Records) {
                Ok(true) => {
                    let count = self
                        .decoder
                        .current
                        .as_ref()
                        .map_or(0, |b| b.header.record_count);
                    self.cursor = RecordCursor::new(count);
                }
                Ok(false) => return None,
                Err(e) => {
                    self.decoder.finished = true;
                    return Some(Err(e));
                }
            }
        }
    }
}

/// Decodes a whole image into memory: its records and the account.
pub fn decode_all<R: Read>(reader: R) -> io::Result<(Vec<TimedRecord>, LogAccount)> {
    let mut dec = LogDecoder::new(reader);
    let mut out = Vec::new();
    while let Some(block) = dec.next_block()? {
        out.extend(block.records());
    }
    Ok((out, dec.finish()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seq_set_merges_ranges() {
        let mut s = SeqSet::default();
        for x in [5, 7, 6, 1, 2, 9] {
            assert!(s.insert(x));
        }
        assert!(!s.insert(6));
        assert_eq!(s.count(), 6);
        assert_eq!(s.ranges.len(), 3);
        assert!(s.insert(u32::MAX));
        assert!(s.contains(u32::MAX));
    }

    /// Zeros, then a read error: the decoder stops with its state as it was.
    struct ZerosThenError(usize);

    impl Read for ZerosThenError {
        fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            if self.0 == 0 {
                return Err(io::Error::other("the end of the test"));
            }
            let n = buf.len().min(self.0);
            buf[..n].fill(0);
            self.0 -= n;
            Ok(n)
        }
    }

    #[test]
    fn a_blank_run_is_one_range_however_long() {
        let sectors = 3000u64;
        let len = sectors * BLOCK_LEN as u64;
        let mut dec = LogDecoder::new(ZerosThenError(len as usize));
        assert!(dec.next_block().is_err());
        // (the chunk the error cut short is not decoded)
        assert!(dec.offset > len / 2, "{}", dec.offset);
        // constant memory for the run: one (offset, length) pair
        assert_eq!(dec.pending_blank, Some((0, dec.offset)));
        assert_eq!(dec.blank_since_delivered, dec.offset);
        assert!(dec.account.issues.is_empty());
    }
}
