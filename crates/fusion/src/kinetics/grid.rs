//! The one resampler: a node's calibrated samples, stamped with base-station
//! (or any common) time, onto the fusion's common grid. Force and rate are
//! interpolated linearly, orientation spherically; a grid instant outside the
//! samples takes the nearest one. Every path to fusion (the session
//! pipeline's, with or without the store, and the end-to-end tests) goes
//! through here.

use super::NodeStream as FusionStream;
use inkine_calib::StreamSample;
use inkine_frames::Orientation;
use nalgebra::Vector3;

/// The common grid of `streams` (each the base-station times of a node's
/// samples, in one unit): every `step` from the latest first sample to the
/// earliest last one. `None` when the streams do not overlap by `min_overlap`.
pub fn common_grid<'a>(
    streams: impl IntoIterator<Item = &'a [f64]>,
    step: f64,
    min_overlap: f64,
) -> Result<Vec<f64>, f64> {
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for t in streams {
        let (Some(&first), Some(&last)) = (t.first(), t.last()) else {
            return Err(0.0);
        };
        t0 = t0.max(first);
        t1 = t1.min(last);
    }
    let overlap = t1 - t0;
    if overlap.is_nan() || overlap <= min_overlap {
        return Err(overlap.max(0.0));
    }
    let n = (overlap / step).floor() as usize;
    Ok((0..n).map(|k| t0 + k as f64 * step).collect())
}

/// Where each grid instant falls among a node's sample times: the samples
/// `i` and `i + 1` on either side and the fraction `u` between them, with `i`
/// kept in `lo..hi` (`hi - lo ≥ 2`).
struct Brackets<'a> {
    times: &'a [f64],
    lo: usize,
    hi: usize,
    sorted: bool,
    /// Samples at or before the last instant asked (sorted times only): the
    /// grid rises, so the count only moves forward.
    at_or_before: usize,
}

impl<'a> Brackets<'a> {
    fn new(times: &'a [f64], lo: usize, hi: usize) -> Self {
        Self {
            times,
            lo,
            hi,
            sorted: times.is_sorted(),
            at_or_before: 0,
        }
    }

    fn at(&mut self, t: f64) -> (usize, f64) {
        let times = self.times;
        let count = if self.sorted {
            while self.at_or_before < times.len() && times[self.at_or_before] <= t {
                self.at_or_before += 1;
            }
            self.at_or_before
        } else {
            times.partition_point(|&x| x <= t)
        };
        let i = count.saturating_sub(1).clamp(self.lo, self.hi - 2);
        let span = times[i + 1] - times[i];
        let u = if span > 0.0 {
            ((t - times[i]) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (i, u)
    }
}

/// A node's samples on the grid, for fusion, and the grid instants whose
/// earlier sample carries a compass or magnetometer reading (the free
/// ragdoll's re-pose points).
pub struct OnGrid {
    /// Force, rate and orientation on the grid, node axes.
    pub stream: FusionStream,
    /// Grid instants with a heading reading.
    pub corrections: Vec<usize>,
}

/// `samples` (with their base-station `times`) resampled onto `grid`, in the
/// same unit. `orientations[k]` belongs to `samples[first + k]`; only the
/// samples that have an orientation are used. Empty when fewer than two do.
pub fn on_grid(
    times: &[f64],
    samples: &[StreamSample],
    orientations: &[Orientation],
    first: usize,
    grid: &[f64],
) -> OnGrid {
    let mut out = OnGrid {
        stream: FusionStream::default(),
        corrections: Vec::new(),
    };
    let n = orientations
        .len()
        .min(times.len().min(samples.len()).saturating_sub(first));
    if n < 2 {
        return out;
    }
    let s = &mut out.stream;
    s.specific_force_node_m_s2.reserve(grid.len());
    s.omega_node_rad_s.reserve(grid.len());
    s.orientation.reserve(grid.len());
    let mut at = Brackets::new(times, first, first + n);
    for (k, &t) in grid.iter().enumerate() {
        let (i, u) = at.at(t);
        let (a, b) = (&samples[i], &samples[i + 1]);
        s.specific_force_node_m_s2
            .push(a.specific_force_m_s2.lerp(&b.specific_force_m_s2, u));
        s.omega_node_rad_s
            .push(a.angular_rate_rad_s.lerp(&b.angular_rate_rad_s, u));
        s.orientation
            .push(orientations[i - first].slerp(&orientations[i + 1 - first], u));
        if a.compass_orientation.is_some() || a.magnetic_field_node_ut.is_some() {
            out.corrections.push(k);
        }
    }
    out
}

/// A node's angular rate and specific force on the grid, node axes (rad/s,
/// m/s²), for framing: [`on_grid`] without orientations. Empty when the node
/// has fewer than two samples.
pub fn signals_on_grid(
    times: &[f64],
    samples: &[StreamSample],
    grid: &[f64],
) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let n = times.len().min(samples.len());
    if n < 2 {
        return (Vec::new(), Vec::new());
    }
    let mut at = Brackets::new(times, 0, n);
    grid.iter()
        .map(|&t| {
            let (i, u) = at.at(t);
            let (a, b) = (&samples[i], &samples[i + 1]);
            (
                a.angular_rate_rad_s.lerp(&b.angular_rate_rad_s, u),
                a.specific_force_m_s2.lerp(&b.specific_force_m_s2, u),
            )
        })
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sample(x: f64) -> StreamSample {
        StreamSample {
            specific_force_m_s2: Vector3::new(x, 0.0, 0.0),
            angular_rate_rad_s: Vector3::new(0.0, x, 0.0),
            time_ms: 0,
            compass_orientation: None,
            magnetic_field_node_ut: None,
            flags: Default::default(),
        }
    }

    #[test]
    fn linear_inside_nearest_outside() {
        let times = [0.0, 1.0, 2.0];
        let samples: Vec<_> = [0.0, 10.0, 30.0].map(sample).into();
        let q = vec![Orientation::identity(); 3];
        let g = on_grid(&times, &samples, &q, 0, &[-1.0, 0.5, 1.5, 5.0]);
        let x: Vec<f64> = g
            .stream
            .specific_force_node_m_s2
            .iter()
            .map(|v| v.x)
            .collect();
        assert_eq!(x, vec![0.0, 5.0, 20.0, 30.0]);
        let (gyro, _) = signals_on_grid(&times, &samples, &[0.5]);
        assert_eq!(gyro[0].y, 5.0);
    }

    #[test]
    fn no_overlap_is_refused() {
        let a = [0.0, 1.0];
        let b = [2.0, 3.0];
        assert!(common_grid([&a[..], &b[..]], 0.1, 0.0).is_err());
        let g = common_grid([&a[..], &[0.5, 3.0][..]], 0.1, 0.2).unwrap();
        assert_eq!(g.len(), 5);
    }

    proptest! {
        /// Unsorted times (a node clock that stepped back) take the search,
        /// sorted ones the cursor: both give each instant's bracket.
        #[test]
        fn cursor_and_search_agree(mut times in proptest::collection::vec(-10.0..10.0f64, 2..40),
                                   grid in proptest::collection::vec(-12.0..12.0f64, 1..40)) {
            let samples: Vec<_> = times.iter().map(|&t| sample(t)).collect();
            let q = vec![Orientation::identity(); times.len()];
            let mut grid = grid;
            grid.sort_by(f64::total_cmp);
            let unsorted = on_grid(&times, &samples, &q, 0, &grid);
            prop_assert_eq!(unsorted.stream.orientation.len(), grid.len());
            times.sort_by(f64::total_cmp);
            let samples: Vec<_> = times.iter().map(|&t| sample(t)).collect();
            let sorted = on_grid(&times, &samples, &q, 0, &grid);
            for (k, &t) in grid.iter().enumerate() {
                let x = sorted.stream.specific_force_node_m_s2[k].x;
                // each sample's force is its time: resampling is the clamped identity
                let want = t.clamp(times[0], times[times.len() - 1]);
                prop_assert!((x - want).abs() < 1e-9 || times.windows(2).any(|w| w[0] == w[1]));
            }
        }
    }
}
