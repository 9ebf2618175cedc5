//! Arbitrary bytes as an SD log image: the decoder must never panic, must
//! account for every byte, and its columnar fast path must deliver exactly
//! what the record path does.
#![no_main]

use inkine_protocol::{BLOCK_LEN, LogDecoder, decode_all};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (records, account) = decode_all(data).expect("in-memory reads do not fail");
    let lost: u64 = account.issues.iter().filter(|i| !i.records_kept()).map(|i| i.len).sum();
    assert_eq!(
        account.blocks_read * BLOCK_LEN as u64 + lost + account.trailing_blank_bytes,
        data.len() as u64
    );
    assert_eq!(records.len() as u64, account.records_decoded);

    let mut dec = LogDecoder::new(data);
    let mut columnar = Vec::new();
    while let Some(block) = dec.next_columns().expect("in-memory reads do not fail") {
        columnar.extend(block.records());
    }
    assert_eq!(columnar, records);
    assert_eq!(dec.finish().expect("in-memory reads do not fail"), account);
});
