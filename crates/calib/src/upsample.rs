//! Low-range upsampling from 333 Hz to the 1 kHz grid of the high range.
//!
//! Each low-range axis is sampled in its own 1 ms slot: a low record's
//! timestamp is the slot of its z pair, its y pair was sampled 1 ms and its
//! x pair 2 ms earlier (see `inkine-protocol`). So each axis is its own
//! 3 ms series, offset from the others, and is interpolated at the grid
//! instants from its own true sample times; the thesis stretched all three
//! axes as if sampled together.
//!
//! Two methods: linear between the two neighbours (the thesis' weighted
//! stretch, with the right instants), and cubic through the four
//! neighbours (Lagrange, on the real, possibly irregular instants), which
//! the thesis said would be better. Measured on the simulator's true
//! signal (`tests/sim_upsample.rs`), the cubic is the default. Neither
//! interpolates across a gap longer than [`UpsampleSettings::max_gap_ms`];
//! the cubic falls back to linear where its outer neighbours are missing.
//! A value is flagged clipped when any of its four neighbours is: the
//! signal is then leaving the low range around it, and can do so between
//! two in-range samples (measured on a pitch: 24 m/s² missed in 3 ms), so
//! the merge hands over to the high range.

use serde::{Deserialize, Serialize};

/// The interpolation method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum Interpolation {
    /// Between the two neighbouring samples.
    Linear,
    /// Through the four neighbouring samples.
    #[default]
    Cubic,
}

/// Upsampling settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UpsampleSettings {
    /// The method.
    pub method: Interpolation,
    /// The largest spacing between samples interpolated across, ms (a
    /// regular series is 3 ms; one lost record makes 6).
    pub max_gap_ms: f64,
}

impl Default for UpsampleSettings {
    fn default() -> Self {
        Self {
            method: Interpolation::default(),
            max_gap_ms: 7.0,
        }
    }
}

/// One sample of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisSample {
    /// Its true instant, ms (node time).
    pub time_ms: f64,
    /// Its value (counts or SI: interpolation is linear in the value).
    pub value: f64,
    /// Whether it is clipped at an ADC limit.
    pub clipped: bool,
}

/// An interpolated value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interpolated {
    /// The value.
    pub value: f64,
    /// Whether any of its (up to four) neighbouring samples was clipped.
    pub clipped: bool,
}

/// The instant of axis `axis` (0 = x, 1 = y, 2 = z) of a low record logged
/// at `record_ms`.
#[inline]
pub fn axis_instant_ms(record_ms: u64, axis: usize) -> f64 {
    record_ms as f64 - 2.0 + axis as f64
}

#[inline]
fn lerp(a: &AxisSample, b: &AxisSample, t: f64) -> f64 {
    let u = (t - a.time_ms) / (b.time_ms - a.time_ms);
    a.value + u * (b.value - a.value)
}

#[inline]
fn lagrange4(p: &[AxisSample; 4], t: f64) -> f64 {
    let mut sum = 0.0;
    for k in 0..4 {
        let mut w = 1.0;
        for m in 0..4 {
            if m != k {
                w *= (t - p[m].time_ms) / (p[k].time_ms - p[m].time_ms);
            }
        }
        sum += w * p[k].value;
    }
    sum
}

/// A cursor over one axis' samples, for grid instants that only go up.
#[derive(Debug, Clone)]
pub struct Resampler<'a> {
    series: &'a [AxisSample],
    settings: UpsampleSettings,
    j: usize,
}

impl<'a> Resampler<'a> {
    /// A cursor over `series`, which must be sorted by time with distinct
    /// instants (as [`crate::assemble`] builds it).
    pub fn new(series: &'a [AxisSample], settings: UpsampleSettings) -> Self {
        Self {
            series,
            settings,
            j: 0,
        }
    }

    /// The value at `t_ms`; `t_ms` must not decrease between calls. `None`
    /// outside the series or inside a gap.
    pub fn at(&mut self, t_ms: f64) -> Option<Interpolated> {
        let s = self.series;
        let n = s.len();
        if n == 0 || t_ms < s[0].time_ms || t_ms > s[n - 1].time_ms {
            return None;
        }
        while self.j + 1 < n && s[self.j + 1].time_ms <= t_ms {
            self.j += 1;
        }
        let j = self.j;
        if s[j].time_ms == t_ms {
            return Some(Interpolated {
                value: s[j].value,
                clipped: s[j].clipped,
            });
        }
        // Now s[j].time_ms < t_ms < s[j + 1].time_ms.
        let (a, b) = (&s[j], &s[j + 1]);
        let max_gap = self.settings.max_gap_ms;
        if b.time_ms - a.time_ms > max_gap {
            return None;
        }
        let before = (j >= 1 && a.time_ms - s[j - 1].time_ms <= max_gap).then(|| &s[j - 1]);
        let after = (j + 2 < n && s[j + 2].time_ms - b.time_ms <= max_gap).then(|| &s[j + 2]);
        // A clipped neighbour on either side means the signal is leaving
        // the range around this interval: the value is flagged, so the merge
        // takes the high range, which saw what happened between the samples.
        let clipped = a.clipped
            || b.clipped
            || before.is_some_and(|p| p.clipped)
            || after.is_some_and(|p| p.clipped);
        let value = match (self.settings.method, before, after) {
            (Interpolation::Cubic, Some(p), Some(q)) if !clipped => {
                lagrange4(&[*p, *a, *b, *q], t_ms)
            }
            _ => lerp(a, b, t_ms),
        };
        Some(Interpolated { value, clipped })
    }
}

/// Interpolates `series` at every instant of `grid_ms` (ascending).
pub fn resample(
    series: &[AxisSample],
    grid_ms: &[f64],
    settings: UpsampleSettings,
) -> Vec<Option<Interpolated>> {
    let mut r = Resampler::new(series, settings);
    grid_ms.iter().map(|&t| r.at(t)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(f: impl Fn(f64) -> f64, axis: usize, records: u64) -> Vec<AxisSample> {
        (1..=records)
            .map(|k| {
                let t = axis_instant_ms(3 * k + 10, axis);
                AxisSample {
                    time_ms: t,
                    value: f(t),
                    clipped: false,
                }
            })
            .collect()
    }

    fn cubic() -> UpsampleSettings {
        UpsampleSettings::default()
    }

    fn linear() -> UpsampleSettings {
        UpsampleSettings {
            method: Interpolation::Linear,
            ..UpsampleSettings::default()
        }
    }

    #[test]
    fn exact_on_its_own_instants_and_for_cubics() {
        let f = |t: f64| 0.001 * t * t * t - 0.2 * t * t + 3.0 * t - 7.0;
        let s = series(f, 0, 40);
        let grid: Vec<f64> = (20..110).map(|t| t as f64).collect();
        for (t, v) in grid.iter().zip(resample(&s, &grid, cubic())) {
            let v = v.unwrap();
            assert!(
                (v.value - f(*t)).abs() < 1e-6 * f(*t).abs().max(1.0),
                "t={t}"
            );
        }
        for (t, v) in grid.iter().zip(resample(&s, &grid, linear())) {
            if (t - 11.0) % 3.0 == 0.0 {
                assert!((v.unwrap().value - f(*t)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn cubic_beats_linear_on_a_sine() {
        let f = |t: f64| (t * 0.05).sin();
        let s = series(f, 1, 300);
        let grid: Vec<f64> = (20..900).map(|t| t as f64).collect();
        let err = |st| {
            resample(&s, &grid, st)
                .iter()
                .zip(&grid)
                .map(|(v, t)| (v.unwrap().value - f(*t)).abs())
                .fold(0.0_f64, f64::max)
        };
        let (el, ec) = (err(linear()), err(cubic()));
        assert!(ec < el / 5.0, "linear {el}, cubic {ec}");
    }

    #[test]
    fn gaps_and_edges_give_none() {
        let mut s = series(|t| t, 2, 20);
        s.drain(8..10); // two lost records: a 9 ms gap
        let gap_mid = (s[7].time_ms + s[8].time_ms) / 2.0;
        let mut r = Resampler::new(&s, cubic());
        assert!(r.at(s[0].time_ms - 1.0).is_none());
        assert!(r.at(gap_mid).is_none());
        assert!(r.at(s[8].time_ms + 1.0).is_some());
        assert!(r.at(s[s.len() - 1].time_ms + 0.5).is_none());
    }

    #[test]
    fn clipping_flags_the_neighbouring_intervals() {
        let mut s = series(|t| t, 0, 12);
        s[5].clipped = true;
        let flagged = |t: f64| resample(&s, &[t], cubic())[0].unwrap().clipped;
        // Intervals 3–4 and 6–7 have the clipped sample as an outer
        // neighbour, 4–5 and 5–6 as an end; 2–3 and 7–8 are clear.
        for x in &s[3..7] {
            assert!(flagged(x.time_ms + 1.0), "interval from {}", x.time_ms);
        }
        assert!(!flagged(s[2].time_ms + 1.0));
        assert!(!flagged(s[7].time_ms + 1.0));
        // On a sample instant only the sample itself counts.
        assert!(!flagged(s[4].time_ms));
    }
}
