//! Fixtures shared by the store's unit tests.

/// One block of node 1: a new-gesture marker at 100 ms, then `samples`
/// high-range records from 100 ms on.
pub(crate) fn marked_gesture_sector(samples: u16) -> [u8; inkine_protocol::BLOCK_LEN] {
    sector(true, samples)
}

/// One block of node 1: `samples` high-range records from 100 ms on, with no
/// marker, so that no gesture frames.
pub(crate) fn unmarked_sector(samples: u16) -> [u8; inkine_protocol::BLOCK_LEN] {
    sector(false, samples)
}

fn sector(marked: bool, samples: u16) -> [u8; inkine_protocol::BLOCK_LEN] {
    use inkine_protocol::{BlockBuilder, EventKind, ImuRecord, Meta, MetaRecord, Record};
    let mut sector = [0u8; inkine_protocol::BLOCK_LEN];
    let mut b = BlockBuilder::new(&mut sector, 1, 0, 100);
    if marked {
        b.push(&Record::Meta(MetaRecord {
            timestamp_ms: 100,
            meta: Meta::Event {
                event: EventKind::NewGesture,
                value: 1,
            },
        }))
        .expect("fits");
    }
    for t in 100..100 + samples {
        b.push(&Record::High(ImuRecord {
            gyro: [1, 2, 3],
            acc: [4, 5, 6],
            timestamp_ms: t,
        }))
        .expect("fits");
    }
    b.finish();
    sector
}
