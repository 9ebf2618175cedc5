//! Calibration + merge + upsampling of one node-second (1000 high-range,
//! 333 low-range and 7 compass records) into its 1 kHz stream, linear and
//! cubic. Throughput is in output samples per second; 1000 samples per
//! second of one node is real time.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use inkine_calib::{
    Interpolation, NodeCalibration, StreamSettings, UpsampleSettings, assemble_node_stream,
};
use inkine_protocol::{CompassRecord, ImuRecord, Record, TimedRecord};
use std::hint::black_box;

/// A node-second of a fast swing: rates and forces sweep through the
/// hand-over band and beyond.
fn node_second(cal: &NodeCalibration) -> Vec<TimedRecord> {
    let state = |t: f64| {
        let w = [0, 1, 2].map(|a| 8.0 * (6.0 * t + a as f64).sin());
        let f = [0, 1, 2].map(|a| 80.0 * (4.0 * t + 0.5 * a as f64).sin());
        (w, f)
    };
    let mut out = Vec::new();
    for ms in 0..1000u64 {
        let t = ms as f64 / 1000.0;
        let (w, f) = state(t);
        let high = ImuRecord {
            gyro: [0, 1, 2].map(|a| cal.high_gyro.axes[a].to_adc(w[a])),
            acc: [0, 1, 2].map(|a| cal.high_acc.axes[a].to_adc(f[a])),
            timestamp_ms: ms as u16,
        };
        out.push(TimedRecord {
            node: 1,
            time_ms: ms,
            record: Record::High(high),
        });
        if ms % 3 == 2 {
            let axis = |a: usize| state((ms as f64 - 2.0 + a as f64) / 1000.0);
            let low = ImuRecord {
                gyro: [0, 1, 2].map(|a| cal.low_gyro.axes[a].to_adc(axis(a).0[a])),
                acc: [0, 1, 2].map(|a| cal.low_acc.axes[a].to_adc(axis(a).1[a])),
                timestamp_ms: ms as u16,
            };
            out.push(TimedRecord {
                node: 1,
                time_ms: ms,
                record: Record::Low(low),
            });
        }
        if ms % 150 == 7 {
            out.push(TimedRecord {
                node: 1,
                time_ms: ms,
                record: Record::Compass(CompassRecord {
                    heading_decideg: 1234,
                    pitch_decideg: -50,
                    roll_decideg: 120,
                    timestamp_ms: ms as u16,
                }),
            });
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let cal = NodeCalibration::nominal(1, 1);
    let records = node_second(&cal);
    let mut g = c.benchmark_group("node_second");
    g.throughput(Throughput::Elements(1000));
    for (name, method) in [
        ("linear", Interpolation::Linear),
        ("cubic", Interpolation::Cubic),
    ] {
        let settings = StreamSettings {
            upsample: UpsampleSettings {
                method,
                ..UpsampleSettings::default()
            },
            ..StreamSettings::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| assemble_node_stream(black_box(&records), &cal, &settings))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
