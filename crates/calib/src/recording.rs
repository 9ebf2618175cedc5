//! Picking the counts a procedure needs out of decoded records: one
//! channel of one sensor of one node over a window of node time, as the
//! runs and poses of [`crate::procedure`] take them.

use crate::model::Sensor;
use inkine_protocol::{ImuRecord, Record, TimedRecord};
use std::ops::Range;

fn imu_of(sensor: Sensor, record: &Record) -> Option<&ImuRecord> {
    match (sensor, record) {
        (Sensor::HighAcc | Sensor::HighGyro, Record::High(r)) => Some(r),
        (Sensor::LowAcc | Sensor::LowGyro, Record::Low(r)) => Some(r),
        _ => None,
    }
}

/// The counts of `sensor`'s `axis` (0 = x, 1 = y, 2 = z) logged by `node`
/// with node time in `window_ms`.
pub fn channel_counts(
    records: &[TimedRecord],
    node: u8,
    sensor: Sensor,
    axis: usize,
    window_ms: Range<u64>,
) -> Vec<u16> {
    let axis = axis.min(2);
    records
        .iter()
        .filter(|r| r.node == node && window_ms.contains(&r.time_ms))
        .filter_map(|r| imu_of(sensor, &r.record))
        .map(|r| {
            if sensor.is_gyro() {
                r.gyro[axis]
            } else {
                r.acc[axis]
            }
        })
        .collect()
}

/// All three channels of `sensor`, one `[x, y, z]` per record (for the
/// multi-position fit).
pub fn sensor_counts(
    records: &[TimedRecord],
    node: u8,
    sensor: Sensor,
    window_ms: Range<u64>,
) -> Vec<[u16; 3]> {
    records
        .iter()
        .filter(|r| r.node == node && window_ms.contains(&r.time_ms))
        .filter_map(|r| imu_of(sensor, &r.record))
        .map(|r| if sensor.is_gyro() { r.gyro } else { r.acc })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_sensor_axis_node_and_window() {
        let imu = |v: u16| ImuRecord {
            gyro: [v, v + 1, v + 2],
            acc: [v + 3, v + 4, v + 5],
            timestamp_ms: 0,
        };
        let recs: Vec<TimedRecord> = (0..10u64)
            .flat_map(|t| {
                [
                    TimedRecord {
                        node: 1,
                        time_ms: t,
                        record: Record::High(imu(100 + t as u16)),
                    },
                    TimedRecord {
                        node: 2,
                        time_ms: t,
                        record: Record::Low(imu(200)),
                    },
                ]
            })
            .collect();
        assert_eq!(
            channel_counts(&recs, 1, Sensor::HighAcc, 1, 2..5),
            vec![106, 107, 108]
        );
        assert_eq!(
            channel_counts(&recs, 1, Sensor::LowGyro, 0, 0..10),
            Vec::<u16>::new()
        );
        assert_eq!(
            sensor_counts(&recs, 2, Sensor::LowGyro, 0..2),
            vec![[200, 201, 202]; 2]
        );
    }
}
