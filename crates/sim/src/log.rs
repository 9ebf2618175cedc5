//! All SD-log writing of the simulator, in one place: the node's sampling
//! schedule (thesis Fig. 2.5) turned into protocol records and packed into
//! 512-byte blocks with `inkine_protocol::BlockBuilder`.
//!
//! Schedule, per 1 ms tick k of the node's own counter:
//! - a high-range record (all six channels), timestamp k;
//! - the low-range pair of axis k mod 3 (x, y, z: one accelerometer axis
//!   and one gyroscope axis per slot); the record is logged at the z slot,
//!   with timestamp k (its x and y pairs were sampled at k − 2 and k − 1);
//! - every `compass_period_ms` a heading request at k, ack at k + 2, data
//!   at k + 5: the compass record (and, if enabled, a raw magnetometer
//!   meta record) carry timestamp k + 5;
//! - beacon-sync meta records at the node tick after each base-station
//!   beacon arrives, and NewGesture events where the base station marks
//!   gesture starts.
//!
//! Every record generated is either written or counted lost: an SD stall
//! drops records and logs a `Meta::Loss`; a full card stops the log, the
//! rest counted in [`LogStats`]. The firmware will later replace this module
//! by its host port, sampling [`NodeSensor`] on its own schedule.

use crate::sensor::{NodeSensor, Sensor};
use inkine_protocol::record::{
    CompassRecord, EventKind, ImuRecord, LossReason, Meta, MetaRecord, Record,
};
use inkine_protocol::{BLOCK_LEN, BlockBuilder, ConfigKey, RecordKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How a node's log is produced.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogConfig {
    /// Compass request period, ms (150 on the thesis node).
    pub compass_period_ms: u64,
    /// Log the raw magnetometer after each compass record.
    pub magnetometer: bool,
    /// Base-station beacon period, ms.
    pub beacon_period_ms: u64,
    /// Radio latency from the base station to the node, µs.
    pub radio_latency_us: u64,
    /// Card capacity in blocks (`None`: unlimited).
    pub max_blocks: Option<u32>,
    /// Probability per written block that the card stalls.
    pub sd_stall_probability: f64,
    /// Records dropped by one stall.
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

struct Writer {
    node_id: u8,
    image: Vec<u8>,
    buf: [u8; BLOCK_LEN],
    open: Option<(u32, u32, Vec<Record>)>,
    seq: u32,
    stats: LogStats,
    cfg: LogConfig,
    rng: ChaCha8Rng,
    full: bool,
    pending_loss: u32,
}

impl Writer {
    fn flush(&mut self) {
        if let Some((seq, anchor, recs)) = self.open.take() {
            let mut b = BlockBuilder::new(&mut self.buf, self.node_id, seq, anchor);
            for r in &recs {
                // Records were sized to fit before they were queued.
                if b.push(r).is_ok() {
                    self.stats.written[r.kind() as usize] += 1;
                }
            }
            b.finish();
            self.image.extend_from_slice(&self.buf);
            self.stats.blocks += 1;
        }
    }

    fn bits(recs: &[Record]) -> usize {
        recs.iter().map(|r| r.bit_len()).sum()
    }

    fn push(&mut self, node_ms: u64, rec: Record) {
        self.stats.generated[rec.kind() as usize] += 1;
        if self.full {
            self.stats.lost_card_full += 1;
            return;
        }
        if self.pending_loss > 0 {
            self.pending_loss -= 1;
            self.stats.lost_stall += 1;
            if self.pending_loss == 0 {
                let lost = self.cfg.sd_stall_records;
                self.append(
                    node_ms,
                    Record::Meta(MetaRecord {
                        timestamp_ms: node_ms as u16,
                        meta: Meta::Loss {
                            reason: LossReason::SdStall,
                            count: lost,
                        },
                    }),
                );
            }
            return;
        }
        self.append(node_ms, rec);
    }

    fn append(&mut self, node_ms: u64, rec: Record) {
        let fits = self.open.as_ref().is_some_and(|(_, _, recs)| {
            Self::bits(recs) + rec.bit_len() <= inkine_protocol::block::PAYLOAD_BITS
        });
        if !fits {
            self.flush();
            if self.cfg.max_blocks.is_some_and(|m| self.seq >= m) {
                self.full = true;
                self.stats.lost_card_full += 1;
                return;
            }
            if self.seq > 0
                && self.cfg.sd_stall_probability > 0.0
                && self.rng.random::<f64>() < self.cfg.sd_stall_probability
            {
                // The card stalls: this record and the next ones are dropped.
                self.pending_loss = self.cfg.sd_stall_records;
                self.stats.generated[rec.kind() as usize] -= 1;
                self.push(node_ms, rec);
                return;
            }
            self.open = Some((self.seq, node_ms as u32, Vec::with_capacity(56)));
            self.seq += 1;
        }
        if let Some((_, _, recs)) = self.open.as_mut() {
            recs.push(rec);
        }
    }
}

/// Writes the log of one node from session time `start_s` to `end_s`.
pub fn write_node_log(
    node: &NodeSensor,
    start_s: f64,
    end_s: f64,
    events: &[BaseEvent],
    cfg: &LogConfig,
) -> NodeLog {
    let mut w = Writer {
        node_id: node.node.id(),
        image: Vec::new(),
        buf: [0u8; BLOCK_LEN],
        open: None,
        seq: 0,
        stats: LogStats::default(),
        cfg: *cfg,
        rng: ChaCha8Rng::seed_from_u64(node.seed ^ 0x5D ^ u64::from(node.node.id())),
        full: false,
        pending_loss: 0,
    };
    let k0 = node.clock.node_us(start_s).max(0.0).ceil() as u64 / 1000 + 1;
    let k1 = (node.clock.node_us(end_s).max(0.0) / 1000.0).floor() as u64;
    // Meta queue: (node ms, meta), from beacons and events, in time order.
    let mut metas: Vec<(u64, Meta)> = Vec::new();
    let tick_after = |t_s: f64| {
        (node.clock.node_us(t_s + cfg.radio_latency_us as f64 * 1e-6) / 1000.0).floor() as u64 + 1
    };
    if cfg.beacon_period_ms > 0 {
        let p = cfg.beacon_period_ms as f64 * 1e-3;
        let mut j = (start_s / p).ceil().max(0.0) as u64;
        while (j as f64) * p < end_s {
            let tb = j as f64 * p;
            metas.push((
                tick_after(tb),
                Meta::BeaconSync {
                    base_time_ms: (j * cfg.beacon_period_ms) as u32,
                    beacon_seq: j as u16,
                },
            ));
            j += 1;
        }
    }
    for e in events {
        if e.t_s >= start_s && e.t_s < end_s {
            metas.push((
                tick_after(e.t_s),
                Meta::Event {
                    event: e.event,
                    value: e.value,
                },
            ));
        }
    }
    metas.sort_by_key(|m| m.0);
    let mut mi = 0;
    let configs = [
        (ConfigKey::NODE_ID, u32::from(node.node.id())),
        (ConfigKey::COMPASS_PERIOD_MS, cfg.compass_period_ms as u32),
        (ConfigKey::MAGNETOMETER, u32::from(cfg.magnetometer)),
        (ConfigKey::SAMPLING, 1),
    ];
    for (key, value) in configs {
        w.push(
            k0,
            Record::Meta(MetaRecord {
                timestamp_ms: k0 as u16,
                meta: Meta::Config { key, value },
            }),
        );
    }
    let mut low_acc = [0u16; 3];
    let mut low_gyro = [0u16; 3];
    let mut pending_compass: Option<(u64, crate::compass::CompassReading)> = None;
    let hi = Sensor::HighAcc as usize;
    let hg = Sensor::HighGyro as usize;
    let la = Sensor::LowAcc as usize;
    let lg = Sensor::LowGyro as usize;
    for k in k0..=k1 {
        while mi < metas.len() && metas[mi].0 <= k {
            w.push(
                k,
                Record::Meta(MetaRecord {
                    timestamp_ms: k as u16,
                    meta: metas[mi].1,
                }),
            );
            mi += 1;
        }
        let r = node.read_all(k * 1000);
        w.push(
            k,
            Record::High(ImuRecord {
                gyro: r.counts[hg],
                acc: r.counts[hi],
                timestamp_ms: k as u16,
            }),
        );
        let axis = (k % 3) as usize;
        low_acc[axis] = r.counts[la][axis];
        low_gyro[axis] = r.counts[lg][axis];
        if axis == 2 && k >= k0 + 2 {
            w.push(
                k,
                Record::Low(ImuRecord {
                    gyro: low_gyro,
                    acc: low_acc,
                    timestamp_ms: k as u16,
                }),
            );
        }
        if cfg.compass_period_ms > 0 && k % cfg.compass_period_ms == 0 {
            pending_compass = Some((
                k + crate::compass::DATA_DELAY_US / 1000,
                node.read_compass(k * 1000),
            ));
        }
        if let Some((due, c)) = pending_compass.filter(|(due, _)| *due == k) {
            w.push(
                due,
                Record::Compass(CompassRecord {
                    heading_decideg: c.heading_decideg,
                    pitch_decideg: c.pitch_decideg,
                    roll_decideg: c.roll_decideg,
                    timestamp_ms: due as u16,
                }),
            );
            if cfg.magnetometer {
                w.push(
                    due,
                    Record::Meta(MetaRecord {
                        timestamp_ms: due as u16,
                        meta: Meta::Magnetometer { raw: c.mag_raw },
                    }),
                );
            }
            pending_compass = None;
        }
    }
    w.flush();
    NodeLog {
        node_id: w.node_id,
        image: w.image,
        stats: w.stats,
    }
}

/// Records of a kind, for reading [`LogStats`] arrays.
pub fn kind_index(kind: RecordKind) -> usize {
    kind as usize
}
