//! Property tests: counts synthesised from a known calibration come back
//! as the true physical values, to quantisation accuracy, through every
//! path (per-axis lines, full 3×3 model, the assembled stream), and the
//! model survives serialisation.

use inkine_calib::{
    AxisMap, ChannelCal, FullModel, NodeCalibration, Sensor, SensorCal, SignedAxis, StreamSettings,
    assemble_node_stream,
};
use inkine_protocol::{ImuRecord, Record, TimedRecord};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

/// A channel with a slope within ±25 % of nominal (either sign) and an
/// offset near mid-scale.
fn channel(sensor: Sensor) -> impl Strategy<Value = ChannelCal> {
    let nominal = sensor.nominal_slope_counts_per_si();
    (0.75f64..1.25, any::<bool>(), 470.0f64..555.0).prop_map(move |(k, neg, offset)| ChannelCal {
        slope_counts_per_si: if neg { -k * nominal } else { k * nominal },
        offset_counts: offset,
        offset_sigma_counts: None,
    })
}

fn sensor_cal(sensor: Sensor) -> impl Strategy<Value = SensorCal> {
    [channel(sensor), channel(sensor), channel(sensor)]
        .prop_map(|axes| SensorCal { axes, full: None })
}

fn node_cal() -> impl Strategy<Value = NodeCalibration> {
    (
        sensor_cal(Sensor::HighAcc),
        sensor_cal(Sensor::LowAcc),
        sensor_cal(Sensor::HighGyro),
        sensor_cal(Sensor::LowGyro),
    )
        .prop_map(|(ha, la, hg, lg)| {
            let mut c = NodeCalibration::nominal(4, 2);
            c.high_acc = ha;
            c.low_acc = la;
            c.high_gyro = hg;
            c.low_gyro = lg;
            c
        })
}

/// A value the channel can represent without clamping (60 % of range).
fn value(sensor: Sensor) -> impl Strategy<Value = f64> {
    let r = sensor.range_si() * 0.6;
    -r..r
}

fn vec3(sensor: Sensor) -> impl Strategy<Value = Vector3<f64>> {
    [value(sensor), value(sensor), value(sensor)].prop_map(|[x, y, z]| Vector3::new(x, y, z))
}

fn synth(gyro: &SensorCal, acc: &SensorCal, w: &Vector3<f64>, f: &Vector3<f64>) -> ImuRecord {
    ImuRecord {
        gyro: [0, 1, 2].map(|a| gyro.axes[a].to_adc(w[a])),
        acc: [0, 1, 2].map(|a| acc.axes[a].to_adc(f[a])),
        timestamp_ms: 0,
    }
}

fn half_lsb(s: &SensorCal) -> Vector3<f64> {
    Vector3::from_fn(|a, _| 0.5 * s.axes[a].lsb_si() + 1e-9)
}

proptest! {
    #[test]
    fn records_round_trip(cal in node_cal(), w in vec3(Sensor::LowGyro), f in vec3(Sensor::LowAcc),
                          wh in vec3(Sensor::HighGyro), fh in vec3(Sensor::HighAcc)) {
        let low = cal.low_to_si(&synth(&cal.low_gyro, &cal.low_acc, &w, &f));
        prop_assert!(((low.angular_rate_rad_s - w).abs() - half_lsb(&cal.low_gyro)).max() <= 0.0);
        prop_assert!(((low.specific_force_m_s2 - f).abs() - half_lsb(&cal.low_acc)).max() <= 0.0);
        let high = cal.high_to_si(&synth(&cal.high_gyro, &cal.high_acc, &wh, &fh));
        prop_assert!(((high.angular_rate_rad_s - wh).abs() - half_lsb(&cal.high_gyro)).max() <= 0.0);
        prop_assert!(((high.specific_force_m_s2 - fh).abs() - half_lsb(&cal.high_acc)).max() <= 0.0);
        prop_assert!(!low.gyro_at_limit.iter().chain(&low.acc_at_limit).any(|&b| b));
    }

    #[test]
    fn full_model_round_trips(diag in [6.0f64..10.0, -10.0f64..-6.0, 6.0f64..10.0],
                              cross in proptest::collection::vec(-0.3f64..0.3, 6),
                              off in [480.0f64..540.0, 480.0f64..540.0, 480.0f64..540.0],
                              f in vec3(Sensor::LowAcc)) {
        let m = Matrix3::new(diag[0], cross[0], cross[1], cross[2], diag[1], cross[3], cross[4], cross[5], diag[2]);
        let full = FullModel::new(m, Vector3::from(off)).unwrap();
        let counts = full.to_counts(&f).map(|c| c.round().clamp(0.0, 1023.0));
        let back = full.to_si(counts);
        // Each channel is off by at most half a count: the error is bounded
        // by |M⁻¹| times that.
        let inv = m.try_inverse().unwrap();
        let bound = inv.abs() * Vector3::repeat(0.5);
        prop_assert!(((back - f).abs() - bound).max() <= 1e-9);
    }

    /// A constant state through the whole assembly (upsampling, merge):
    /// within the low range, every sample is the truth to half an LSB.
    #[test]
    fn stream_round_trips_a_constant_state(cal in node_cal(), w in vec3(Sensor::LowGyro), f in vec3(Sensor::LowAcc)) {
        let mut records = Vec::new();
        for t in 0..60u64 {
            records.push(TimedRecord { node: 4, time_ms: t, record: Record::High(synth(&cal.high_gyro, &cal.high_acc, &w, &f)) });
            if t % 3 == 2 {
                records.push(TimedRecord { node: 4, time_ms: t, record: Record::Low(synth(&cal.low_gyro, &cal.low_acc, &w, &f)) });
            }
        }
        let s = assemble_node_stream(&records, &cal, &StreamSettings::default()).unwrap();
        for x in &s.samples[3..55] {
            prop_assert!(x.flags.all_low());
            prop_assert!(((x.angular_rate_rad_s - w).abs() - half_lsb(&cal.low_gyro)).max() <= 0.0);
            prop_assert!(((x.specific_force_m_s2 - f).abs() - half_lsb(&cal.low_acc)).max() <= 0.0);
        }
    }

    #[test]
    fn calibration_survives_json(cal in node_cal()) {
        let mut cal = cal;
        cal.low_acc.full = Some(FullModel::new(Matrix3::new(8.0, 0.1, 0.0, 0.0, -8.0, 0.2, 0.1, 0.0, 8.1), Vector3::new(510.0, 511.0, 512.0)).unwrap());
        cal.low_gyro.axes[1].offset_sigma_counts = Some(0.4);
        cal.mounting.axis_map = AxisMap::new([SignedAxis::pos(2), SignedAxis::pos(1), SignedAxis::neg(0)]).unwrap();
        let json = serde_json::to_string(&cal).unwrap();
        let back: NodeCalibration = serde_json::from_str(&json).unwrap();
        // serde_json's default parser may miss the last bit of a float, so
        // compare the stored forms numerically.
        let a = serde_json::to_value(&cal).unwrap();
        let b = serde_json::to_value(&back).unwrap();
        prop_assert!(same_json(&a, &b), "{a} vs {b}");
    }
}

fn same_json(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => (x - y).abs() <= 1e-12 * x.abs().max(1.0),
            _ => x == y,
        },
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same_json(x, y))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| same_json(v, w)))
        }
        _ => a == b,
    }
}

#[test]
fn a_mirrored_axis_map_does_not_deserialise() {
    let json =
        r#"[{"axis":0,"negated":true},{"axis":1,"negated":false},{"axis":2,"negated":false}]"#;
    assert!(serde_json::from_str::<AxisMap>(json).is_err());
}
