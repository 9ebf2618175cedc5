//! Arbitrary bytes as an SD log image: the decoder must never panic, and
//! must account for every byte.
#![no_main]

use inkine_protocol::{BLOCK_LEN, decode_all};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (records, account) = decode_all(data).expect("in-memory reads do not fail");
    let lost: u64 = account.issues.iter().filter(|i| !i.records_kept()).map(|i| i.len).sum();
    assert_eq!(
        account.blocks_read * BLOCK_LEN as u64 + lost + account.trailing_blank_bytes,
        data.len() as u64
    );
    assert_eq!(records.len() as u64, account.records_decoded);
});
