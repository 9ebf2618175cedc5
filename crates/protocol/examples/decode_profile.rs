//! One decode of a synthetic image, for instruction counts under callgrind:
//!
//! ```text
//! cargo build --release -p inkine-protocol --example decode_profile
//! valgrind --tool=callgrind --collect-atstart=no \
//!     --toggle-collect='decode_profile::run' target/release/examples/decode_profile columns 16
//! ```
//!
//! Arguments: `columns`, `bufread` (columns straight out of the image,
//! `LogDecoder::from_buf_read`), `summed` (columns, every field read back),
//! `records` or `read` (only the reads the decoder makes: its floor), the image size in MiB (default 16) and
//! how many times to decode it (default 1). Prints the bytes decoded, so
//! instructions per byte is a division; on a loaded machine, the process's
//! CPU time (`perf stat`, `time`) with 0 and with N passes gives the
//! throughput per CPU-second.

#[path = "../benches/support/mod.rs"]
mod support;

use std::hint::black_box;

#[inline(never)]
fn run(mode: &str, image: &[u8]) -> u64 {
    match mode {
        "records" => support::decode_records(image),
        "summed" => support::decode_columns_summed(image),
        "read" => support::read_only(image),
        "bufread" => support::decode_columns_bufread(image),
        _ => support::decode_columns(image),
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_default();
    let mib: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(16);
    let passes: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let image = support::synthetic_image(mib << 20);
    let start = std::time::Instant::now();
    let mut sum = 0u64;
    for _ in 0..passes {
        sum = sum.wrapping_add(run(&mode, black_box(&image)));
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{} bytes x {passes}, {:.0} MB/s wall, checksum {sum}",
        image.len(),
        (image.len() * passes) as f64 / secs / 1e6
    );
}
