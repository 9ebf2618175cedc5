//! Decode throughput: a synthetic 64 MiB image of high-range, low-range,
//! compass and meta records (see `support`), decoded with CRC checks
//! through the streaming decoder, once into record values and once into
//! columns, both over `std::io::Read` (the image copied into the decoder's
//! buffer), and into columns once more straight out of the image
//! (`LogDecoder::from_buf_read`, no copy). Reported as bytes of image per
//! second.

mod support;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use support::{decode_columns, decode_columns_bufread, decode_records, synthetic_image};

fn decode(c: &mut Criterion) {
    let image = synthetic_image(64 << 20);
    let mut g = c.benchmark_group("decode");
    g.throughput(Throughput::Bytes(image.len() as u64));
    g.sample_size(10);
    g.bench_function("stream_64MiB", |b| {
        b.iter(|| black_box(decode_records(black_box(&image[..]))))
    });
    g.bench_function("columns_64MiB", |b| {
        b.iter(|| black_box(decode_columns(black_box(&image[..]))))
    });
    g.bench_function("columns_bufread_64MiB", |b| {
        b.iter(|| black_box(decode_columns_bufread(black_box(&image[..]))))
    });
    g.finish();
}

criterion_group!(benches, decode);
criterion_main!(benches);
