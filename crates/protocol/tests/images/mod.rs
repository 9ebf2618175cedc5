//! Log images for the decoder tests: random block plans written into
//! blocks, and damages to apply to an image.
#![allow(dead_code)]

use crate::strategies::record;
use inkine_protocol::{BLOCK_LEN, BlockBuilder, Record};
use proptest::prelude::*;

/// One block as written: node, sequence, anchor and its records.
#[derive(Debug, Clone)]
pub struct BlockPlan {
    pub node: u8,
    pub sequence: u32,
    pub anchor_ms: u32,
    pub records: Vec<Record>,
}

/// Writes the records into as many blocks as they need, every block
/// starting at a time near its predecessor (or far off, to test unwrapping
/// of the 32-bit anchors), and the records' timestamps near the anchor.
pub fn build(plans: &[BlockPlan]) -> Vec<u8> {
    let mut image = Vec::new();
    for plan in plans {
        let mut sector = [0u8; BLOCK_LEN];
        let mut b = BlockBuilder::new(&mut sector, plan.node, plan.sequence, plan.anchor_ms);
        for r in &plan.records {
            if b.push(r).is_err() {
                break;
            }
        }
        b.finish();
        image.extend_from_slice(&sector);
    }
    image
}

pub fn plan() -> impl Strategy<Value = BlockPlan> {
    (
        0u8..3,
        0u32..40,
        prop_oneof![0u32..70_000, any::<u32>(), (u32::MAX - 70_000)..=u32::MAX],
        proptest::collection::vec((record(), -40_000i32..40_000), 0..60),
    )
        .prop_map(|(node, sequence, anchor_ms, records)| BlockPlan {
            node,
            sequence,
            anchor_ms,
            // timestamps within ±40 s of the anchor: both unwrap directions
            records: records
                .into_iter()
                .map(|(r, dt)| r.with_timestamp(anchor_ms.wrapping_add(dt as u32) as u16))
                .collect(),
        })
}

/// A damage to an image: which byte, what to do.
#[derive(Debug, Clone)]
pub enum Damage {
    Flip(usize, u8),
    Truncate(usize),
    Insert(usize, Vec<u8>),
    ZeroBlock(usize),
    DuplicateBlock(usize),
    /// A new record count with a matching CRC: a block that passes its CRC
    /// but whose layout may no longer fit.
    Recount(usize, u16),
}

pub fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (any::<usize>(), 1u8..=255).prop_map(|(at, x)| Damage::Flip(at, x)),
        any::<usize>().prop_map(Damage::Truncate),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 1..20)
        )
            .prop_map(|(at, b)| Damage::Insert(at, b)),
        any::<usize>().prop_map(Damage::ZeroBlock),
        any::<usize>().prop_map(Damage::DuplicateBlock),
        (any::<usize>(), 0u16..80).prop_map(|(at, n)| Damage::Recount(at, n)),
    ]
}

pub fn apply(image: &mut Vec<u8>, d: &Damage) {
    let len = image.len();
    if len == 0 {
        return;
    }
    let blocks = len / BLOCK_LEN;
    match d {
        Damage::Flip(at, x) => image[at % len] ^= x,
        Damage::Truncate(at) => image.truncate(at % len),
        Damage::Insert(at, bytes) => {
            let at = at % len;
            image.splice(at..at, bytes.iter().copied());
        }
        Damage::ZeroBlock(at) if blocks > 0 => {
            let b = at % blocks * BLOCK_LEN;
            image[b..b + BLOCK_LEN].fill(0);
        }
        Damage::DuplicateBlock(at) if blocks > 0 => {
            let b = at % blocks * BLOCK_LEN;
            let copy = image[b..b + BLOCK_LEN].to_vec();
            image.splice(b..b, copy);
        }
        Damage::Recount(at, n) if blocks > 0 => {
            let b = at % blocks * BLOCK_LEN;
            let sector = &mut image[b..b + BLOCK_LEN];
            sector[14..16].copy_from_slice(&n.to_be_bytes());
            let crc = crc32(&sector[..BLOCK_LEN - 4]);
            sector[BLOCK_LEN - 4..].copy_from_slice(&crc.to_be_bytes());
        }
        _ => {}
    }
}

/// CRC-32 (IEEE), bitwise: the test's own, independent of the crate's.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}
