//! The synthetic log image shared by the decode bench and the profiling
//! example, and the consumer both use: one node, one record per
//! millisecond (a compass record every 150th, a beacon sync halfway
//! between, a low-range record every third, high range otherwise).

#![allow(dead_code)]

use std::hint::black_box;

use inkine_protocol::{
    BLOCK_LEN, BlockBuilder, BlockColumns, CompassRecord, ImuColumns, ImuRecord, LogDecoder, Meta,
    MetaRecord, Record,
};

/// A clean image of `bytes / BLOCK_LEN` full blocks.
pub fn synthetic_image(bytes: usize) -> Vec<u8> {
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

/// A sum over every field of every column, so that no column can go
/// unwritten: what a consumer that reads the whole block costs (the 16-bit
/// columns sum in 32 bits, which vectorises).
#[inline]
pub fn column_checksum(c: &BlockColumns) -> u64 {
    fn sum16(values: &[u16]) -> u64 {
        u64::from(
            values
                .iter()
                .fold(0u32, |s, &v| s.wrapping_add(u32::from(v))),
        )
    }
    fn sum_i16(values: &[i16]) -> u64 {
        u64::from(values.iter().fold(0u32, |s, &v| s.wrapping_add(v as u32)))
    }
    fn sum64(values: &[u64]) -> u64 {
        values.iter().fold(0u64, |s, &v| s.wrapping_add(v))
    }
    fn imu(c: &ImuColumns) -> u64 {
        let channels = c.gyro().into_iter().chain(c.acc());
        channels.fold(sum64(c.time_ms()), |s, ch| s.wrapping_add(sum16(ch)))
    }
    let compass = &c.compass;
    let meta = &c.meta;
    [
        imu(&c.high),
        imu(&c.low),
        sum64(compass.time_ms()),
        sum16(compass.heading_decideg()),
        sum_i16(compass.pitch_decideg()),
        sum_i16(compass.roll_decideg()),
        sum64(meta.time_ms()),
        sum64(meta.payload()),
        meta.kind().iter().map(|&k| u64::from(k)).sum(),
    ]
    .into_iter()
    .fold(0u64, u64::wrapping_add)
}

/// The fast path: every block into columns, CRC checked. Each block's
/// columns escape through `black_box`, so every field must be written.
pub fn decode_columns(image: &[u8]) -> u64 {
    let mut dec = LogDecoder::new(image);
    let mut records = 0u64;
    while let Some(block) = dec.next_columns().expect("in-memory read") {
        let columns = black_box(block.columns());
        records += columns.len() as u64;
    }
    records
}

/// The fast path straight out of the image's own bytes
/// ([`LogDecoder::from_buf_read`]): no copy into a read buffer.
pub fn decode_columns_bufread(image: &[u8]) -> u64 {
    let mut dec = LogDecoder::from_buf_read(image);
    let mut records = 0u64;
    while let Some(block) = dec.next_columns().expect("in-memory read") {
        let columns = black_box(block.columns());
        records += columns.len() as u64;
    }
    records
}

/// The fast path with a consumer that reads every field back.
pub fn decode_columns_summed(image: &[u8]) -> u64 {
    let mut dec = LogDecoder::new(image);
    let mut sum = 0u64;
    while let Some(block) = dec.next_columns().expect("in-memory read") {
        sum = sum.wrapping_add(column_checksum(block.columns()));
    }
    sum
}

/// The record path: a `TimedRecord` per record.
pub fn decode_records(image: &[u8]) -> u64 {
    let mut dec = LogDecoder::new(image);
    let mut sum = 0u64;
    while let Some(block) = dec.next_block().expect("in-memory read") {
        for r in block.records() {
            sum = sum.wrapping_add(r.time_ms);
        }
    }
    sum
}

/// Only what the streaming decoder's reads cost: the image through
/// `std::io::Read` into a buffer of the decoder's chunk size.
pub fn read_only(image: &[u8]) -> u64 {
    use std::io::Read;
    let mut reader = image;
    let mut buf = vec![0u8; 64 * 1024];
    let mut sum = 0u64;
    loop {
        match reader.read(&mut buf) {
            Ok(0) | Err(_) => return sum,
            Ok(n) => sum = sum.wrapping_add(u64::from(black_box(&buf[..n])[n - 1])),
        }
    }
}
