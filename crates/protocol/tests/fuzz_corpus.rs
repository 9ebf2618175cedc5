//! Every file of the fuzz seed corpus (`fuzz/seeds/`) through the checks
//! the fuzz targets make, so that `cargo test` on stable exercises the
//! corpus too, and a seed that starts failing is caught without nightly.

use inkine_protocol::{
    BLOCK_LEN, Frame, LogAccount, LogDecoder, MAX_FRAME_LEN, Source, TimedRecord, decode_all,
};
use std::path::PathBuf;

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/seeds")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p, bytes)
        })
        .collect()
}

fn columnar<S: Source>(mut dec: LogDecoder<S>) -> (Vec<TimedRecord>, LogAccount) {
    let mut out = Vec::new();
    while let Some(block) = dec.next_columns().expect("in-memory reads do not fail") {
        out.extend(block.records());
    }
    (out, dec.finish().expect("in-memory reads do not fail"))
}

/// The checks of `fuzz/fuzz_targets/decode_image.rs`.
fn check_image(data: &[u8]) -> LogAccount {
    let (records, account) = decode_all(data).expect("in-memory reads do not fail");
    let lost: u64 = account
        .issues
        .iter()
        .filter(|i| !i.records_kept())
        .map(|i| i.len)
        .sum();
    assert_eq!(
        account.blocks_read * BLOCK_LEN as u64 + lost + account.trailing_blank_bytes,
        data.len() as u64
    );
    assert_eq!(records.len() as u64, account.records_decoded);
    let want = (records, account);
    assert_eq!(columnar(LogDecoder::new(data)), want);
    assert_eq!(columnar(LogDecoder::from_buf_read(data)), want);
    let capacity = 1 + data.len() % 97;
    let sliced = std::io::BufReader::with_capacity(capacity, data);
    assert_eq!(columnar(LogDecoder::from_buf_read(sliced)), want);
    want.1
}

#[test]
fn every_image_seed_decodes_and_is_accounted_for() {
    let seeds = corpus("decode_image");
    assert!(seeds.len() >= 5, "the seed corpus is missing");
    for (path, data) in &seeds {
        let account = check_image(data);
        // seeds are real cards: each one has blocks for the fuzzer to damage
        assert!(account.blocks_read >= 10, "{}: {account:?}", path.display());
        let name = path.file_name().unwrap().to_string_lossy();
        let clean = !name.contains('-') || name.ends_with("-start") || name.ends_with("-middle");
        assert_eq!(account.issues.is_empty(), clean, "{name}: {account:?}");
    }
}

#[test]
fn every_frame_seed_decodes_and_re_encodes() {
    let seeds = corpus("decode_frame");
    assert!(!seeds.is_empty(), "the seed corpus is missing");
    for (path, data) in &seeds {
        let frame = Frame::decode(data).unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = frame.encode(&mut buf);
        assert_eq!(&buf[..n], &data[..], "{}", path.display());
    }
}
