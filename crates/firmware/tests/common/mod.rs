//! A deterministic sensor feed whose every value names its channel and
//! time, so a decoded log can be checked sample by sample.

#![allow(dead_code)]

use inkine_firmware::drivers::hmc6343::Heading;
use inkine_firmware::host::SensorFeed;
use inkine_firmware::{AnalogChannel, Axis};
use inkine_protocol::{ImuRecord, Record, TimedRecord};

/// The ADC count on channel `c` in millisecond `t`.
pub fn adc_value(c: AnalogChannel, t_ms: u64) -> u16 {
    ((t_ms.wrapping_mul(7919) + c.index() as u64 * 131 + (t_ms >> 3)) % 1024) as u16
}

/// The compass answer to a request in millisecond `t`.
pub fn heading(t_ms: u64) -> Heading {
    Heading {
        heading_decideg: (t_ms % 3601) as u16,
        pitch_decideg: ((t_ms % 1801) as i16) - 900,
        roll_decideg: 900 - ((t_ms * 3 % 1801) as i16),
    }
}

/// The raw field for a request in millisecond `t`.
pub fn field(t_ms: u64) -> [i16; 3] {
    [t_ms as i16, -(t_ms as i16), (t_ms % 2048) as i16 - 1024]
}

/// The feed: ADC and compass as above, read at whole milliseconds.
#[derive(Debug, Default)]
pub struct CodedFeed;

impl SensorFeed for CodedFeed {
    fn adc(&mut self, c: AnalogChannel, t_us: u64) -> u16 {
        adc_value(c, t_us / 1000)
    }
    fn compass(&mut self, t_us: u64) -> Heading {
        heading(t_us / 1000)
    }
    fn magnetometer(&mut self, t_us: u64) -> [i16; 3] {
        field(t_us / 1000)
    }
}

/// The high-range record the node must log in millisecond `t`.
pub fn expected_high(t: u64) -> ImuRecord {
    let g = |a| adc_value(AnalogChannel::HighGyro(a), t);
    let a = |a| adc_value(AnalogChannel::HighAcc(a), t);
    ImuRecord {
        gyro: [g(Axis::X), g(Axis::Y), g(Axis::Z)],
        acc: [a(Axis::X), a(Axis::Y), a(Axis::Z)],
        timestamp_ms: t as u16,
    }
}

/// The low-range record completed in millisecond `t` (its z slot).
pub fn expected_low(t: u64) -> ImuRecord {
    let g = |a: Axis| adc_value(AnalogChannel::LowGyro(a), t - 2 + a.index() as u64);
    let a = |a: Axis| adc_value(AnalogChannel::LowAcc(a), t - 2 + a.index() as u64);
    ImuRecord {
        gyro: [g(Axis::X), g(Axis::Y), g(Axis::Z)],
        acc: [a(Axis::X), a(Axis::Y), a(Axis::Z)],
        timestamp_ms: t as u16,
    }
}

/// Records of one kind, with their unwrapped times.
pub fn of_kind(recs: &[TimedRecord], f: impl Fn(&Record) -> bool) -> Vec<(u64, Record)> {
    recs.iter()
        .filter(|r| f(&r.record))
        .map(|r| (r.time_ms, r.record))
        .collect()
}
