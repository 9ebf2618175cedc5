//! The state both halves of the firmware touch: the 1 ms counter, the
//! sampling switch and configuration, the log ring and the counters.
//!
//! The tick (a timer interrupt on the MCU) takes it for its whole slot; the
//! background takes it only for short copies and flag changes. Access goes
//! through [`SharedAccess`], which an MCU port implements with a critical
//! section (no compare-and-swap needed) and the host port with a `RefCell`.

use crate::logger::{LogQueue, Logged};
use crate::schedule::Schedule;
use core::cell::RefCell;
use inkine_protocol::{ConfigKey, Meta, MetaRecord, Record};

/// Firmware version logged at every start: major << 16 | minor.
pub const FIRMWARE_VERSION: u32 = 1 << 16;
/// Default: log every 10th received beacon (20 Hz of the 200 Hz beacon).
///
/// Why not all of them: each beacon record is 72 bits, so logging all 200
/// adds 14.4 kbit/s (7 %) to a node's 208 kbit/s stream, while the clock
/// fit needs far fewer points: crystal drift is a few ppm, so 20 points a
/// second pin the offset to well under a millisecond and every lost beacon
/// only delays the next logged one.
pub const DEFAULT_BEACON_LOG_DIVIDER: u16 = 10;

/// Settings the base station can change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeConfig {
    /// Node id (block headers, frame targets). 0xFF is broadcast.
    pub node_id: u8,
    /// Hardware revision (logged, selects the calibration on the host).
    pub hardware_revision: u16,
    /// The sampling timetable.
    pub schedule: Schedule,
    /// Log every n-th received beacon.
    pub beacon_log_divider: u16,
}

impl NodeConfig {
    /// The defaults for node `node_id`.
    pub const fn new(node_id: u8) -> Self {
        Self {
            node_id,
            hardware_revision: 1,
            schedule: Schedule {
                compass_period_ms: crate::schedule::DEFAULT_COMPASS_PERIOD_MS,
                magnetometer: false,
            },
            beacon_log_divider: DEFAULT_BEACON_LOG_DIVIDER,
        }
    }
}

/// Counters the status frame reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Blocks on the card.
    pub blocks_written: u32,
    /// Records dropped because the card was full.
    pub card_full_lost: u32,
    /// Records dropped by converter or compass faults.
    pub fault_lost: u32,
    /// Frames received with a bad CRC or unknown kind.
    pub bad_frames: u32,
    /// Beacons received while sampling.
    pub beacons_received: u32,
    /// Beacons logged.
    pub beacons_logged: u32,
}

/// The shared state, with a log ring of `N` slots.
#[derive(Debug)]
pub struct Shared<const N: usize> {
    /// The node's 1 ms counter (since power-up).
    pub now_ms: u32,
    /// Whether the node is sampling.
    pub sampling: bool,
    /// Slot number: ms since sampling started.
    pub slot: u32,
    /// Current configuration.
    pub config: NodeConfig,
    /// The log ring.
    pub log: LogQueue<N>,
    /// Counters.
    pub stats: Stats,
    /// Battery voltage for the status frame (0: not measured).
    pub battery_mv: u16,
}

impl<const N: usize> Shared<N> {
    /// Power-up state; the log continues at block `next_sequence`.
    pub const fn new(config: NodeConfig, next_sequence: u32) -> Self {
        Self {
            now_ms: 0,
            sampling: false,
            slot: 0,
            config,
            log: LogQueue::new(next_sequence),
            stats: Stats {
                blocks_written: next_sequence,
                card_full_lost: 0,
                fault_lost: 0,
                bad_frames: 0,
                beacons_received: 0,
                beacons_logged: 0,
            },
            battery_mv: 0,
        }
    }

    /// Logs a record stamped with the current time.
    pub fn log(&mut self, record: Record) -> Logged {
        self.log.push(record, self.config.node_id, self.now_ms)
    }

    /// Logs a meta record at node time `at_ms`.
    pub fn log_meta_at(&mut self, at_ms: u32, meta: Meta) -> Logged {
        let r = Record::Meta(MetaRecord {
            timestamp_ms: at_ms as u16,
            meta,
        });
        self.log(r)
    }

    /// Logs a meta record now.
    pub fn log_meta(&mut self, meta: Meta) -> Logged {
        self.log_meta_at(self.now_ms, meta)
    }

    /// Logs a configuration record.
    pub fn log_config(&mut self, key: ConfigKey, value: u32) -> Logged {
        self.log_meta(Meta::Config { key, value })
    }

    /// Starts sampling at slot 0 and logs the configuration first, so every
    /// recording describes itself.
    pub fn start_sampling(&mut self) {
        if self.sampling {
            return;
        }
        self.sampling = true;
        self.slot = 0;
        let c = self.config;
        self.log_config(ConfigKey::FIRMWARE_VERSION, FIRMWARE_VERSION);
        self.log_config(ConfigKey::NODE_ID, u32::from(c.node_id));
        self.log_config(ConfigKey::HARDWARE_REVISION, u32::from(c.hardware_revision));
        self.log_config(
            ConfigKey::COMPASS_PERIOD_MS,
            u32::from(c.schedule.compass_period_ms),
        );
        self.log_config(ConfigKey::MAGNETOMETER, u32::from(c.schedule.magnetometer));
        self.log_config(
            ConfigKey::BEACON_LOG_DIVIDER,
            u32::from(c.beacon_log_divider),
        );
        self.log_config(ConfigKey::SAMPLING, 1);
    }

    /// Stops sampling, logs it and queues the open block for the card.
    pub fn stop_sampling(&mut self) {
        if !self.sampling {
            return;
        }
        self.log_config(ConfigKey::SAMPLING, 0);
        self.sampling = false;
        self.log.flush();
    }

    /// Every record the node could not log, for any reason.
    pub fn records_lost(&self) -> u32 {
        self.log.lost_total()
    }
}

/// Access to the shared state for the background half.
pub trait SharedAccess<const N: usize> {
    /// Runs `f` with exclusive access (inside a critical section on an MCU).
    fn with<R>(&self, f: impl FnOnce(&mut Shared<N>) -> R) -> R;
}

/// Single-threaded access (host port and tests).
impl<const N: usize> SharedAccess<N> for RefCell<Shared<N>> {
    fn with<R>(&self, f: impl FnOnce(&mut Shared<N>) -> R) -> R {
        f(&mut self.borrow_mut())
    }
}
