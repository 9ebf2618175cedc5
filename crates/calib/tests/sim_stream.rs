//! The 1 kHz stream against the simulator's true signal during a pitch:
//! cubic upsampling of the low range beats linear (on the true signal at
//! the true instants, and end to end through the counts), and the high/low
//! merge is continuous across the hand-over band.

mod common;

use common::{records, session, true_calibration};
use inkine_calib::upsample::{AxisSample, Interpolation, UpsampleSettings, resample};
use inkine_calib::{
    MergeSettings, NodeStream, RangeSource, Sensor, StreamSettings, assemble_node_stream,
};
use inkine_sim::scenario::Session;
use inkine_sim::sensor::{NodeSensor, SensorErrors};
use nalgebra::Vector3;

/// Node-ms span of the session's first pitch, with some rest around it.
fn pitch_span_ms(s: &Session, node: &NodeSensor) -> (u64, u64) {
    let g = &s.truth[0].gesture.instants;
    let a = node.clock.node_us(g.start_s - 0.2) / 1000.0;
    let b = node.clock.node_us(g.end_s + 0.2) / 1000.0;
    (a.ceil() as u64, b.floor() as u64)
}

/// True specific force and rate at a node millisecond.
fn truth_at(node: &NodeSensor, ms: f64) -> (Vector3<f64>, Vector3<f64>) {
    let k = node.kinematics((ms * 1000.0).round() as u64);
    (k.specific_force_node_m_s2, k.omega_node_rad_s)
}

fn method(m: Interpolation) -> UpsampleSettings {
    UpsampleSettings {
        method: m,
        ..UpsampleSettings::default()
    }
}

#[derive(Default, Clone, Copy)]
struct Err2 {
    sum_sq: f64,
    max: f64,
    n: usize,
}

impl Err2 {
    fn add(&mut self, e: f64) {
        self.sum_sq += e * e;
        self.max = self.max.max(e.abs());
        self.n += 1;
    }
    fn rms(&self) -> f64 {
        (self.sum_sq / self.n.max(1) as f64).sqrt()
    }
}

#[test]
fn cubic_beats_linear_on_the_true_signal() {
    let s = session(SensorErrors::none(), 31);
    // [sensor: acc, gyro][method: linear, cubic]
    let mut err = [[Err2::default(); 2]; 2];
    for node in &s.nodes {
        let (a, b) = pitch_span_ms(&s, node);
        let grid: Vec<f64> = (a..b).map(|t| t as f64).collect();
        let truth: Vec<(Vector3<f64>, Vector3<f64>)> =
            grid.iter().map(|&t| truth_at(node, t)).collect();
        // The sim's schedule: a low record at every k ≡ 2 (mod 3), its x, y,
        // z pairs at k − 2, k − 1, k; sample the true signal there.
        for axis in 0..3 {
            let instants: Vec<f64> = (a..b)
                .filter(|k| k % 3 == 2)
                .map(|k| (k as f64) - 2.0 + axis as f64)
                .collect();
            for (si, limit) in [
                (0, Sensor::LowAcc.range_si()),
                (1, Sensor::LowGyro.range_si()),
            ] {
                let series: Vec<AxisSample> = instants
                    .iter()
                    .map(|&t| {
                        let (f, w) = truth_at(node, t);
                        AxisSample {
                            time_ms: t,
                            value: if si == 0 { f[axis] } else { w[axis] },
                            clipped: false,
                        }
                    })
                    .collect();
                for (mi, m) in [Interpolation::Linear, Interpolation::Cubic]
                    .into_iter()
                    .enumerate()
                {
                    let out = resample(&series, &grid, method(m));
                    for (i, v) in out.iter().enumerate() {
                        let true_v = if si == 0 {
                            truth[i].0[axis]
                        } else {
                            truth[i].1[axis]
                        };
                        // Only where the low range is used, and between samples.
                        let on_sample = (grid[i] as u64 + 2 - axis as u64) % 3 == 2;
                        if let Some(v) = v
                            && true_v.abs() < 0.9 * limit
                            && !on_sample
                        {
                            err[si][mi].add(v.value - true_v);
                        }
                    }
                }
            }
        }
    }
    for (si, name) in [(0, "specific force m/s²"), (1, "angular rate rad/s")] {
        let (l, c) = (err[si][0], err[si][1]);
        eprintln!(
            "{name}: linear RMS {:.5} max {:.4}; cubic RMS {:.5} max {:.4}; cubic/linear RMS {:.3} ({} points)",
            l.rms(),
            l.max,
            c.rms(),
            c.max,
            c.rms() / l.rms(),
            l.n
        );
        assert!(c.rms() < l.rms(), "{name}: cubic is not better");
        assert!(c.max < l.max, "{name}: cubic's worst error is not better");
    }
}

/// The stream of every node over the pitch, with the sim's true calibration.
fn streams(s: &Session, settings: &StreamSettings) -> Vec<(NodeStream, usize)> {
    s.nodes
        .iter()
        .enumerate()
        .map(|(k, node)| {
            let g = &s.truth[0].gesture.instants;
            let log = s.log(node, g.start_s - 0.3, g.end_s + 0.3);
            let recs = records(&log);
            let st = assemble_node_stream(&recs, &true_calibration(node), settings)
                .unwrap_or_else(|e| panic!("{e}"));
            (st, k)
        })
        .collect()
}

#[test]
fn cubic_beats_linear_end_to_end() {
    // Noise-free counts: what is left is quantisation and interpolation.
    let s = session(SensorErrors::none(), 32);
    let mut err = [[Err2::default(); 2]; 2];
    for (mi, m) in [Interpolation::Linear, Interpolation::Cubic]
        .into_iter()
        .enumerate()
    {
        let settings = StreamSettings {
            upsample: method(m),
            ..StreamSettings::default()
        };
        for (st, k) in streams(&s, &settings) {
            let node = &s.nodes[k];
            for x in &st.samples {
                let (f, w) = truth_at(node, x.time_ms as f64);
                for a in 0..3 {
                    if x.flags.acc[a].source == RangeSource::Low {
                        err[0][mi].add(x.specific_force_m_s2[a] - f[a]);
                    }
                    if x.flags.gyro[a].source == RangeSource::Low {
                        err[1][mi].add(x.angular_rate_rad_s[a] - w[a]);
                    }
                }
            }
        }
    }
    for (si, name) in [(0, "specific force m/s²"), (1, "angular rate rad/s")] {
        let (l, c) = (err[si][0], err[si][1]);
        eprintln!(
            "end to end, {name}: linear RMS {:.5} max {:.4}; cubic RMS {:.5} max {:.4} ({} values)",
            l.rms(),
            l.max,
            c.rms(),
            c.max,
            l.n
        );
        assert!(c.rms() < l.rms(), "{name}: cubic is not better end to end");
        assert!(
            c.max < l.max,
            "{name}: cubic's worst error is not better end to end"
        );
    }
}

/// Largest step of the error (merged − truth) between consecutive samples
/// where an axis changes source, and largest error inside the band.
fn hand_over_steps(s: &Session, settings: &StreamSettings) -> ([f64; 2], [f64; 2], usize) {
    let mut step = [0.0_f64; 2];
    let mut in_band = [0.0_f64; 2];
    let mut transitions = 0;
    for (st, k) in streams(s, settings) {
        let node = &s.nodes[k];
        let errs: Vec<(Vector3<f64>, Vector3<f64>)> = st
            .samples
            .iter()
            .map(|x| {
                let (f, w) = truth_at(node, x.time_ms as f64);
                (x.specific_force_m_s2 - f, x.angular_rate_rad_s - w)
            })
            .collect();
        for i in 1..st.samples.len() {
            let (p, q) = (&st.samples[i - 1], &st.samples[i]);
            if q.time_ms != p.time_ms + 1 {
                continue;
            }
            for a in 0..3 {
                let pairs = [
                    (
                        p.flags.acc[a].source,
                        q.flags.acc[a].source,
                        errs[i - 1].0[a],
                        errs[i].0[a],
                    ),
                    (
                        p.flags.gyro[a].source,
                        q.flags.gyro[a].source,
                        errs[i - 1].1[a],
                        errs[i].1[a],
                    ),
                ];
                for (si, (sp, sq, ep, eq)) in pairs.into_iter().enumerate() {
                    let real = |r: RangeSource| r != RangeSource::HighOnly;
                    if sp != sq && real(sp) && real(sq) {
                        step[si] = step[si].max((eq - ep).abs());
                        transitions += 1;
                    }
                    if sq == RangeSource::Blend {
                        in_band[si] = in_band[si].max(eq.abs());
                    }
                }
            }
        }
    }
    (step, in_band, transitions)
}

#[test]
fn merge_is_continuous_across_the_hand_over() {
    // Spread, noise and saturation on; no bias, thermal drift or LED spikes,
    // so the true calibration is exact and the sensors' own errors are
    // quantisation and white noise only.
    let errors = SensorErrors {
        bias: false,
        thermal: false,
        led_spikes: false,
        ..SensorErrors::all()
    };
    let s = session(errors, 33);
    let (step, in_band, n) = hand_over_steps(&s, &StreamSettings::default());
    let hard = StreamSettings {
        merge: MergeSettings {
            band_fraction: 0.0,
            ..MergeSettings::default()
        },
        ..StreamSettings::default()
    };
    let (hard_step, _, _) = hand_over_steps(&s, &hard);
    // The high range's own error bound: half an LSB of quantisation and
    // four sigmas of its 0.7-count noise, at its smallest nominal slope
    // (the sim's spread is a few percent).
    let high_lsb = [
        1.0 / (0.9 * inkine_sim::sensor::Sensor::HighAcc.nominal_slope()),
        1.0 / (0.9 * inkine_sim::sensor::Sensor::HighGyro.nominal_slope()),
    ];
    for (si, name) in [(0, "specific force m/s²"), (1, "angular rate rad/s")] {
        let bound = (0.5 + 4.0 * 0.7) * high_lsb[si];
        eprintln!(
            "{name}: {n} hand-overs; largest error step {:.3} (hard switch {:.3}), \
             largest error in the band {:.3}, high-range error bound {:.3}",
            step[si], hard_step[si], in_band[si], bound
        );
        assert!(
            step[si] <= bound,
            "{name}: a step of {:.3} at a hand-over",
            step[si]
        );
        assert!(
            in_band[si] <= bound,
            "{name}: an error of {:.3} in the band",
            in_band[si]
        );
    }
    assert!(n > 0, "the pitch never crossed the band");
}
