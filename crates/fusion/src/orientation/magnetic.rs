//! The magnetic reference (field norm and dip) and the disturbance gate.
//!
//! Near steel and electronics the field's norm and its dip angle change while its
//! heading information becomes wrong; both are checked against a reference learnt from
//! undisturbed samples. A disturbance that lasts longer than the timeout is taken to
//! be the new environment and becomes the reference.

use inkine_frames::world;
use nalgebra::Vector3;

/// The learnt reference field.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MagneticReference {
    norm: f64,
    dip_rad: f64,
    known: bool,
    rejected_for_s: f64,
}

/// Verdict on one magnetometer sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MagVerdict {
    /// Consistent with the reference (or the first sample, which sets it).
    Accept,
    /// Norm or dip disagrees with the reference.
    Disturbed,
}

/// Weight of a new accepted sample in the reference's running average.
const REFERENCE_RATE: f64 = 0.01;

impl MagneticReference {
    /// The reference norm (unit of the input) and dip (rad, positive below the
    /// horizontal), if known.
    pub fn reference(&self) -> Option<(f64, f64)> {
        self.known.then_some((self.norm, self.dip_rad))
    }

    /// Checks the world-frame field `m_world` (from the current attitude) and updates
    /// the reference. `dt_s` is the time since the previous magnetometer sample.
    pub fn check(
        &mut self,
        m_world: &Vector3<f64>,
        dt_s: f64,
        norm_gate: f64,
        dip_gate_rad: f64,
        timeout_s: f64,
    ) -> MagVerdict {
        let norm = m_world.norm();
        let dip = (-m_world.dot(&world::up()) / norm).clamp(-1.0, 1.0).asin();
        if !self.known {
            *self = Self {
                norm,
                dip_rad: dip,
                known: true,
                rejected_for_s: 0.0,
            };
            return MagVerdict::Accept;
        }
        let ok = (norm - self.norm).abs() <= norm_gate * self.norm
            && (dip - self.dip_rad).abs() <= dip_gate_rad;
        if ok {
            self.norm += REFERENCE_RATE * (norm - self.norm);
            self.dip_rad += REFERENCE_RATE * (dip - self.dip_rad);
            self.rejected_for_s = 0.0;
            MagVerdict::Accept
        } else {
            self.rejected_for_s += dt_s;
            if self.rejected_for_s > timeout_s {
                self.known = false;
            }
            MagVerdict::Disturbed
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gate_and_timeout() {
        let mut r = MagneticReference::default();
        let earth = Vector3::new(0.0, -40.0, 25.0);
        assert_eq!(r.check(&earth, 0.15, 0.1, 0.17, 1.0), MagVerdict::Accept);
        assert_eq!(
            r.check(&(earth * 1.05), 0.15, 0.1, 0.17, 1.0),
            MagVerdict::Accept
        );
        assert_eq!(
            r.check(&(earth * 1.5), 0.15, 0.1, 0.17, 1.0),
            MagVerdict::Disturbed
        );
        let tilted = Vector3::new(0.0, -10.0, 46.0);
        assert_eq!(
            r.check(&tilted, 0.15, 0.1, 0.17, 1.0),
            MagVerdict::Disturbed
        );
        // Persisting for longer than the timeout: the new field becomes the reference.
        for _ in 0..10 {
            r.check(&tilted, 0.15, 0.1, 0.17, 1.0);
        }
        assert_eq!(r.check(&tilted, 0.15, 0.1, 0.17, 1.0), MagVerdict::Accept);
    }
}
