//! Host-side costs of the core: one simulated second of a node through the
//! host port (tick, logger, writer), and packing one full block.

use criterion::{Criterion, criterion_group, criterion_main};
use inkine_firmware::drivers::hmc6343::Heading;
use inkine_firmware::host::{SensorFeed, record_session};
use inkine_firmware::{AnalogChannel, LogQueue, NodeConfig, PendingBlock};
use inkine_protocol::{BLOCK_LEN, ImuRecord, Record};
use std::hint::black_box;

struct Ramp;

impl SensorFeed for Ramp {
    fn adc(&mut self, c: AnalogChannel, t_us: u64) -> u16 {
        ((t_us / 1000 + c.index() as u64 * 37) % 1024) as u16
    }
    fn compass(&mut self, t_us: u64) -> Heading {
        Heading {
            heading_decideg: (t_us / 1000 % 3600) as u16,
            ..Heading::default()
        }
    }
    fn magnetometer(&mut self, _: u64) -> [i16; 3] {
        [1, 2, 3]
    }
}

fn bench(c: &mut Criterion) {
    c.bench_function("host port: one node second", |b| {
        b.iter(|| black_box(record_session(Ramp, NodeConfig::new(1), 10, 1000, &[])))
    });
    let mut q = LogQueue::<2>::new(0);
    for t in 0..51u16 {
        let r = Record::High(ImuRecord {
            gyro: [t, 2 * t, 3 * t],
            acc: [1023 - t, 512, t],
            timestamp_ms: t,
        });
        q.push(r, 1, u32::from(t));
    }
    let mut block = PendingBlock::new();
    q.take(&mut block);
    let mut out = [0u8; BLOCK_LEN];
    c.bench_function("pack one full block", |b| {
        b.iter(|| black_box(block.pack(&mut out)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
