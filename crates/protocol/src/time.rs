//! Node time: unwrapping the 16-bit millisecond counter (it wraps every
//! 65.536 s) and mapping a node's clock onto the base station's.

/// The value congruent to `low` modulo 2^`bits` that lies nearest to
/// `reference`: the unwrapping rule for every counter in the protocol.
/// Ties and values that would be negative resolve upward.
#[inline]
pub const fn unwrap_near(reference: u64, low: u64, bits: u32) -> u64 {
    let modulus = 1u64 << bits;
    let forward = low.wrapping_sub(reference) & (modulus - 1);
    let backward = modulus - forward;
    if forward > modulus / 2 && reference >= backward {
        reference - backward
    } else {
        reference + forward
    }
}

/// Unwraps a stream of 16-bit millisecond timestamps into a monotonic-ish
/// u64: each value is placed nearest to the one before, so steps of up to
/// ±32.767 s in either direction are exact.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unwrapper16 {
    last: Option<u64>,
}

impl Unwrapper16 {
    /// A fresh unwrapper: the first value is taken as is.
    pub const fn new() -> Self {
        Self { last: None }
    }

    /// Continues from a known full time (e.g. a block's 32-bit anchor).
    pub const fn starting_at(time_ms: u64) -> Self {
        Self {
            last: Some(time_ms),
        }
    }

    /// The unwrapped time of the next timestamp.
    pub fn push(&mut self, timestamp_ms: u16) -> u64 {
        let t = match self.last {
            None => u64::from(timestamp_ms),
            Some(last) => unwrap_near(last, u64::from(timestamp_ms), 16),
        };
        self.last = Some(t);
        t
    }
}

/// A linear map from node time to base-station time, `base = offset + rate·(node − node_ref)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClockMap {
    /// Node time the map is centred on, ms.
    pub node_ref_ms: f64,
    /// Base time at `node_ref_ms`, ms.
    pub base_at_ref_ms: f64,
    /// Base milliseconds per node millisecond (1 + drift).
    pub rate: f64,
}

impl ClockMap {
    /// Base-station time for a node time.
    pub fn to_base_ms(&self, node_ms: f64) -> f64 {
        self.base_at_ref_ms + self.rate * (node_ms - self.node_ref_ms)
    }

    /// Node time for a base-station time.
    pub fn to_node_ms(&self, base_ms: f64) -> f64 {
        self.node_ref_ms + (base_ms - self.base_at_ref_ms) / self.rate
    }
}

/// Least-squares fit of node time against base time from beacon pairs, in
/// constant memory. Sums are kept relative to the first pair so that two
/// hours of milliseconds lose no precision.
#[derive(Debug, Clone, Copy, Default)]
pub struct ClockFit {
    origin: Option<(u64, u64)>,
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
}

impl ClockFit {
    /// An empty fit.
    pub const fn new() -> Self {
        Self {
            origin: None,
            n: 0.0,
            sx: 0.0,
            sy: 0.0,
            sxx: 0.0,
            sxy: 0.0,
        }
    }

    /// Adds one beacon: node time of reception and the base time it carried.
    pub fn add(&mut self, node_ms: u64, base_ms: u64) {
        let (x0, y0) = *self.origin.get_or_insert((node_ms, base_ms));
        let x = node_ms as f64 - x0 as f64;
        let y = base_ms as f64 - y0 as f64;
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
    }

    /// Beacons added.
    pub fn len(&self) -> usize {
        self.n as usize
    }

    /// Whether no beacon was added.
    pub fn is_empty(&self) -> bool {
        self.origin.is_none()
    }

    /// The fitted map: `None` without beacons; with one beacon (or all at one
    /// instant) a pure offset with rate 1.
    pub fn map(&self) -> Option<ClockMap> {
        let (x0, y0) = self.origin?;
        let mx = self.sx / self.n;
        let my = self.sy / self.n;
        let vxx = self.sxx / self.n - mx * mx;
        let vxy = self.sxy / self.n - mx * my;
        let rate = if vxx > 1.0 { vxy / vxx } else { 1.0 };
        Some(ClockMap {
            node_ref_ms: x0 as f64 + mx,
            base_at_ref_ms: y0 as f64 + my,
            rate,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwraps_across_the_wrap() {
        let mut u = Unwrapper16::new();
        assert_eq!(u.push(65_530), 65_530);
        assert_eq!(u.push(3), 65_539);
        assert_eq!(u.push(65_535), 65_535); // a small step back stays before the wrap
        assert_eq!(u.push(10), 65_546);
    }

    #[test]
    fn unwrap_near_never_goes_negative() {
        assert_eq!(unwrap_near(5, 65_535, 16), 65_535);
        assert_eq!(unwrap_near(0, 0, 16), 0);
        assert_eq!(unwrap_near(100_000, 100_000 & 0xFFFF, 16), 100_000);
        assert_eq!(
            unwrap_near(u64::from(u32::MAX) + 10, 5, 32),
            u64::from(u32::MAX) + 6
        );
    }

    #[test]
    fn fit_recovers_offset_and_drift() {
        let mut fit = ClockFit::new();
        // node clock 40 ppm fast, 12 345 ms behind the base station
        for k in 0..7200u64 {
            let node = 1_000 + k * 1000;
            let base = ((node as f64) / 1.000_04 + 12_345.0).round() as u64;
            fit.add(node, base);
        }
        let m = fit.map().unwrap();
        for node in [1_000.0, 3_600_000.0, 7_200_000.0] {
            let truth = node / 1.000_04 + 12_345.0;
            assert!((m.to_base_ms(node) - truth).abs() < 0.05, "{node}");
            assert!((m.to_node_ms(truth) - node).abs() < 0.05);
        }
    }
}
