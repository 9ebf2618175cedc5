//! proptest strategies for canonical protocol values, shared by the tests.
#![allow(dead_code)]

use inkine_protocol::{
    CompassRecord, ConfigKey, EventKind, ImuRecord, LossReason, Meta, MetaRecord, Record,
};
use proptest::prelude::*;

pub fn adc() -> impl Strategy<Value = u16> {
    0u16..=1023
}

pub fn imu() -> impl Strategy<Value = ImuRecord> {
    ([adc(), adc(), adc()], [adc(), adc(), adc()], any::<u16>()).prop_map(
        |(gyro, acc, timestamp_ms)| ImuRecord {
            gyro,
            acc,
            timestamp_ms,
        },
    )
}

pub fn event() -> impl Strategy<Value = EventKind> {
    any::<u16>().prop_map(EventKind::from_code)
}

pub fn meta() -> impl Strategy<Value = Meta> {
    prop_oneof![
        (any::<u32>(), any::<u16>()).prop_map(|(base_time_ms, beacon_seq)| Meta::BeaconSync {
            base_time_ms,
            beacon_seq
        }),
        (event(), any::<u32>()).prop_map(|(event, value)| Meta::Event { event, value }),
        (any::<u16>(), any::<u32>()).prop_map(|(k, value)| Meta::Config {
            key: ConfigKey(k),
            value
        }),
        any::<[i16; 3]>().prop_map(|raw| Meta::Magnetometer { raw }),
        (any::<u16>(), any::<u32>()).prop_map(|(r, count)| Meta::Loss {
            reason: LossReason::from_code(r),
            count
        }),
        (Meta::FIRST_FREE_KIND..64u8, any::<[u8; 6]>())
            .prop_map(|(kind, payload)| Meta::Unknown { kind, payload }),
    ]
}

pub fn record() -> impl Strategy<Value = Record> {
    prop_oneof![
        imu().prop_map(Record::High),
        imu().prop_map(Record::Low),
        (any::<u16>(), any::<i16>(), any::<i16>(), any::<u16>()).prop_map(|(h, p, r, t)| {
            Record::Compass(CompassRecord {
                heading_decideg: h,
                pitch_decideg: p,
                roll_decideg: r,
                timestamp_ms: t,
            })
        }),
        (any::<u16>(), meta())
            .prop_map(|(timestamp_ms, meta)| Record::Meta(MetaRecord { timestamp_ms, meta })),
    ]
}
