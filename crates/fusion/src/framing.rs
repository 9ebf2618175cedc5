//! Gesture framing (thesis 4.1.2 and its Skeleton class): where a pitch or swing starts
//! and ends.
//!
//! From the peak angular rate, step back in time to the nearest instant where the node
//! is at rest: over a short window ending there, the RMS of the specific force is
//! within a tolerance of g and the RMS angular rate is near zero. If no such instant
//! exists, widen the tolerance step by step up to a maximum (50 %) and then give up
//! with an error that says so; the same forward in time for the end. Stepping back from
//! the peak rather than forward from the recording's start finds the rest closest to
//! the motion, so the least gyro drift accumulates before it. Works per node and for
//! the whole body (every node at rest at once).
//!
//! The magnitude test alone is blind to horizontal acceleration: a push of a m/s²
//! across gravity changes |f| only by a²/2g, so a node that starts a stride or a
//! wind-up with a 3 m/s² sideways acceleration still reads within 5 % of g, and its
//! accelerometer then points 17° away from up. So each boundary is refined inside
//! the rest found: against the specific force and rate of the rest just beyond the
//! window (its cleanest part), the boundary moves to the last instant (first, at the
//! end) at which the spike-filtered specific-force vector still lies within the same
//! tolerance × g of its rest value and the rate within the rate tolerance, on every
//! node. That is where the motion actually departs, and an orientation taken from
//! gravity there is one at rest.

use inkine_frames::{CompassFrame, Orientation, world};
use nalgebra::Vector3;
use thiserror::Error;

use crate::orientation::{HeadingInput, orientation_at_rest};

/// How framing decides rest and motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramingSettings {
    /// Sample rate of the streams, Hz. Default 1000.
    pub sample_rate_hz: f64,
    /// The rest window, s: the RMS values are taken over this many seconds ending (at
    /// the start) or beginning (at the end) at the candidate instant. Default 0.05 s.
    pub rest_window_s: f64,
    /// First tolerance on |RMS(|f|) − g| / g. Default 0.01 (the thesis' 1 %).
    pub initial_tolerance: f64,
    /// Each widening multiplies the tolerance by this. Default 2.
    pub tolerance_growth: f64,
    /// Largest tolerance tried before the error. Default 0.5.
    pub max_tolerance: f64,
    /// RMS angular rate allowed at rest per unit of tolerance, rad/s: at 1 % the rate
    /// must be below 0.01 × this. Default 10 rad/s (0.1 rad/s ≈ 5.7 °/s at 1 %).
    pub rest_rate_per_tolerance_rad_s: f64,
    /// A gesture's peak angular rate must exceed this, rad/s; smaller peaks are not
    /// gestures. Default 5 rad/s (286 °/s).
    pub min_peak_rate_rad_s: f64,
    /// A pause shorter than this, s, does not end a gesture: if motion above a fifth
    /// of the minimum peak rate resumes within it, the gesture goes on (a pitch's
    /// follow-through after a momentary stop, a swing's hold at the finish before the
    /// bat comes back, 0.7–0.8 s in the simulator). Default 1 s.
    pub min_rest_s: f64,
    /// Refine each boundary with the specific-force vector (see the module docs).
    /// Default true.
    pub refine_boundaries: bool,
}

impl Default for FramingSettings {
    fn default() -> Self {
        Self {
            sample_rate_hz: 1000.0,
            rest_window_s: 0.05,
            initial_tolerance: 0.01,
            tolerance_growth: 2.0,
            max_tolerance: 0.5,
            rest_rate_per_tolerance_rad_s: 10.0,
            min_peak_rate_rad_s: 5.0,
            min_rest_s: 1.0,
            refine_boundaries: true,
        }
    }
}

/// One node's calibrated streams on a common sample grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeSignals<'a> {
    /// Angular rate, rad/s, node axes.
    pub gyro_rad_s: &'a [Vector3<f64>],
    /// Specific force, m/s², node axes.
    pub acc_m_s2: &'a [Vector3<f64>],
}

/// A framed gesture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gesture {
    /// Last sample at rest before the motion.
    pub start: usize,
    /// Sample of the peak angular rate.
    pub peak: usize,
    /// First sample at rest after the motion.
    pub end: usize,
    /// Tolerance that was needed to find the start.
    pub start_tolerance: f64,
    /// Tolerance that was needed to find the end.
    pub end_tolerance: f64,
}

/// Why a gesture could not be framed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FramingError {
    /// The streams are empty, of different lengths, or not finite.
    #[error("bad input: {0}")]
    BadInput(&'static str),
    /// Nothing moved faster than the minimum peak rate.
    #[error("no gesture: the peak angular rate {peak_rad_s:.3} rad/s is below {min_rad_s} rad/s")]
    NoGesture {
        /// The largest rate found.
        peak_rad_s: f64,
        /// The threshold.
        min_rad_s: f64,
    },
    /// No rest before the peak, even at the largest tolerance.
    #[error("no rest before the peak at sample {peak}: not even within {max_tolerance:.0e} of g")]
    NoRestBefore {
        /// The peak sample.
        peak: usize,
        /// The largest tolerance tried.
        max_tolerance: f64,
    },
    /// No rest after the peak, even at the largest tolerance.
    #[error("no rest after the peak at sample {peak}: not even within {max_tolerance:.0e} of g")]
    NoRestAfter {
        /// The peak sample.
        peak: usize,
        /// The largest tolerance tried.
        max_tolerance: f64,
    },
    /// The heading or gravity at the start could not give an orientation.
    #[error("no initial orientation: the specific force at rest is zero or not finite")]
    NoInitialOrientation,
}

/// Half-width of the filter on the specific force used to refine boundaries, s: an
/// interquartile mean, which drops LED spikes (one sample, spread to a few by the
/// 333 Hz low-range upsampling) and averages the quantisation (one LSB of the low
/// range, 0.11 m/s², is more than 1 % of g), short against the onset of motion.
const REFINE_FILTER_HALF_S: f64 = 0.01;

/// Prefix sums of |f|² and |ω|² over every node, for O(1) window RMS, and the
/// spike-filtered vectors for the boundary refinement.
struct RestIndex {
    acc_sq: Vec<Vec<f64>>,
    gyro_sq: Vec<Vec<f64>>,
    rate: Vec<f64>,
    len: usize,
    /// Per node: the specific force, per-axis running interquartile mean.
    acc_filtered: Vec<Vec<Vector3<f64>>>,
    /// Per node: prefix sums of the angular rate vector.
    gyro_sum: Vec<Vec<Vector3<f64>>>,
    /// Half-width of the median and of the rate mean, samples.
    half: usize,
}

/// One node's rest values, against which a boundary is refined.
struct Reference {
    /// Mean filtered specific force, m/s².
    acc_m_s2: Vector3<f64>,
    /// Mean squared distance of the filtered specific force from that mean, m²/s⁴.
    acc_noise_sq: f64,
    /// Mean angular rate (the gyro's bias, at rest), rad/s.
    gyro_rad_s: Vector3<f64>,
}

/// Per-axis running interquartile mean of `v` over `i − half ..= i + half` (clipped
/// at the ends): the mean of the middle half of the sorted values.
fn running_trimmed_mean(v: &[Vector3<f64>], half: usize) -> Vec<Vector3<f64>> {
    let mut buf: Vec<f64> = Vec::with_capacity(2 * half + 1);
    (0..v.len())
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(half), (i + half + 1).min(v.len()));
            Vector3::from_fn(|axis, _| {
                buf.clear();
                buf.extend(v[lo..hi].iter().map(|x| x[axis]));
                buf.sort_unstable_by(f64::total_cmp);
                let q = buf.len() / 4;
                let mid = &buf[q..buf.len() - q];
                mid.iter().sum::<f64>() / mid.len() as f64
            })
        })
        .collect()
}

impl RestIndex {
    fn new(nodes: &[NodeSignals<'_>], s: &FramingSettings) -> Result<Self, FramingError> {
        let len = nodes
            .first()
            .ok_or(FramingError::BadInput("no nodes"))?
            .gyro_rad_s
            .len();
        if len == 0 {
            return Err(FramingError::BadInput("empty streams"));
        }
        let mut acc_sq = Vec::with_capacity(nodes.len());
        let mut gyro_sq = Vec::with_capacity(nodes.len());
        let mut rate = vec![0.0f64; len];
        for n in nodes {
            if n.gyro_rad_s.len() != len || n.acc_m_s2.len() != len {
                return Err(FramingError::BadInput("streams of different lengths"));
            }
            let mut a = Vec::with_capacity(len + 1);
            let mut g = Vec::with_capacity(len + 1);
            a.push(0.0);
            g.push(0.0);
            for i in 0..len {
                let fa = n.acc_m_s2[i].norm_squared();
                let fg = n.gyro_rad_s[i].norm_squared();
                if !(fa.is_finite() && fg.is_finite()) {
                    return Err(FramingError::BadInput("non-finite sample"));
                }
                a.push(a[i] + fa);
                g.push(g[i] + fg);
                rate[i] = rate[i].max(fg.sqrt());
            }
            acc_sq.push(a);
            gyro_sq.push(g);
        }
        let half = if s.refine_boundaries {
            ((REFINE_FILTER_HALF_S * s.sample_rate_hz).round() as usize).max(1)
        } else {
            0
        };
        let (mut acc_filtered, mut gyro_sum) = (Vec::new(), Vec::new());
        if s.refine_boundaries {
            for n in nodes {
                acc_filtered.push(running_trimmed_mean(n.acc_m_s2, half));
                let mut sum = Vec::with_capacity(len + 1);
                sum.push(Vector3::zeros());
                for (i, w) in n.gyro_rad_s.iter().enumerate() {
                    sum.push(sum[i] + w);
                }
                gyro_sum.push(sum);
            }
        }
        Ok(Self {
            acc_sq,
            gyro_sq,
            rate,
            len,
            acc_filtered,
            gyro_sum,
            half,
        })
    }

    /// Mean rate vector of node `n` over `lo..hi`.
    fn mean_gyro(&self, n: usize, lo: usize, hi: usize) -> Vector3<f64> {
        (self.gyro_sum[n][hi] - self.gyro_sum[n][lo]) / (hi - lo).max(1) as f64
    }

    /// Node `n`'s rest values over `lo..hi`, the reference a boundary is refined
    /// against.
    fn reference(&self, n: usize, lo: usize, hi: usize) -> Reference {
        let f = &self.acc_filtered[n][lo..hi];
        let count = f.len().max(1) as f64;
        let mean = f.iter().sum::<Vector3<f64>>() / count;
        let noise_sq = f.iter().map(|x| (x - mean).norm_squared()).sum::<f64>() / count;
        Reference {
            acc_m_s2: mean,
            acc_noise_sq: noise_sq,
            gyro_rad_s: self.mean_gyro(n, lo, hi),
        }
    }

    /// Node `n` still at its rest values at sample `i`, within `tol`. The squared
    /// distance of the filtered specific force from the reference is taken net of the
    /// filtered signal's own scatter at rest (at most (tol·g)² of it), so that sensor
    /// noise does not read as motion and move the boundary outwards.
    fn near_reference(
        &self,
        n: usize,
        i: usize,
        r: &Reference,
        tol: f64,
        s: &FramingSettings,
    ) -> bool {
        let lim = tol * world::STANDARD_GRAVITY_M_S2;
        let (lo, hi) = (
            i.saturating_sub(self.half),
            (i + self.half + 1).min(self.len),
        );
        let d_sq = (self.acc_filtered[n][i] - r.acc_m_s2).norm_squared();
        d_sq - r.acc_noise_sq.min(lim * lim) <= lim * lim
            && (self.mean_gyro(n, lo, hi) - r.gyro_rad_s).norm()
                <= tol * s.rest_rate_per_tolerance_rad_s
    }

    /// How many window lengths a boundary may move while being refined: up to the
    /// minimum rest.
    fn refine_steps(&self, s: &FramingSettings) -> usize {
        ((s.min_rest_s * s.sample_rate_hz).round() as usize / self.window(s)).max(1)
    }

    /// The start refined against the rest before it, per node, the whole body's being
    /// the earliest node's. The reference is the window just before the rest window
    /// found (`start + 1 − w ..= start`), or that window itself at the edge of the
    /// search; the node's start becomes the last sample, stepping back from one window
    /// past it (never past the peak), still at the reference's values. When no sample
    /// is, the motion departed earlier, slowly (or the reference is still moving): the
    /// search moves back by a window and repeats, at most over the minimum rest, within
    /// which [`frame_in`] has made sure no fast motion lies. Refining per node and
    /// taking the earliest keeps one node's noise from moving the others' boundary.
    fn refine_start(
        &self,
        floor: usize,
        start: usize,
        peak: usize,
        tol: f64,
        s: &FramingSettings,
    ) -> usize {
        if !s.refine_boundaries {
            return start;
        }
        let w = self.window(s);
        let node_start = |n: usize| {
            let mut b = start;
            for _ in 0..self.refine_steps(s) {
                let own = b + 1 - w;
                let (r_lo, r_hi) = if own >= floor + w {
                    (own - w, own)
                } else {
                    (own, b + 1)
                };
                let reference = self.reference(n, r_lo, r_hi);
                let top = (b + w).min(peak).min(self.len - 1);
                if let Some(i) = (r_hi.min(top)..=top)
                    .rev()
                    .find(|&i| self.near_reference(n, i, &reference, tol, s))
                {
                    return i;
                }
                if r_hi == b + 1 {
                    break;
                }
                b = own - 1;
            }
            b
        };
        (0..self.acc_filtered.len())
            .map(node_start)
            .min()
            .unwrap_or(start)
    }

    /// The end refined like [`RestIndex::refine_start`], forward in time: per node,
    /// against the window after the rest window found (`end .. end + w`), the first
    /// sample from one window before it (never before the peak) at the reference's
    /// values, the search moving on by a window while there is none; the whole body's
    /// end is the latest node's.
    fn refine_end(
        &self,
        peak: usize,
        end: usize,
        ceil: usize,
        tol: f64,
        s: &FramingSettings,
    ) -> usize {
        if !s.refine_boundaries {
            return end;
        }
        let w = self.window(s);
        let node_end = |n: usize| {
            let mut b = end;
            for _ in 0..self.refine_steps(s) {
                let next = b + w;
                let (r_lo, r_hi) = if next + w <= ceil {
                    (next, next + w)
                } else {
                    (b, next)
                };
                let reference = self.reference(n, r_lo, r_hi);
                let bottom = b.saturating_sub(w).max(peak);
                if let Some(i) = (bottom..r_lo.max(bottom + 1))
                    .find(|&i| self.near_reference(n, i, &reference, tol, s))
                {
                    return i;
                }
                if r_lo == b {
                    break;
                }
                b = next;
            }
            b
        };
        (0..self.acc_filtered.len())
            .map(node_end)
            .max()
            .unwrap_or(end)
    }

    /// Every node at rest over samples `lo..hi` at tolerance `tol`.
    fn at_rest(&self, lo: usize, hi: usize, tol: f64, s: &FramingSettings) -> bool {
        let n = (hi - lo) as f64;
        let g = world::STANDARD_GRAVITY_M_S2;
        let max_rate = tol * s.rest_rate_per_tolerance_rad_s;
        self.acc_sq.iter().zip(&self.gyro_sq).all(|(a, w)| {
            let acc_rms = ((a[hi] - a[lo]) / n).sqrt();
            let rate_rms = ((w[hi] - w[lo]) / n).sqrt();
            (acc_rms - g).abs() <= tol * g && rate_rms <= max_rate
        })
    }

    fn window(&self, s: &FramingSettings) -> usize {
        ((s.rest_window_s * s.sample_rate_hz).round() as usize).clamp(1, self.len)
    }

    /// The tolerances to try, in order.
    fn tolerances(s: &FramingSettings) -> impl Iterator<Item = f64> + '_ {
        let growth = s.tolerance_growth.max(1.01);
        let mut t = s.initial_tolerance.max(1e-6);
        let mut done = false;
        core::iter::from_fn(move || {
            if done {
                return None;
            }
            let out = t.min(s.max_tolerance);
            done = out >= s.max_tolerance;
            t *= growth;
            Some(out)
        })
    }

    /// Nearest rest instant at or before `peak` within `floor..`: the last sample of the
    /// first rest window found stepping back.
    fn rest_before(&self, floor: usize, peak: usize, s: &FramingSettings) -> Option<(usize, f64)> {
        let w = self.window(s);
        Self::tolerances(s).find_map(|tol| {
            (floor + w..=peak + 1)
                .rev()
                .find(|&hi| self.at_rest(hi - w, hi, tol, s))
                .map(|hi| (hi - 1, tol))
        })
    }

    /// Nearest rest instant at or after `peak` before `ceil`: the first sample of the
    /// first rest window found stepping forward.
    fn rest_after(&self, peak: usize, ceil: usize, s: &FramingSettings) -> Option<(usize, f64)> {
        let w = self.window(s);
        Self::tolerances(s).find_map(|tol| {
            (peak..=ceil.saturating_sub(w))
                .find(|&lo| self.at_rest(lo, lo + w, tol, s))
                .map(|lo| (lo, tol))
        })
    }

    fn peak_in(&self, lo: usize, hi: usize) -> (usize, f64) {
        (lo..hi).fold((lo, f64::NEG_INFINITY), |best, i| {
            if self.rate[i] > best.1 {
                (i, self.rate[i])
            } else {
                best
            }
        })
    }
}

/// Frames the single gesture around the largest angular rate of any node.
///
/// # Errors
/// [`FramingError::BadInput`], [`FramingError::NoGesture`], or the rest before or after
/// the peak not found even at [`FramingSettings::max_tolerance`].
pub fn frame_gesture(
    nodes: &[NodeSignals<'_>],
    s: &FramingSettings,
) -> Result<Gesture, FramingError> {
    let index = RestIndex::new(nodes, s)?;
    frame_in(&index, 0, index.len, s)
}

fn frame_in(
    index: &RestIndex,
    lo: usize,
    hi: usize,
    s: &FramingSettings,
) -> Result<Gesture, FramingError> {
    let (peak, rate) = index.peak_in(lo, hi);
    if rate.is_nan() || rate < s.min_peak_rate_rad_s {
        return Err(FramingError::NoGesture {
            peak_rad_s: rate.max(0.0),
            min_rad_s: s.min_peak_rate_rad_s,
        });
    }
    let (start, start_tolerance) =
        index
            .rest_before(lo, peak, s)
            .ok_or(FramingError::NoRestBefore {
                peak,
                max_tolerance: s.max_tolerance,
            })?;
    let no_after = FramingError::NoRestAfter {
        peak,
        max_tolerance: s.max_tolerance,
    };
    let (mut end, mut end_tolerance) = index.rest_after(peak, hi, s).ok_or(no_after.clone())?;
    let (mut start, mut start_tolerance) = (start, start_tolerance);
    let gap = (s.min_rest_s * s.sample_rate_hz).round() as usize;
    let moving = |i: &usize| index.rate[*i] > 0.2 * s.min_peak_rate_rad_s;
    // Motion resuming within the minimum rest continues the gesture.
    while let Some(resume) = (end..(end + gap).min(hi)).find(moving) {
        (end, end_tolerance) = index.rest_after(resume, hi, s).ok_or(no_after.clone())?;
    }
    while let Some(resume) = (start.saturating_sub(gap).max(lo)..start)
        .rev()
        .find(moving)
    {
        match index.rest_before(lo, resume, s) {
            Some(found) => (start, start_tolerance) = found,
            None => break,
        }
    }
    Ok(Gesture {
        start: index.refine_start(lo, start, peak, start_tolerance, s),
        peak,
        end: index.refine_end(peak, end, hi, end_tolerance, s),
        start_tolerance,
        end_tolerance,
    })
}

/// Frames every gesture of a session: repeatedly the largest remaining peak, framed
/// inside the stretch between its neighbours, until no peak exceeds
/// [`FramingSettings::min_peak_rate_rad_s`]. Returned in time order. A peak whose rest
/// cannot be found is skipped (its stretch is left out of further searches).
///
/// # Errors
/// [`FramingError::BadInput`] only.
pub fn find_gestures(
    nodes: &[NodeSignals<'_>],
    s: &FramingSettings,
) -> Result<Vec<Gesture>, FramingError> {
    let index = RestIndex::new(nodes, s)?;
    let mut found: Vec<Gesture> = Vec::new();
    // Stretches still to search, as half-open ranges.
    let mut todo = vec![(0usize, index.len)];
    while let Some((lo, hi)) = todo.pop() {
        if hi <= lo + 1 {
            continue;
        }
        match frame_in(&index, lo, hi, s) {
            Ok(g) => {
                todo.push((lo, g.start + 1));
                todo.push((g.end, hi));
                found.push(g);
            }
            Err(
                FramingError::NoRestBefore { peak, .. } | FramingError::NoRestAfter { peak, .. },
            ) => {
                // Drop the unframable motion around this peak: search either side of
                // the motion, bounded by where the rate falls under the threshold.
                let mut a = peak;
                while a > lo && index.rate[a] >= s.min_peak_rate_rad_s * 0.1 {
                    a -= 1;
                }
                let mut b = peak;
                while b + 1 < hi && index.rate[b] >= s.min_peak_rate_rad_s * 0.1 {
                    b += 1;
                }
                todo.push((lo, a));
                todo.push((b + 1, hi));
            }
            Err(_) => {}
        }
    }
    found.sort_by_key(|g| g.start);
    Ok(found)
}

/// The node's orientation at a gesture's start: gravity from the mean specific force
/// over the rest window ending at `start`, heading from the given reference.
///
/// # Errors
/// [`FramingError::BadInput`] for a start outside the stream;
/// [`FramingError::NoInitialOrientation`] when the mean specific force is zero.
pub fn initial_orientation(
    node: &NodeSignals<'_>,
    start: usize,
    heading: Option<&HeadingInput>,
    compass_frame: &CompassFrame,
    s: &FramingSettings,
) -> Result<Orientation, FramingError> {
    if start >= node.acc_m_s2.len() {
        return Err(FramingError::BadInput("start outside the stream"));
    }
    let w = ((s.rest_window_s * s.sample_rate_hz).round() as usize).clamp(1, start + 1);
    let window = &node.acc_m_s2[start + 1 - w..=start];
    let mean = window.iter().sum::<Vector3<f64>>() / w as f64;
    orientation_at_rest(&mean, heading, compass_frame).ok_or(FramingError::NoInitialOrientation)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rest, then a bump of angular rate from `t0` lasting `dur` samples, then rest.
    fn session(
        len: usize,
        bumps: &[(usize, usize, f64)],
    ) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let mut gyro = vec![Vector3::zeros(); len];
        let mut acc = vec![Vector3::new(0.0, 9.80665, 0.0); len];
        for &(t0, dur, peak) in bumps {
            for i in 0..dur {
                let u = i as f64 / dur as f64;
                let w = peak * (core::f64::consts::PI * u).sin().powi(2);
                gyro[t0 + i] = Vector3::new(0.0, w, 0.0);
                acc[t0 + i] = Vector3::new(0.3 * w, 9.80665 + 0.5 * w, 0.0);
            }
        }
        (gyro, acc)
    }

    #[test]
    fn frames_a_bump_within_a_few_samples() {
        let (g, a) = session(3000, &[(1200, 400, 30.0)]);
        let n = [NodeSignals {
            gyro_rad_s: &g,
            acc_m_s2: &a,
        }];
        let f = frame_gesture(&n, &FramingSettings::default()).unwrap();
        assert_eq!(f.peak, 1400);
        assert!((1190..=1215).contains(&f.start), "start {}", f.start);
        assert!((1585..=1600).contains(&f.end), "end {}", f.end);
        assert_eq!(f.start_tolerance, 0.01);
    }

    #[test]
    fn refinement_finds_a_sideways_push_the_magnitude_test_misses() {
        // A push across gravity growing like t² for 80 ms before the rotation starts
        // (2 m/s² sideways when it does: |f| only 2 % above g), held through it and
        // decaying like it over 80 ms after the rotation stops, plus quantisation-sized noise and an LED-like
        // spike in the rest before.
        let (mut g, mut a) = session(3000, &[(1200, 400, 30.0)]);
        let ramp = 80usize;
        for i in 0..ramp {
            let u = (i + 1) as f64 / ramp as f64;
            a[1200 - ramp + i].x += 2.0 * u * u;
            a[1600 + ramp - 1 - i].x += 2.0 * u * u;
        }
        for v in &mut a[1200..1600] {
            v.x += 2.0;
        }
        for (k, v) in a.iter_mut().enumerate() {
            v.z += 0.03 * ((k * 7919 % 13) as f64 - 6.0) / 6.0;
        }
        a[1050].y += 3.0;
        g[1050].x += 0.05;
        let n = [NodeSignals {
            gyro_rad_s: &g,
            acc_m_s2: &a,
        }];
        let refined = frame_gesture(&n, &FramingSettings::default()).unwrap();
        let plain = frame_gesture(
            &n,
            &FramingSettings {
                refine_boundaries: false,
                ..FramingSettings::default()
            },
        )
        .unwrap();
        // The push leaves 1 % of g (0.098 m/s²) at u² = 0.049, sample 1138; it is back
        // within it at 1661.
        assert!(refined.start.abs_diff(1137) <= 5, "{refined:?}");
        assert!(refined.end.abs_diff(1662) <= 5, "{refined:?}");
        assert!(plain.start > 1150 && plain.end < 1650, "{plain:?}");
    }

    #[test]
    fn widens_the_tolerance_and_then_fails() {
        let (g, mut a) = session(2000, &[(800, 400, 30.0)]);
        // Before the gesture the node sits at 1.05 g (a 5 % miscalibration).
        for v in a.iter_mut().take(800) {
            *v *= 1.05;
        }
        let n = [NodeSignals {
            gyro_rad_s: &g,
            acc_m_s2: &a,
        }];
        let f = frame_gesture(&n, &FramingSettings::default()).unwrap();
        // Windows straddling the gesture's first samples mix 1.05 g with 1 g, so the
        // tolerance that finds them lies between the two steps around 5 %.
        assert!(
            f.start_tolerance >= 0.04 && f.start_tolerance <= 0.08,
            "{}",
            f.start_tolerance
        );
        assert!(f.start.abs_diff(800) <= 30, "{f:?}");
        assert_eq!(f.end_tolerance, 0.01);
        // Everything up to the peak at twice g: no rest even at 50 %.
        for v in a.iter_mut().take(1001) {
            *v *= 2.0;
        }
        let n = [NodeSignals {
            gyro_rad_s: &g,
            acc_m_s2: &a,
        }];
        assert!(matches!(
            frame_gesture(&n, &FramingSettings::default()),
            Err(FramingError::NoRestBefore { peak: 1000, .. })
        ));
    }

    #[test]
    fn finds_every_gesture_and_none_at_rest() {
        let bumps = [(500, 300, 20.0), (2000, 250, 40.0), (4000, 350, 12.0)];
        let (g, a) = session(5000, &bumps);
        let n = [NodeSignals {
            gyro_rad_s: &g,
            acc_m_s2: &a,
        }];
        let found = find_gestures(&n, &FramingSettings::default()).unwrap();
        assert_eq!(found.len(), 3);
        for (f, b) in found.iter().zip(&bumps) {
            assert!(
                f.start.abs_diff(b.0) <= 20 && f.end.abs_diff(b.0 + b.1) <= 20,
                "{f:?}"
            );
        }
        let (g, a) = session(3000, &[]);
        let n = [NodeSignals {
            gyro_rad_s: &g,
            acc_m_s2: &a,
        }];
        assert!(
            find_gestures(&n, &FramingSettings::default())
                .unwrap()
                .is_empty()
        );
        assert!(matches!(
            frame_gesture(&n, &FramingSettings::default()),
            Err(FramingError::NoGesture { .. })
        ));
    }

    #[test]
    fn whole_body_needs_every_node_at_rest() {
        let (g1, a1) = session(3000, &[(1000, 400, 30.0)]);
        // A second node starts moving earlier and stops later.
        let (g2, a2) = session(3000, &[(900, 700, 8.0)]);
        let both = [
            NodeSignals {
                gyro_rad_s: &g1,
                acc_m_s2: &a1,
            },
            NodeSignals {
                gyro_rad_s: &g2,
                acc_m_s2: &a2,
            },
        ];
        let s = FramingSettings::default();
        let f = frame_gesture(&both, &s).unwrap();
        let alone = frame_gesture(&both[..1], &s).unwrap();
        let other = frame_gesture(&both[1..], &s).unwrap();
        assert_eq!(f.peak, alone.peak);
        assert!(
            f.start < alone.start && f.end > alone.end,
            "{f:?} vs {alone:?}"
        );
        assert_eq!((f.start, f.end), (other.start, other.end));
    }

    #[test]
    fn bad_input_is_an_error() {
        let g = vec![Vector3::zeros(); 10];
        let a = vec![Vector3::zeros(); 9];
        let n = [NodeSignals {
            gyro_rad_s: &g,
            acc_m_s2: &a,
        }];
        assert!(matches!(
            frame_gesture(&n, &FramingSettings::default()),
            Err(FramingError::BadInput(_))
        ));
        assert!(matches!(
            frame_gesture(&[], &FramingSettings::default()),
            Err(FramingError::BadInput(_))
        ));
    }
}
