//! The thesis sensor model of one node: placement on a segment, the node's
//! drifting clock, and what its 10-bit ADC reads on each channel at a given
//! node time (high/low accelerometer and gyroscope), with per-node,
//! per-axis slope and offset spread (thesis Table 2.2), white noise, turn-on
//! bias, thermal drift (0.4 mg/K), saturation and 33 Hz LED spikes — each
//! switchable off — plus what its HMC6343 answers (see [`crate::compass`]).
//!
//! Counts for a channel = offset + slope × value, value in SI along the
//! channel's axis in the NODE frame (specific force m/s², rate rad/s),
//! rounded and clamped to 0..=1023 (the project's shared convention).
//!
//! Noise is a pure function of (seed, node, channel, node time): sampling a
//! channel twice at the same instant gives the same count, whatever order
//! the caller (this crate's logger or the firmware host port) uses.

use crate::body::Segment;
use crate::chain::LinkKin;
use crate::math::{Axis, G0, Rot3, Vec3, rot_axis};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The five nodes of the thesis, with their protocol node ids 1..=5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum NodeId {
    /// On the back of the hand.
    Hand,
    /// On the distal forearm.
    Forearm,
    /// On the lateral upper arm.
    UpperArm,
    /// On the sternum.
    Sternum,
    /// At the waist.
    Waist,
}

impl NodeId {
    /// All nodes, in id order.
    pub const ALL: [NodeId; 5] = [
        NodeId::Hand,
        NodeId::Forearm,
        NodeId::UpperArm,
        NodeId::Sternum,
        NodeId::Waist,
    ];

    /// The protocol node id (1..=5).
    pub fn id(self) -> u8 {
        self as u8 + 1
    }

    /// The segment the node is strapped to.
    pub fn segment(self) -> Segment {
        match self {
            NodeId::Hand => Segment::Hand,
            NodeId::Forearm => Segment::Forearm,
            NodeId::UpperArm => Segment::UpperArm,
            NodeId::Sternum => Segment::Thorax,
            NodeId::Waist => Segment::Pelvis,
        }
    }
}

/// Where a node sits on its segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// The segment.
    pub segment: Segment,
    /// Node centre (the sensors' point) in the segment frame, m.
    pub position_m: Vec3,
    /// Node-to-segment rotation (the orientation offset).
    pub node_to_segment: Rot3,
}

/// The four analog sensors of a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Sensor {
    /// ADXL193, ±120 g used.
    HighAcc,
    /// LIS344ALH, ±6 g.
    LowAcc,
    /// Modified ADXRS300, ±10000 °/s.
    HighGyro,
    /// ADXRS300 / IDG-300, ±300 °/s.
    LowGyro,
}

impl Sensor {
    /// All sensors.
    pub const ALL: [Sensor; 4] = [
        Sensor::HighAcc,
        Sensor::LowAcc,
        Sensor::HighGyro,
        Sensor::LowGyro,
    ];

    /// Full-scale range in SI (m/s² or rad/s).
    pub fn range_si(self) -> f64 {
        match self {
            Sensor::HighAcc => 120.0 * G0,
            Sensor::LowAcc => 6.0 * G0,
            Sensor::HighGyro => 10_000f64.to_radians(),
            Sensor::LowGyro => 300f64.to_radians(),
        }
    }

    /// Nominal slope, counts per SI unit. The low-range accelerometer has
    /// the thesis' 64 counts/g (Table 2.2); the others put their full range
    /// at ±460 counts, leaving headroom for the slope and offset spread
    /// before the ADC rails.
    pub fn nominal_slope(self) -> f64 {
        match self {
            Sensor::LowAcc => 64.0 / G0,
            s => 460.0 / s.range_si(),
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// One ADC channel: a sensor and an axis (0 = x / pitch, 1 = y / roll,
/// 2 = z / yaw).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct AdcChannel {
    /// Which sensor.
    pub sensor: Sensor,
    /// Which axis, 0..3.
    pub axis: usize,
}

/// The linear transfer of one channel: counts = offset + slope × value_si.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChannelCal {
    /// Slope, counts per SI unit (may be negative: axis mounted reversed).
    pub slope_counts_per_si: f64,
    /// Offset, counts (near 512).
    pub offset_counts: f64,
}

/// True calibration of a node, as its calibration sessions would measure
/// it: `[sensor][axis]` in [`Sensor::ALL`] order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NodeCalibration {
    /// Per sensor, per axis.
    pub channels: [[ChannelCal; 3]; 4],
}

impl NodeCalibration {
    /// The transfer of one channel.
    pub fn channel(&self, sensor: Sensor, axis: usize) -> ChannelCal {
        self.channels[sensor.index()][axis.min(2)]
    }
}

/// Which error sources are on. [`SensorErrors::none`] gives exact,
/// noise-free counts (rounded, since the records hold integers).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorErrors {
    /// Per-node, per-axis slope and offset spread (else nominal slopes and
    /// offset 512, with the low-range accelerometer y reversed as in the
    /// thesis either way).
    pub spread: bool,
    /// White noise.
    pub noise: bool,
    /// Turn-on bias relative to the calibrated offset.
    pub bias: bool,
    /// Bias drift with the node's temperature (warming on the body).
    pub thermal: bool,
    /// Sensor saturation at its range (the ADC always clamps at its rails).
    pub saturation: bool,
    /// Spikes from the 33 Hz LED pulse.
    pub led_spikes: bool,
    /// Misplaced nodes (orientation offsets as in the thesis, up to 60°
    /// on the upper arm), else nominal placement.
    pub misplacement: bool,
    /// Node clock offset and drift (tens of ppm), else a perfect clock
    /// started at session time 0.
    pub clock_drift: bool,
    /// Compass noise and acceleration-corrupted tilt (the tilt is always
    /// from the chip's accelerometer; this adds heading noise).
    pub compass_noise: bool,
}

impl SensorErrors {
    /// Every error on (the default).
    pub fn all() -> Self {
        Self {
            spread: true,
            noise: true,
            bias: true,
            thermal: true,
            saturation: true,
            led_spikes: true,
            misplacement: true,
            clock_drift: true,
            compass_noise: true,
        }
    }

    /// Every error off, except the physical ADC rails.
    pub fn none() -> Self {
        Self {
            spread: false,
            noise: false,
            bias: false,
            thermal: false,
            saturation: false,
            led_spikes: false,
            misplacement: false,
            clock_drift: false,
            compass_noise: false,
        }
    }
}

impl Default for SensorErrors {
    fn default() -> Self {
        Self::all()
    }
}

/// A node's clock against the base station's (true session time).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NodeClock {
    /// Session time at which the node's counter read 0 (power-on), s.
    pub power_on_s: f64,
    /// Rate error: node seconds per true second − 1 (e.g. 30e-6).
    pub drift: f64,
}

impl NodeClock {
    /// Session time of a node time.
    pub fn session_s(&self, node_us: u64) -> f64 {
        self.power_on_s + node_us as f64 * 1e-6 / (1.0 + self.drift)
    }

    /// Node time (µs, real-valued) of a session time.
    pub fn node_us(&self, session_s: f64) -> f64 {
        (session_s - self.power_on_s) * (1.0 + self.drift) * 1e6
    }
}

/// Exact kinematics of a node's sensor point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeKinematics {
    /// Node-to-world rotation.
    pub rot: Rot3,
    /// Position, world, m.
    pub pos_m: Vec3,
    /// Specific force (a − g) in the node frame, m/s².
    pub specific_force_node_m_s2: Vec3,
    /// Angular rate in the node frame, rad/s.
    pub omega_node_rad_s: Vec3,
}

impl NodeKinematics {
    /// From the kinematics of the link the node sits on.
    pub fn from_link(link: &LinkKin, placement: &Placement, gravity: &Vec3) -> Self {
        let rot = link.rot * placement.node_to_segment;
        let (p, _, a) = link.point(&placement.position_m);
        let rt = rot.inverse();
        NodeKinematics {
            rot,
            pos_m: p,
            specific_force_node_m_s2: rt * (a - gravity),
            omega_node_rad_s: rt * link.omega_world_rad_s,
        }
    }
}

/// Anything that moves nodes: a session of gestures, a calibration rig.
pub trait MotionSource: Send + Sync {
    /// Kinematics of a node with `placement` at session time `t_s`.
    fn node_kinematics(&self, placement: &Placement, t_s: f64) -> NodeKinematics;
}

/// Temperature of a node: ambient at power-on, warming toward skin
/// temperature with a time constant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Thermal {
    /// Temperature at calibration and power-on, °C.
    pub ambient_c: f64,
    /// Temperature reached on the body, °C.
    pub body_c: f64,
    /// Warming time constant, s.
    pub tau_s: f64,
    /// Accelerometer bias drift, m/s² per K (0.4 mg/K, thesis §2.2.5).
    pub acc_drift_si_per_k: f64,
    /// Gyroscope bias drift, rad/s per K.
    pub gyro_drift_si_per_k: f64,
}

impl Default for Thermal {
    fn default() -> Self {
        Self {
            ambient_c: 22.0,
            body_c: 31.0,
            tau_s: 300.0,
            acc_drift_si_per_k: 0.4e-3 * G0,
            gyro_drift_si_per_k: 0.05f64.to_radians(),
        }
    }
}

/// The true, complete sensor model of one node.
#[derive(Clone)]
pub struct NodeSensor {
    /// Which node.
    pub node: NodeId,
    /// Placement on its segment.
    pub placement: Placement,
    /// True calibration (as the calibration sessions measure it).
    pub calibration: NodeCalibration,
    /// Turn-on bias in this session, SI, `[sensor][axis]`.
    pub bias_si: [[f64; 3]; 4],
    /// White-noise standard deviation, SI, per sensor.
    pub noise_si: [f64; 4],
    /// LED spike amplitude, counts, `[sensor][axis]`.
    pub led_spike_counts: [[f64; 3]; 4],
    /// LED pulse phase, s (pulses every 1/33 s, 1 ms long).
    pub led_phase_s: f64,
    /// The node's clock.
    pub clock: NodeClock,
    /// Temperature model.
    pub thermal: Thermal,
    /// Active error sources.
    pub errors: SensorErrors,
    /// The compass chip.
    pub compass: crate::compass::Hmc6343,
    /// Gravity, world.
    pub gravity_m_s2: Vec3,
    /// Noise seed.
    pub seed: u64,
    /// What moves the node.
    pub motion: Arc<dyn MotionSource>,
}

impl std::fmt::Debug for NodeSensor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeSensor")
            .field("node", &self.node)
            .field("placement", &self.placement)
            .field("calibration", &self.calibration)
            .field("clock", &self.clock)
            .finish_non_exhaustive()
    }
}

/// The nominal placement of a node on a right-handed athlete's segment
/// (node axes parallel to the segment's), before any misplacement. The
/// hand node sits on the back of the hand over the proximal metacarpals
/// (a third of the way from the wrist), where a fastball keeps it near
/// 100 g, inside the ±120 g accelerometer.
pub fn nominal_placement(node: NodeId, segment_length_m: f64) -> Placement {
    let l = segment_length_m;
    let position_m = match node {
        NodeId::Hand => Vec3::new(-0.02, -0.35 * l, 0.0),
        NodeId::Forearm => Vec3::new(-0.03, -0.75 * l, 0.0),
        NodeId::UpperArm => Vec3::new(0.0, -0.5 * l, 0.045),
        NodeId::Sternum => Vec3::new(0.11, 0.75 * l, 0.0),
        NodeId::Waist => Vec3::new(-0.12, 0.6 * l, 0.0),
    };
    Placement {
        segment: node.segment(),
        position_m,
        node_to_segment: Rot3::identity(),
    }
}

/// A thesis-like misplacement: a seeded rotation about the segment's long
/// axis (up to ±60° on the upper arm, ±10° elsewhere) and a small tilt.
pub fn misplace(p: Placement, node: NodeId, rng: &mut ChaCha8Rng) -> Placement {
    let max_twist = if node == NodeId::UpperArm {
        60f64
    } else {
        10.0
    };
    let twist = (rng.random::<f64>() * 2.0 - 1.0) * max_twist.to_radians();
    let tilt = (rng.random::<f64>() * 2.0 - 1.0) * 5f64.to_radians();
    Placement {
        node_to_segment: p.node_to_segment * rot_axis(Axis::Y, twist) * rot_axis(Axis::X, tilt),
        ..p
    }
}

/// Draws a node's true calibration: nominal slopes with a few percent
/// spread and offsets near 512 (Table 2.2: 512/508/508 with ±4 counts; the
/// externally biased high-range gyros more), low-range accelerometer y
/// reversed as in the thesis. Table 2.2 reads 448 / 512 / 575 for x at
/// "+1 g / 0 g / −1 g" of gravity along the axis, i.e. at specific force
/// −g / 0 / +g: a slope of +64 counts/g on x and z and −67.5 on y, which is
/// what this model draws around.
pub fn draw_calibration(spread: bool, rng: &mut ChaCha8Rng) -> NodeCalibration {
    let mut channels = [[ChannelCal {
        slope_counts_per_si: 0.0,
        offset_counts: 512.0,
    }; 3]; 4];
    for s in Sensor::ALL {
        for (axis, ch) in channels[s.index()].iter_mut().enumerate() {
            let sign = if s == Sensor::LowAcc && axis == 1 {
                -1.0
            } else {
                1.0
            };
            let (slope_sd, offset_sd) = match s {
                Sensor::LowAcc => (0.03, 3.0),
                Sensor::HighAcc => (0.04, 6.0),
                Sensor::LowGyro => (0.03, 5.0),
                Sensor::HighGyro => (0.04, 15.0),
            };
            let (k, o) = if spread {
                let n: f64 = StandardNormal.sample(rng);
                let m: f64 = StandardNormal.sample(rng);
                (1.0 + slope_sd * n, 512.0 + offset_sd * m)
            } else {
                (1.0, 512.0)
            };
            *ch = ChannelCal {
                slope_counts_per_si: sign * s.nominal_slope() * k,
                offset_counts: o,
            };
        }
    }
    NodeCalibration { channels }
}

/// Default white noise per sensor, SI (about 0.4–0.7 counts).
pub fn default_noise_si() -> [f64; 4] {
    [
        0.7 / Sensor::HighAcc.nominal_slope(),
        0.4 / Sensor::LowAcc.nominal_slope(),
        0.7 / Sensor::HighGyro.nominal_slope(),
        0.5 / Sensor::LowGyro.nominal_slope(),
    ]
}

/// One complete reading of all twelve channels at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullReading {
    /// Counts `[sensor][axis]` in [`Sensor::ALL`] order.
    pub counts: [[u16; 3]; 4],
    /// The exact kinematics behind them.
    pub kin: NodeKinematics,
}

impl NodeSensor {
    /// Session time of a node time.
    pub fn session_s(&self, node_us: u64) -> f64 {
        self.clock.session_s(node_us)
    }

    /// Exact kinematics at a node time.
    pub fn kinematics(&self, node_us: u64) -> NodeKinematics {
        self.motion
            .node_kinematics(&self.placement, self.session_s(node_us))
    }

    fn temperature_c(&self, t_s: f64) -> f64 {
        let th = &self.thermal;
        let age = (t_s - self.clock.power_on_s).max(0.0);
        th.ambient_c + (th.body_c - th.ambient_c) * (1.0 - (-age / th.tau_s).exp())
    }

    fn noise(&self, ch: AdcChannel, node_us: u64) -> f64 {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ (u64::from(self.node.id()) << 56));
        rng.set_stream((ch.sensor.index() * 3 + ch.axis) as u64);
        rng.set_word_pos(u128::from(node_us) * 4);
        StandardNormal.sample(&mut rng)
    }

    /// The unrounded ADC value of a channel given the exact kinematics.
    pub fn analog_counts(&self, ch: AdcChannel, kin: &NodeKinematics, node_us: u64) -> f64 {
        let axis = ch.axis.min(2);
        let t_s = self.session_s(node_us);
        let is_acc = matches!(ch.sensor, Sensor::HighAcc | Sensor::LowAcc);
        let mut v = if is_acc {
            kin.specific_force_node_m_s2[axis]
        } else {
            kin.omega_node_rad_s[axis]
        };
        let e = &self.errors;
        if e.bias {
            v += self.bias_si[ch.sensor.index()][axis];
        }
        if e.thermal {
            let dt = self.temperature_c(t_s) - self.thermal.ambient_c;
            v += dt
                * if is_acc {
                    self.thermal.acc_drift_si_per_k
                } else {
                    self.thermal.gyro_drift_si_per_k
                };
        }
        if e.noise {
            v += self.noise_si[ch.sensor.index()] * self.noise(ch, node_us);
        }
        if e.saturation {
            let r = ch.sensor.range_si() * 1.05;
            v = v.clamp(-r, r);
        }
        let cal = self.calibration.channel(ch.sensor, axis);
        let mut c = cal.offset_counts + cal.slope_counts_per_si * v;
        if e.led_spikes {
            let period = 1.0 / 33.0;
            if (t_s - self.led_phase_s).rem_euclid(period) < 1e-3 {
                c += self.led_spike_counts[ch.sensor.index()][axis];
            }
        }
        c
    }

    /// What the ADC reads on `ch` at node time `node_us` (µs since power-on).
    pub fn read_adc(&self, ch: AdcChannel, node_us: u64) -> u16 {
        let kin = self.kinematics(node_us);
        quantise(self.analog_counts(ch, &kin, node_us))
    }

    /// All twelve channels at one node time (one motion evaluation).
    pub fn read_all(&self, node_us: u64) -> FullReading {
        let kin = self.kinematics(node_us);
        let mut counts = [[0u16; 3]; 4];
        for s in Sensor::ALL {
            for (axis, c) in counts[s.index()].iter_mut().enumerate() {
                *c = quantise(self.analog_counts(AdcChannel { sensor: s, axis }, &kin, node_us));
            }
        }
        FullReading { counts, kin }
    }

    /// What the HMC6343 returns for a heading request at node time `node_us`.
    pub fn read_compass(&self, node_us: u64) -> crate::compass::CompassReading {
        self.compass.reading(self, node_us)
    }
}

/// Rounds and clamps to the 10-bit ADC range.
pub fn quantise(counts: f64) -> u16 {
    if counts.is_nan() {
        return 0;
    }
    counts
        .round()
        .clamp(0.0, f64::from(inkine_protocol::record::ADC_MAX)) as u16
}

/// Random parts of a node's model, drawn from one seeded generator.
pub fn draw_bias(errors: &SensorErrors, rng: &mut ChaCha8Rng) -> [[f64; 3]; 4] {
    let sd = [0.5, 0.05, 0.02, 0.005];
    let mut b = [[0.0; 3]; 4];
    if errors.bias {
        for (s, row) in b.iter_mut().enumerate() {
            for v in row.iter_mut() {
                *v = Normal::new(0.0, sd[s]).map_or(0.0, |n| n.sample(rng));
            }
        }
    }
    b
}

/// LED spike amplitudes, 2–6 counts with random sign.
pub fn draw_led_spikes(rng: &mut ChaCha8Rng) -> [[f64; 3]; 4] {
    let mut b = [[0.0; 3]; 4];
    for row in b.iter_mut() {
        for v in row.iter_mut() {
            let sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
            *v = sign * (2.0 + 4.0 * rng.random::<f64>());
        }
    }
    b
}
