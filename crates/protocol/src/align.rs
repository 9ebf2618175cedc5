//! Aligning nodes on the base station's clock (host side).
//!
//! Every node logs the beacons it hears as [`Meta::BeaconSync`] records: its
//! own time of reception against the base time the beacon carried. A
//! [`NodeClock`] fits base time against node time by least squares in a
//! sliding window, so crystal drift that changes with temperature over a
//! two-hour session is followed; outside the beacons it extrapolates the
//! whole-session fit.

use crate::decoder::TimedRecord;
use crate::record::{Meta, Record};
use crate::time::{ClockFit, ClockMap, unwrap_near};
use std::collections::BTreeMap;

/// Default half-width of the sliding fit window: 5 s of beacons.
pub const DEFAULT_WINDOW_MS: u64 = 5_000;

/// Collects beacon pairs per node while a log is decoded.
#[derive(Debug, Clone)]
pub struct Aligner {
    window_ms: u64,
    nodes: BTreeMap<u8, Vec<(u64, u64)>>,
}

impl Default for Aligner {
    fn default() -> Self {
        Self::new(DEFAULT_WINDOW_MS)
    }
}

impl Aligner {
    /// An aligner whose local fits use beacons within ±`window_ms`.
    pub fn new(window_ms: u64) -> Self {
        Self {
            window_ms: window_ms.max(1),
            nodes: BTreeMap::new(),
        }
    }

    /// Adds one beacon heard by `node` at `node_ms` carrying `base_time_ms`.
    pub fn add_beacon(&mut self, node: u8, node_ms: u64, base_time_ms: u32) {
        let pairs = self.nodes.entry(node).or_default();
        let reference = pairs.last().map_or(u64::from(base_time_ms), |&(_, b)| b);
        pairs.push((node_ms, unwrap_near(reference, u64::from(base_time_ms), 32)));
    }

    /// Takes the beacon out of a decoded record, if it is one.
    pub fn observe(&mut self, record: &TimedRecord) {
        if let Record::Meta(m) = record.record
            && let Meta::BeaconSync { base_time_ms, .. } = m.meta
        {
            self.add_beacon(record.node, record.time_ms, base_time_ms);
        }
    }

    /// The fitted clocks. Nodes without any beacon are absent.
    pub fn finish(self) -> Alignment {
        let window = self.window_ms;
        let nodes = self
            .nodes
            .into_iter()
            .filter(|(_, p)| !p.is_empty())
            .map(|(node, pairs)| (node, NodeClock::new(pairs, window)))
            .collect();
        Alignment { nodes }
    }
}

/// Every node's clock against the base station.
#[derive(Debug, Clone, Default)]
pub struct Alignment {
    nodes: BTreeMap<u8, NodeClock>,
}

impl Alignment {
    /// Base-station time (ms) of `node_ms` on `node`; `None` if the node
    /// heard no beacon.
    pub fn to_base_ms(&self, node: u8, node_ms: u64) -> Option<f64> {
        Some(self.nodes.get(&node)?.to_base_ms(node_ms))
    }

    /// The clock of one node.
    pub fn node(&self, node: u8) -> Option<&NodeClock> {
        self.nodes.get(&node)
    }

    /// Nodes with a clock.
    pub fn nodes(&self) -> impl Iterator<Item = u8> + '_ {
        self.nodes.keys().copied()
    }
}

/// One node's clock: beacon pairs sorted by node time with prefix sums, so a
/// windowed fit costs two binary searches.
#[derive(Debug, Clone)]
pub struct NodeClock {
    origin: (u64, u64),
    node_ms: Vec<u64>,
    prefix: Vec<[f64; 4]>, // running Σx, Σy, Σxx, Σxy relative to origin
    window_ms: u64,
    global: ClockMap,
}

impl NodeClock {
    fn new(mut pairs: Vec<(u64, u64)>, window_ms: u64) -> Self {
        pairs.sort_unstable();
        let origin = pairs[0];
        let mut fit = ClockFit::new();
        let mut acc = [0.0f64; 4];
        let mut prefix = Vec::with_capacity(pairs.len() + 1);
        prefix.push(acc);
        for &(x, y) in &pairs {
            fit.add(x, y);
            let (dx, dy) = (x as f64 - origin.0 as f64, y as f64 - origin.1 as f64);
            acc[0] += dx;
            acc[1] += dy;
            acc[2] += dx * dx;
            acc[3] += dx * dy;
            prefix.push(acc);
        }
        let global = fit.map().unwrap_or(ClockMap {
            node_ref_ms: origin.0 as f64,
            base_at_ref_ms: origin.1 as f64,
            rate: 1.0,
        });
        Self {
            origin,
            node_ms: pairs.into_iter().map(|p| p.0).collect(),
            prefix,
            window_ms,
            global,
        }
    }

    /// Beacons heard.
    pub fn beacons(&self) -> usize {
        self.node_ms.len()
    }

    /// The whole-session linear fit.
    pub fn global(&self) -> ClockMap {
        self.global
    }

    /// Base-station time (ms) of a node time (ms).
    pub fn to_base_ms(&self, node_ms: u64) -> f64 {
        let lo = self
            .node_ms
            .partition_point(|&x| x + self.window_ms < node_ms);
        let hi = self
            .node_ms
            .partition_point(|&x| x <= node_ms + self.window_ms);
        let n = (hi - lo) as f64;
        if hi - lo >= 8 {
            let (a, b) = (self.prefix[lo], self.prefix[hi]);
            let mx = (b[0] - a[0]) / n;
            let my = (b[1] - a[1]) / n;
            let vxx = (b[2] - a[2]) / n - mx * mx;
            let vxy = (b[3] - a[3]) / n - mx * my;
            // a window must span a good part of itself to estimate a rate
            let span = (self.window_ms as f64 / 4.0).powi(2);
            let rate = if vxx > span {
                vxy / vxx
            } else {
                self.global.rate
            };
            let x = node_ms as f64 - self.origin.0 as f64;
            return self.origin.1 as f64 + my + rate * (x - mx);
        }
        self.global.to_base_ms(node_ms as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_changing_drift_within_a_millisecond() {
        // Node time -> base time: +30 ppm for half an hour, then -30 ppm.
        let kink = 1_800_000.0;
        let truth = |node: f64| {
            if node < kink {
                node * (1.0 + 30e-6)
            } else {
                kink * (1.0 + 30e-6) + (node - kink) * (1.0 - 30e-6)
            }
        };
        let inverse = |base: f64| {
            let b_kink = kink * (1.0 + 30e-6);
            if base < b_kink {
                base / (1.0 + 30e-6)
            } else {
                kink + (base - b_kink) / (1.0 - 30e-6)
            }
        };
        // beacons leave every 5 ms of base time; the node stamps reception
        // with its 1 ms counter, so the counter reading N means [N, N+1).
        let mut al = Aligner::default();
        for k in 1..(3_600_000 / 5) {
            let base = (k * 5) as f64;
            al.add_beacon(2, inverse(base).floor() as u64, base as u32);
        }
        let a = al.finish();
        let mut worst: f64 = 0.0;
        for node in (10_000..3_590_000).step_by(7_919) {
            let err = a.to_base_ms(2, node).unwrap() - truth(node as f64 + 0.5);
            worst = worst.max(err.abs());
        }
        assert!(worst < 0.5, "worst {worst} ms");
        // a single line over the session would be off by tens of ms at the kink
        let g = a.node(2).unwrap().global();
        assert!((g.to_base_ms(kink) - truth(kink)).abs() > 10.0);
        assert!(a.to_base_ms(3, 0).is_none());
    }

    #[test]
    fn base_clock_wrap_is_unwrapped() {
        let mut al = Aligner::default();
        let start = u32::MAX - 2_000;
        for k in 0..1000u64 {
            al.add_beacon(0, k * 5, start.wrapping_add((k * 5) as u32));
        }
        let a = al.finish();
        let t = a.to_base_ms(0, 4_000).unwrap();
        assert!((t - (f64::from(start) + 4_000.0)).abs() < 1e-6);
    }
}
