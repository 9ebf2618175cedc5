//! Decode throughput: a synthetic 64 MiB image of high-range, low-range,
//! compass and meta records in the node's real proportions, decoded with CRC
//! checks through the streaming decoder. Reported as bytes of image per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use inkine_protocol::{
    BLOCK_LEN, BlockBuilder, CompassRecord, ImuRecord, LogDecoder, Meta, MetaRecord, Record,
};
use std::hint::black_box;

fn synthetic_image(bytes: usize) -> Vec<u8> {
    let blocks = bytes / BLOCK_LEN;
    let mut image = vec![0u8; blocks * BLOCK_LEN];
    let mut t: u32 = 0;
    let mut pending: Option<Record> = None;
    for (seq, sector) in image.chunks_exact_mut(BLOCK_LEN).enumerate() {
        let sector: &mut [u8; BLOCK_LEN] = sector.try_into().expect("sector");
        let mut b = BlockBuilder::new(sector, 1, seq as u32, t);
        loop {
            let r = pending.take().unwrap_or_else(|| {
                t += 1;
                let ts = t as u16;
                let v = (t % 1024) as u16;
                match t % 150 {
                    0 => Record::Compass(CompassRecord {
                        heading_decideg: 1234,
                        pitch_decideg: -12,
                        roll_decideg: 40,
                        timestamp_ms: ts,
                    }),
                    75 => Record::Meta(MetaRecord {
                        timestamp_ms: ts,
                        meta: Meta::BeaconSync {
                            base_time_ms: t + 7,
                            beacon_seq: t as u16,
                        },
                    }),
                    x if x % 3 == 0 => Record::Low(ImuRecord {
                        gyro: [v, 511, 512],
                        acc: [513, v, 600],
                        timestamp_ms: ts,
                    }),
                    _ => Record::High(ImuRecord {
                        gyro: [v, 1023 - v, 512],
                        acc: [500, 600, v],
                        timestamp_ms: ts,
                    }),
                }
            });
            if b.push(&r).is_err() {
                pending = Some(r);
                break;
            }
        }
        b.finish();
    }
    image
}

fn decode(c: &mut Criterion) {
    let image = synthetic_image(64 << 20);
    let mut g = c.benchmark_group("decode");
    g.throughput(Throughput::Bytes(image.len() as u64));
    g.sample_size(10);
    g.bench_function("stream_64MiB", |b| {
        b.iter(|| {
            let mut dec = LogDecoder::new(black_box(&image[..]));
            let mut sum = 0u64;
            while let Some(block) = dec.next_block().expect("in-memory read") {
                for r in block.records() {
                    sum = sum.wrapping_add(r.time_ms);
                }
            }
            black_box(sum)
        })
    });
    g.finish();
}

criterion_group!(benches, decode);
criterion_main!(benches);
