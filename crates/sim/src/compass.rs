//! The HMC6343 tilt-compensated compass on a node: what it answers to a
//! heading request (0x50) and to a raw magnetometer request (0x45), with
//! the thesis' request / ack / data timing.
//!
//! Chip axes (shared convention): forward = node +z, right = node −x,
//! down = node −y. Magnetic north is world +z turned by the session's
//! heading offset about +y; the field dips below the horizontal by the
//! inclination. The chip updates internally every `update_period_us` and a
//! request returns the latest update; its tilt comes from its own
//! accelerometer, so dynamic acceleration corrupts pitch, roll and, through
//! the tilt compensation, heading.

use crate::math::{Axis, Vec3, rot_axis};
use crate::sensor::NodeSensor;
use serde::{Deserialize, Serialize};

/// Raw magnetometer scale: counts per µT (1 count = 1 mG).
pub const MAG_COUNTS_PER_UT: f64 = 10.0;
/// Request to acknowledge, µs (thesis Fig. 2.5: RxReq 2 ms after Req).
pub const ACK_DELAY_US: u64 = 2_000;
/// Request to data reception, µs (RxData 5 ms after Req).
pub const DATA_DELAY_US: u64 = 5_000;

/// The Earth's field and the chip's internal timing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hmc6343 {
    /// Total field, µT.
    pub field_ut: f64,
    /// Inclination below the horizontal, rad.
    pub inclination_rad: f64,
    /// Magnetic north's azimuth from world +z toward −x... expressed as a
    /// rotation about world +y, rad (0: north is +z).
    pub heading_offset_rad: f64,
    /// Internal update period, µs (10 Hz).
    pub update_period_us: u64,
    /// Phase of the internal updates in node time, µs.
    pub update_phase_us: u64,
    /// Heading noise, rad (0 when compass noise is off).
    pub heading_noise_rad: f64,
}

impl Default for Hmc6343 {
    fn default() -> Self {
        Self {
            field_ut: 50.0,
            inclination_rad: 60f64.to_radians(),
            heading_offset_rad: 0.0,
            update_period_us: 100_000,
            update_phase_us: 0,
            heading_noise_rad: 0.0,
        }
    }
}

/// One answer of the chip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CompassReading {
    /// Heading, 0.1° (0..3600).
    pub heading_decideg: u16,
    /// Pitch, 0.1°.
    pub pitch_decideg: i16,
    /// Roll, 0.1°.
    pub roll_decideg: i16,
    /// Raw field in chip axes (forward, right, down), counts.
    pub mag_raw: [i16; 3],
    /// Node time of the internal update the answer comes from, µs.
    pub measured_at_us: u64,
}

/// Timing of one request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CompassTransaction {
    /// Request sent, node µs.
    pub request_us: u64,
    /// Request acknowledged, node µs.
    pub ack_us: u64,
    /// Data received, node µs (the compass record's timestamp).
    pub data_us: u64,
}

impl CompassTransaction {
    /// The transaction of a request at `request_us`.
    pub fn at(request_us: u64) -> Self {
        Self {
            request_us,
            ack_us: request_us + ACK_DELAY_US,
            data_us: request_us + DATA_DELAY_US,
        }
    }
}

/// A node vector in chip axes (forward, right, down).
pub fn node_to_chip(v: &Vec3) -> Vec3 {
    Vec3::new(v.z, -v.x, -v.y)
}

impl Hmc6343 {
    /// The Earth's field in world, µT.
    pub fn field_world_ut(&self) -> Vec3 {
        let north = rot_axis(Axis::Y, self.heading_offset_rad) * Vec3::z();
        let (s, c) = self.inclination_rad.sin_cos();
        self.field_ut * (north * c - Vec3::y() * s)
    }

    /// Heading, pitch, roll (rad) from a specific force and a field, both
    /// in chip axes, as the chip computes them.
    pub fn solve(f_chip: &Vec3, b_chip: &Vec3) -> (f64, f64, f64) {
        let pitch = f_chip
            .x
            .atan2((f_chip.y * f_chip.y + f_chip.z * f_chip.z).sqrt());
        let roll = (-f_chip.y).atan2(-f_chip.z);
        // Level the field: B_level = Ry(θ) Rx(φ) B_chip (FRD, aerospace).
        let b1 = rot_axis(Axis::X, roll) * b_chip;
        let b2 = rot_axis(Axis::Y, pitch) * b1;
        let heading = (-b2.y).atan2(b2.x).rem_euclid(std::f64::consts::TAU);
        (heading, pitch, roll)
    }

    /// The exact heading, pitch and roll of a node orientation (the truth
    /// the chip approximates), rad.
    pub fn true_angles(&self, rot_node_to_world: &crate::math::Rot3) -> (f64, f64, f64) {
        let f_world = Vec3::new(0.0, crate::math::G0, 0.0);
        let rt = rot_node_to_world.inverse();
        Self::solve(
            &node_to_chip(&(rt * f_world)),
            &node_to_chip(&(rt * self.field_world_ut())),
        )
    }

    /// The answer to a request at node time `node_us`.
    pub fn reading(&self, node: &NodeSensor, node_us: u64) -> CompassReading {
        let p = self.update_period_us.max(1);
        let measured = if node_us >= self.update_phase_us {
            self.update_phase_us + (node_us - self.update_phase_us) / p * p
        } else {
            node_us
        };
        let kin = node.kinematics(measured);
        let f = node_to_chip(&kin.specific_force_node_m_s2);
        let b = node_to_chip(&(kin.rot.inverse() * self.field_world_ut()));
        let (mut h, pitch, roll) = Self::solve(&f, &b);
        if self.heading_noise_rad > 0.0 {
            use rand::SeedableRng;
            use rand_distr::Distribution;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
                node.seed ^ 0xC0_4A55 ^ u64::from(node.node.id()),
            );
            rng.set_word_pos(u128::from(measured / 1000) * 4);
            let n: f64 = rand_distr::StandardNormal.sample(&mut rng);
            h = (h + self.heading_noise_rad * n).rem_euclid(std::f64::consts::TAU);
        }
        let deci = |a: f64| (a.to_degrees() * 10.0).round();
        let mag = |x: f64| (x * MAG_COUNTS_PER_UT).round().clamp(-32768.0, 32767.0) as i16;
        CompassReading {
            heading_decideg: (deci(h) as u16) % 3600,
            pitch_decideg: deci(pitch).clamp(-900.0, 900.0) as i16,
            roll_decideg: deci(roll).clamp(-1800.0, 1800.0) as i16,
            mag_raw: [mag(b.x), mag(b.y), mag(b.z)],
            measured_at_us: measured,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rot3;

    #[test]
    fn level_node_facing_north_reads_zero_and_turning_left_reads_west() {
        let c = Hmc6343::default();
        let (h, p, r) = c.true_angles(&Rot3::identity());
        assert!(
            h.abs() < 1e-9 && p.abs() < 1e-9 && r.abs() < 1e-9,
            "{h} {p} {r}"
        );
        // Turn the node +90° about up: forward (+z) now points to +x, which
        // is west (east is −x): heading 270°.
        let (h, _, _) = c.true_angles(&rot_axis(Axis::Y, std::f64::consts::FRAC_PI_2));
        assert!((h.to_degrees() - 270.0).abs() < 1e-9, "{}", h.to_degrees());
        // Nose up 30°: rotate about the node's −x... forward z tilts toward +y
        // under a rotation about −x.
        let (_, p, _) = c.true_angles(&rot_axis(Axis::X, -30f64.to_radians()));
        assert!((p.to_degrees() - 30.0).abs() < 1e-9);
        // Right side (node −x) down 20°: rotation about forward (+z) by −20°?
        // Rz(θ) takes −x toward −y when θ > 0.
        let (_, _, r) = c.true_angles(&rot_axis(Axis::Z, 20f64.to_radians()));
        assert!((r.to_degrees() - 20.0).abs() < 1e-9, "{}", r.to_degrees());
    }

    #[test]
    fn transaction_follows_fig_2_5() {
        let t = CompassTransaction::at(150_000);
        assert_eq!((t.ack_us, t.data_us), (152_000, 155_000));
    }
}
