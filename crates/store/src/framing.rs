//! Framing by the base station's markers: which stretch of a node's log is
//! which gesture.
//!
//! The base station forwards every event to every node, which logs it in
//! its own clock, so a node's windows are found in node time from its own
//! markers, with no clock alignment needed. A new-gesture marker with
//! argument *n* opens gesture *n* `pre_roll_s` before the marker; the window
//! closes `max_len_s` after the marker, or `pre_roll_s` before the next
//! marker of any kind, whichever comes first. Samples outside every window
//! are not stored, as in the thesis (PLAYER_GESTURES holds gestures, not a
//! day's stream).

use serde::{Deserialize, Serialize};

/// The framing window around a marker.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FramingParams {
    /// Time kept before the marker, s.
    pub pre_roll_s: f64,
    /// Longest window after the marker, s.
    pub max_len_s: f64,
}

impl Default for FramingParams {
    fn default() -> Self {
        Self {
            pre_roll_s: 0.5,
            max_len_s: 5.0,
        }
    }
}

/// A marker as a node logged it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Marker {
    /// Node time of the marker, ms.
    pub node_time_ms: u64,
    /// `Some(n)` for a new-gesture marker of gesture `n`; `None` for any
    /// other event (new player, new activity), which only closes windows.
    pub gesture: Option<u32>,
}

/// One gesture's window on one node, node time, half open `[start, end)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// The gesture number.
    pub gesture: u32,
    /// The marker's node time, ms.
    pub marker_ms: u64,
    /// First node time inside, ms.
    pub start_ms: u64,
    /// First node time after, ms.
    pub end_ms: u64,
}

/// The windows of one node, sorted and disjoint. A gesture number marked
/// twice keeps its first marker (a repeated radio event).
pub fn windows(markers: &[Marker], params: &FramingParams) -> Vec<Window> {
    let mut markers = markers.to_vec();
    markers.sort_by_key(|m| m.node_time_ms);
    // a repeated radio event neither opens nor closes anything
    let mut seen = std::collections::BTreeSet::new();
    markers.retain(|m| m.gesture.is_none_or(|g| seen.insert(g)));
    // `as` saturates (and maps NaN to 0), so an absurd length is at worst
    // u64::MAX ms; the callers bound the parameters, this only must not wrap.
    let pre_ms = (params.pre_roll_s.max(0.0) * 1000.0).round() as u64;
    let max_ms = (params.max_len_s.max(0.0) * 1000.0).round() as u64;
    let mut out: Vec<Window> = Vec::new();
    for (i, m) in markers.iter().enumerate() {
        let Some(gesture) = m.gesture else { continue };
        // node times come from the card: a wrapped sum would close the window
        // before its marker and drop the gesture's samples silently
        let mut end = m.node_time_ms.saturating_add(max_ms);
        if let Some(next) = markers.get(i + 1) {
            end = end.min(next.node_time_ms.saturating_sub(pre_ms).max(m.node_time_ms));
        }
        let mut start = m.node_time_ms.saturating_sub(pre_ms);
        if let Some(prev) = out.last() {
            start = start.max(prev.end_ms);
        }
        if end > start {
            out.push(Window {
                gesture,
                marker_ms: m.node_time_ms,
                start_ms: start,
                end_ms: end,
            });
        }
    }
    out
}

/// The window holding `t_ms`, if any (binary search; windows as returned by
/// [`windows`]).
pub fn window_of(windows: &[Window], t_ms: u64) -> Option<usize> {
    let i = windows.partition_point(|w| w.end_ms <= t_ms);
    (i < windows.len() && windows[i].start_ms <= t_ms).then_some(i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn g(t: u64, n: u32) -> Marker {
        Marker {
            node_time_ms: t,
            gesture: Some(n),
        }
    }

    #[test]
    fn windows_follow_markers() {
        let p = FramingParams {
            pre_roll_s: 0.5,
            max_len_s: 3.0,
        };
        let w = windows(&[g(10_000, 1), g(12_000, 2), g(30_000, 3)], &p);
        assert_eq!(w.len(), 3);
        assert_eq!((w[0].start_ms, w[0].end_ms), (9_500, 11_500));
        assert_eq!((w[1].start_ms, w[1].end_ms), (11_500, 15_000));
        assert_eq!((w[2].start_ms, w[2].end_ms), (29_500, 33_000));
        assert_eq!(window_of(&w, 9_499), None);
        assert_eq!(window_of(&w, 9_500), Some(0));
        assert_eq!(window_of(&w, 11_500), Some(1));
        assert_eq!(window_of(&w, 15_000), None);
    }

    #[test]
    fn other_events_close_windows_and_repeats_are_dropped() {
        let p = FramingParams::default();
        let other = Marker {
            node_time_ms: 11_000,
            gesture: None,
        };
        let w = windows(&[g(10_000, 4), other, g(10_001, 4)], &p);
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].end_ms, 10_500);
    }

    #[test]
    fn an_absurd_length_or_time_does_not_wrap() {
        let p = FramingParams {
            pre_roll_s: 0.5,
            max_len_s: 1e300,
        };
        // the window runs to the next marker's pre-roll, not to a wrapped end
        let w = windows(&[g(10_000, 1), g(90_000, 2)], &p);
        assert_eq!((w[0].start_ms, w[0].end_ms), (9_500, 89_500));
        assert_eq!((w[1].start_ms, w[1].end_ms), (89_500, u64::MAX));
        let w = windows(&[g(u64::MAX - 10, 1)], &FramingParams::default());
        assert_eq!(w[0].end_ms, u64::MAX);
    }

    proptest! {
        #[test]
        fn windows_are_sorted_disjoint_and_contain_their_marker_end(
            times in proptest::collection::vec(0u64..100_000, 0..40),
            pre in 0.0f64..2.0,
            len in 0.1f64..5.0,
        ) {
            let markers: Vec<Marker> = times.iter().enumerate().map(|(i, &t)| g(t, i as u32)).collect();
            let w = windows(&markers, &FramingParams { pre_roll_s: pre, max_len_s: len });
            for pair in w.windows(2) {
                prop_assert!(pair[0].end_ms <= pair[1].start_ms);
            }
            for x in &w {
                prop_assert!(x.start_ms < x.end_ms);
                prop_assert!(x.start_ms <= x.marker_ms);
                prop_assert_eq!(window_of(&w, x.start_ms).map(|i| w[i].gesture), Some(x.gesture));
            }
        }
    }
}
