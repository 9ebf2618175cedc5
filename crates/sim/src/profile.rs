//! Smooth scalar trajectories with exact derivatives.
//!
//! A [`Track`] is a constant plus a sum of [`Transition`]s, each a ninth-order
//! smoothstep whose first four derivatives vanish at both ends. The sum is
//! therefore C⁴ everywhere: velocity, acceleration and jerk are exact
//! closed forms, never finite differences.

use serde::{Deserialize, Serialize};

/// Value and first three time derivatives of a scalar at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Deriv {
    /// Value.
    pub x: f64,
    /// First derivative (per second).
    pub v: f64,
    /// Second derivative (per second²).
    pub a: f64,
    /// Third derivative (per second³).
    pub j: f64,
}

impl core::ops::Add for Deriv {
    type Output = Deriv;
    fn add(self, o: Deriv) -> Deriv {
        Deriv {
            x: self.x + o.x,
            v: self.v + o.v,
            a: self.a + o.a,
            j: self.j + o.j,
        }
    }
}

impl Deriv {
    /// Multiplies value and derivatives by `k`.
    pub fn scale(self, k: f64) -> Deriv {
        Deriv {
            x: self.x * k,
            v: self.v * k,
            a: self.a * k,
            j: self.j * k,
        }
    }
}

/// The ninth-order smoothstep s(u) on [0, 1] and its derivatives in u.
/// s' = 630 u⁴ (1 − u)⁴.
pub fn smoothstep9(u: f64) -> Deriv {
    if u <= 0.0 {
        return Deriv::default();
    }
    if u >= 1.0 {
        return Deriv {
            x: 1.0,
            ..Deriv::default()
        };
    }
    let w = 1.0 - u;
    let u2 = u * u;
    let x = u2 * u2 * u * (126.0 + u * (-420.0 + u * (540.0 + u * (-315.0 + 70.0 * u))));
    let v = 630.0 * u2 * u2 * w * w * w * w;
    let a = 2520.0 * u2 * u * w * w * w * (1.0 - 2.0 * u);
    let j = 2520.0 * u2 * w * w * (3.0 * (1.0 - 2.0 * u) * (1.0 - 2.0 * u) - 2.0 * u * w);
    Deriv { x, v, a, j }
}

/// The peak of s'(u), at u = ½: 630 / 256.
pub const SMOOTHSTEP9_PEAK_RATE: f64 = 630.0 / 256.0;

/// A smooth change of `delta` starting at `start_s` and lasting `duration_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// When the change begins, s.
    pub start_s: f64,
    /// How long it lasts, s (> 0).
    pub duration_s: f64,
    /// Total change.
    pub delta: f64,
}

impl Transition {
    /// A transition centred at `mid_s`.
    pub fn centred(mid_s: f64, duration_s: f64, delta: f64) -> Self {
        Self {
            start_s: mid_s - 0.5 * duration_s,
            duration_s,
            delta,
        }
    }

    /// Its peak rate (at mid-time), per second.
    pub fn peak_rate(&self) -> f64 {
        self.delta * SMOOTHSTEP9_PEAK_RATE / self.duration_s
    }

    /// When it ends, s.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }

    /// Value and derivatives at `t_s`.
    pub fn eval(&self, t_s: f64) -> Deriv {
        let d = self.duration_s.max(1e-9);
        let s = smoothstep9((t_s - self.start_s) / d);
        Deriv {
            x: self.delta * s.x,
            v: self.delta * s.v / d,
            a: self.delta * s.a / (d * d),
            j: self.delta * s.j / (d * d * d),
        }
    }
}

/// A constant plus a sum of transitions.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Track {
    /// Value before every transition.
    pub initial: f64,
    /// The transitions, in any order.
    pub transitions: Vec<Transition>,
}

impl Track {
    /// A constant track.
    pub fn constant(x: f64) -> Self {
        Self {
            initial: x,
            transitions: Vec::new(),
        }
    }

    /// Adds a transition (builder style).
    pub fn then(mut self, t: Transition) -> Self {
        self.transitions.push(t);
        self
    }

    /// Value and derivatives at `t_s`.
    pub fn eval(&self, t_s: f64) -> Deriv {
        self.transitions.iter().fold(
            Deriv {
                x: self.initial,
                ..Deriv::default()
            },
            |acc, tr| acc + tr.eval(t_s),
        )
    }

    /// The value after every transition.
    pub fn final_value(&self) -> f64 {
        self.initial + self.transitions.iter().map(|t| t.delta).sum::<f64>()
    }

    /// Multiplies all values by `k` (used to mirror a gesture).
    pub fn scaled(&self, k: f64) -> Track {
        Track {
            initial: self.initial * k,
            transitions: self
                .transitions
                .iter()
                .map(|t| Transition {
                    delta: t.delta * k,
                    ..*t
                })
                .collect(),
        }
    }

    /// Shifts all transitions in time by `dt_s`.
    pub fn shifted(&self, dt_s: f64) -> Track {
        Track {
            initial: self.initial,
            transitions: self
                .transitions
                .iter()
                .map(|t| Transition {
                    start_s: t.start_s + dt_s,
                    ..*t
                })
                .collect(),
        }
    }

    /// The time span where the track moves, if it ever does.
    pub fn active_span(&self) -> Option<(f64, f64)> {
        let start = self
            .transitions
            .iter()
            .map(|t| t.start_s)
            .reduce(f64::min)?;
        let end = self
            .transitions
            .iter()
            .map(|t| t.end_s())
            .reduce(f64::max)?;
        Some((start, end))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn track() -> Track {
        Track::constant(0.3)
            .then(Transition::centred(0.1, 0.2, 2.0))
            .then(Transition::centred(0.15, 0.05, -1.0))
    }

    proptest! {
        #[test]
        fn derivatives_match_finite_differences(t in -0.1f64..0.4) {
            let tr = track();
            let h = 1e-5;
            let (p, m, c) = (tr.eval(t + h), tr.eval(t - h), tr.eval(t));
            let scale_v = 2.0 * SMOOTHSTEP9_PEAK_RATE / 0.05;
            prop_assert!(((p.x - m.x) / (2.0 * h) - c.v).abs() < 1e-6 * scale_v);
            prop_assert!(((p.v - m.v) / (2.0 * h) - c.a).abs() < 1e-5 * scale_v / 0.05);
            prop_assert!(((p.a - m.a) / (2.0 * h) - c.j).abs() < 1e-4 * scale_v / 0.0025);
        }
    }

    #[test]
    fn ends_are_flat_to_fourth_order() {
        for u in [0.0, 1.0] {
            let s = smoothstep9(u);
            assert_eq!((s.v, s.a, s.j), (0.0, 0.0, 0.0));
        }
        let s = smoothstep9(1e-3);
        assert!(
            (s.j / 7560e-6 - 1.0).abs() < 0.01,
            "jerk grows like 7560 u²"
        );
        let mid = smoothstep9(0.5);
        assert!((mid.x - 0.5).abs() < 1e-12 && (mid.v - SMOOTHSTEP9_PEAK_RATE).abs() < 1e-12);
        let tr = track();
        assert!((tr.eval(1.0).x - tr.final_value()).abs() < 1e-12);
        assert!((tr.eval(1.0).x - 1.3).abs() < 1e-12);
    }
}
