//! Arbitrary bytes as an SD log image: the decoder must never panic, must
//! account for every byte, and its columnar fast path, over `Read` and
//! over `BufRead` (whole, and in small slices so that blocks and magic
//! scans straddle them), must deliver exactly what the record path does.
#![no_main]

use inkine_protocol::{BLOCK_LEN, LogAccount, LogDecoder, Source, TimedRecord, decode_all};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (records, account) = decode_all(data).expect("in-memory reads do not fail");
    let lost: u64 = account.issues.iter().filter(|i| !i.records_kept()).map(|i| i.len).sum();
    assert_eq!(
        account.blocks_read * BLOCK_LEN as u64 + lost + account.trailing_blank_bytes,
        data.len() as u64
    );
    assert_eq!(records.len() as u64, account.records_decoded);

    fn columnar<S: Source>(mut dec: LogDecoder<S>) -> (Vec<TimedRecord>, LogAccount) {
        let mut out = Vec::new();
        while let Some(block) = dec.next_columns().expect("in-memory reads do not fail") {
            out.extend(block.records());
        }
        (out, dec.finish().expect("in-memory reads do not fail"))
    }
    let want = (records, account);
    assert_eq!(columnar(LogDecoder::new(data)), want);
    assert_eq!(columnar(LogDecoder::from_buf_read(data)), want);
    // slices of 1 to 97 bytes, chosen by the input's length
    let capacity = 1 + data.len() % 97;
    let sliced = std::io::BufReader::with_capacity(capacity, data);
    assert_eq!(columnar(LogDecoder::from_buf_read(sliced)), want);
});
