//! All SD-log writing of the simulator, in one place: the node's own
//! firmware (the `inkine-firmware` host port) samples the sensor model and
//! writes the card, so a simulated log is byte for byte what the node's
//! firmware would write given these sensor values and radio frames.
//!
//! What the firmware does per 1 ms tick k of the node's own counter
//! (thesis Fig. 2.5):
//! - a high-range record (all six channels), timestamp k;
//! - the low-range pair of axis k mod 3 (x, y, z: one accelerometer axis
//!   and one gyroscope axis per slot); the record is logged at the z slot,
//!   with timestamp k (its x and y pairs were sampled at k − 2 and k − 1);
//! - every `compass_period_ms` (at counter multiples of it) a heading
//!   request at k, ack at k + 2, data at k + 5: the compass record carries
//!   timestamp k + 5 and the answer to the request at k; with the
//!   magnetometer on, a raw-field request (0x45) at k + 6 whose answer is
//!   logged as a meta record at k + 11;
//! - beacon-sync meta records stamped with the node millisecond the beacon
//!   arrived in, and events where the base station marks gesture starts;
//! - configuration records at the start, `SAMPLING = 0` at the stop.
//!
//! Every record generated is either written or counted lost: an SD stall
//! that outlasts the firmware's RAM ring drops records and logs a
//! `Meta::Loss`; a full card stops the log, the rest counted in
//! [`LogStats`].

use crate::compass::CompassReading;
use crate::sensor::{FullReading, NodeSensor, Sensor};
use inkine_firmware::drivers::hmc6343::Heading;
use inkine_firmware::host::{HostNode, SensorFeed, SimCard};
use inkine_firmware::schedule::MIN_COMPASS_PERIOD_MS;
use inkine_firmware::{AnalogChannel, NodeConfig};
use inkine_protocol::record::{EventKind, Meta, MetaRecord, Record};
use inkine_protocol::{Command, Frame, RecordKind, decode_all};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How a node's log is produced.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogConfig {
    /// Compass request period, ms (150 on the thesis node; at least 12).
    pub compass_period_ms: u64,
    /// Log the raw magnetometer after each compass record.
    pub magnetometer: bool,
    /// Base-station beacon period, ms (every received beacon is logged).
    pub beacon_period_ms: u64,
    /// Radio latency from the base station to the node, µs.
    pub radio_latency_us: u64,
    /// Card capacity in blocks (`None`: unlimited).
    pub max_blocks: Option<u32>,
    /// Probability per written block that the card stalls.
    pub sd_stall_probability: f64,
    /// The records one stall costs on average: a stall keeps the card busy
    /// for the firmware's RAM ring depth ([`RING_DEPTH_MS`]) plus the time
    /// the node takes to produce this many records (the exact loss depends
    /// on how full the open block was).
    pub sd_stall_records: u32,
}

impl Default for LogConfig {
    fn default() -> Self {
        Self {
            compass_period_ms: 150,
            magnetometer: true,
            beacon_period_ms: 100,
            radio_latency_us: 400,
            max_blocks: None,
            sd_stall_probability: 0.0,
            sd_stall_records: 20,
        }
    }
}

/// How long the firmware's RAM ring rides out a card that stalls on a
/// write, on average, ms: the open block's remainder and three more blocks
/// of about 37 ms each.
pub const RING_DEPTH_MS: u64 = 130;

/// Records the node produces per ms (1 high, 1/3 low, compass, beacons),
/// as a ratio for integer maths: 4 records per 3 ms.
const RECORDS_PER_MS: (u64, u64) = (4, 3);

/// What happened to the records of one node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LogStats {
    /// Records generated, by [`RecordKind`] code.
    pub generated: [u64; 4],
    /// Records written to blocks, by kind (including Loss meta records).
    pub written: [u64; 4],
    /// Records lost to SD stalls (announced by Loss records in the log).
    pub lost_stall: u64,
    /// Records lost because the card was full (not announced).
    pub lost_card_full: u64,
    /// Blocks written.
    pub blocks: u32,
}

/// A base-station event to forward into the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseEvent {
    /// Session (base-station) time, s.
    pub t_s: f64,
    /// What.
    pub event: EventKind,
    /// Its argument (gesture number, ...).
    pub value: u32,
}

/// One node's SD log image and its account.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeLog {
    /// Protocol node id.
    pub node_id: u8,
    /// The image: whole 512-byte blocks.
    pub image: Vec<u8>,
    /// What was generated, written and lost.
    pub stats: LogStats,
}

/// The sensor model as the firmware's host port sees it: what the ADC
/// reads on a channel at a node time, what the HMC6343 answers to a request
/// at a node time. One full reading per node microsecond is computed once
/// and shared by the channels converted at that time.
struct Feed<'a> {
    node: &'a NodeSensor,
    reading: Option<(u64, FullReading)>,
    compass: Option<(u64, CompassReading)>,
}

impl Feed<'_> {
    fn full(&mut self, t_us: u64) -> &FullReading {
        if self.reading.as_ref().is_none_or(|(t, _)| *t != t_us) {
            self.reading = Some((t_us, self.node.read_all(t_us)));
        }
        match &self.reading {
            Some((_, r)) => r,
            None => unreachable!("just filled"),
        }
    }

    fn answer(&mut self, t_us: u64) -> CompassReading {
        match self.compass {
            Some((t, c)) if t == t_us => c,
            _ => {
                let c = self.node.read_compass(t_us);
                self.compass = Some((t_us, c));
                c
            }
        }
    }
}

impl SensorFeed for Feed<'_> {
    fn adc(&mut self, channel: AnalogChannel, node_time_us: u64) -> u16 {
        let (sensor, axis) = match channel {
            AnalogChannel::HighGyro(a) => (Sensor::HighGyro, a.index()),
            AnalogChannel::HighAcc(a) => (Sensor::HighAcc, a.index()),
            AnalogChannel::LowGyro(a) => (Sensor::LowGyro, a.index()),
            AnalogChannel::LowAcc(a) => (Sensor::LowAcc, a.index()),
        };
        self.full(node_time_us).counts[sensor as usize][axis]
    }

    fn compass(&mut self, node_time_us: u64) -> Heading {
        let c = self.answer(node_time_us);
        Heading {
            heading_decideg: c.heading_decideg,
            pitch_decideg: c.pitch_decideg,
            roll_decideg: c.roll_decideg,
        }
    }

    fn magnetometer(&mut self, node_time_us: u64) -> [i16; 3] {
        self.answer(node_time_us).mag_raw
    }
}

/// Writes the log of one node from session time `start_s` to `end_s`: the
/// node is told to start sampling so that its first tick is the first
/// whole node millisecond after `start_s`, and to stop after the last one
/// before `end_s`.
pub fn write_node_log(
    node: &NodeSensor,
    start_s: f64,
    end_s: f64,
    events: &[BaseEvent],
    cfg: &LogConfig,
) -> NodeLog {
    let node_id = node.node.id();
    let k0 = node.clock.node_us(start_s).max(0.0).ceil() as u64 / 1000 + 1;
    let k1 = ((node.clock.node_us(end_s).max(0.0) / 1000.0).floor() as u64).max(k0);
    let mut config = NodeConfig::new(node_id);
    config.schedule.compass_period_ms =
        cfg.compass_period_ms
            .clamp(u64::from(MIN_COMPASS_PERIOD_MS), u64::from(u16::MAX)) as u16;
    config.schedule.magnetometer = cfg.magnetometer;
    config.beacon_log_divider = 1;

    let mut card = SimCard::new(cfg.max_blocks.unwrap_or(u32::MAX));
    if cfg.sd_stall_probability > 0.0 {
        let mut rng = ChaCha8Rng::seed_from_u64(node.seed ^ 0x5D ^ u64::from(node_id));
        let p = cfg.sd_stall_probability;
        let (num, den) = RECORDS_PER_MS;
        let stall_ms = RING_DEPTH_MS + (u64::from(cfg.sd_stall_records) * den).div_ceil(num);
        card.write_time = Some(Box::new(move |index| {
            if index > 0 && rng.random::<f64>() < p {
                stall_ms
            } else {
                1
            }
        }));
    }
    let feed = Feed {
        node,
        reading: None,
        compass: None,
    };
    let mut host = HostNode::new(feed, config, card);

    // Radio traffic lands in the node millisecond it arrives in.
    let arrival_ms = |t_s: f64| {
        (node
            .clock
            .node_us(t_s + cfg.radio_latency_us as f64 * 1e-6)
            .max(0.0)
            / 1000.0)
            .floor() as u64
    };
    // The command is handled after the tick of its millisecond: sampling
    // starts with tick k0 and ends with tick k1.
    host.command(k0 - 1, Command::StartSampling);
    if cfg.beacon_period_ms > 0 {
        let p = cfg.beacon_period_ms as f64 * 1e-3;
        let mut j = (start_s / p).ceil().max(0.0) as u64;
        while (j as f64) * p < end_s {
            let t = arrival_ms(j as f64 * p);
            if t >= k0 && t <= k1 {
                host.inject(
                    t,
                    Frame::Beacon {
                        base_time_ms: (j * cfg.beacon_period_ms) as u32,
                        seq: j as u16,
                    },
                );
            }
            j += 1;
        }
    }
    for e in events {
        let t = arrival_ms(e.t_s);
        if e.t_s >= start_s && e.t_s < end_s && t >= k0 && t <= k1 {
            host.command(
                t,
                Command::MarkEvent {
                    event: e.event,
                    value: e.value,
                },
            );
        }
    }
    host.command(k1, Command::StopSampling);
    host.run_until(k1);
    // Let the card catch up with everything queued (stalls included).
    host.drain(60_000);

    let image = host.image();
    let mut stats = LogStats::default();
    let (records, account) = decode_all(&image[..]).unwrap_or_default();
    let mut loss_records = 0u64;
    for r in &records {
        stats.written[r.record.kind() as usize] += 1;
        if matches!(
            r.record,
            Record::Meta(MetaRecord {
                meta: Meta::Loss { .. },
                ..
            })
        ) {
            loss_records += 1;
        }
    }
    let stall = host.shared().log.stall_lost_by_kind();
    let full = host.card_full_lost_by_kind();
    for k in 0..4 {
        stats.generated[k] = stats.written[k] + u64::from(stall[k]) + u64::from(full[k]);
        stats.lost_stall += u64::from(stall[k]);
        stats.lost_card_full += u64::from(full[k]);
    }
    // Loss records announce losses; they are not generated samples.
    stats.generated[RecordKind::Meta as usize] -= loss_records;
    stats.blocks = account.nodes.get(&node_id).map_or(0, |n| n.blocks as u32);
    NodeLog {
        node_id,
        image,
        stats,
    }
}

/// Records of a kind, for reading [`LogStats`] arrays.
pub fn kind_index(kind: RecordKind) -> usize {
    kind as usize
}
