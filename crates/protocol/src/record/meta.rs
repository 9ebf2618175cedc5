//! Meta records: the fourth sample type, for everything a log carries besides
//! samples. Every meta record has the same 72-bit shape (type, 6-bit kind,
//! timestamp, 48-bit payload), so a reader can skip kinds it does not know.

use super::RecordError;
use crate::bits::{FieldPacker, Window};

/// What happened at the base station, forwarded to every node's log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// A new player steps up.
    NewPlayer,
    /// A new gesture (pitch, swing) begins.
    NewGesture,
    /// A new activity (drill, session part) begins.
    NewActivity,
    /// A code this version does not name.
    Other(u16),
}

impl EventKind {
    /// The 16-bit wire code.
    pub const fn code(self) -> u16 {
        match self {
            Self::NewPlayer => 1,
            Self::NewGesture => 2,
            Self::NewActivity => 3,
            Self::Other(c) => c,
        }
    }

    /// The kind for a wire code.
    pub const fn from_code(code: u16) -> Self {
        match code {
            1 => Self::NewPlayer,
            2 => Self::NewGesture,
            3 => Self::NewActivity,
            c => Self::Other(c),
        }
    }
}

/// Why records were lost on the node before they reached the card.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LossReason {
    /// Both log buffers were full while the SD card was busy.
    SdStall,
    /// The card was full; logging stopped.
    CardFull,
    /// The compass did not answer in time.
    CompassTimeout,
    /// An ADC conversion failed.
    AdcFault,
    /// A code this version does not name.
    Other(u16),
}

impl LossReason {
    /// The 16-bit wire code.
    pub const fn code(self) -> u16 {
        match self {
            Self::SdStall => 1,
            Self::CardFull => 2,
            Self::CompassTimeout => 3,
            Self::AdcFault => 4,
            Self::Other(c) => c,
        }
    }

    /// The reason for a wire code.
    pub const fn from_code(code: u16) -> Self {
        match code {
            1 => Self::SdStall,
            2 => Self::CardFull,
            3 => Self::CompassTimeout,
            4 => Self::AdcFault,
            c => Self::Other(c),
        }
    }
}

/// A configuration key. Open-ended on purpose: a node may log settings a
/// given host does not know, and the host keeps them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ConfigKey(pub u16);

impl ConfigKey {
    /// Sampling on (1) or off (0).
    pub const SAMPLING: Self = Self(1);
    /// Compass request period in ms (150 on the thesis node).
    pub const COMPASS_PERIOD_MS: Self = Self(2);
    /// The node's id.
    pub const NODE_ID: Self = Self(3);
    /// Hardware revision of the node (selects its calibration).
    pub const HARDWARE_REVISION: Self = Self(4);
    /// Firmware version, major << 16 | minor.
    pub const FIRMWARE_VERSION: Self = Self(5);
    /// Every how many received beacons one is logged.
    pub const BEACON_LOG_DIVIDER: Self = Self(6);
    /// Raw magnetometer logging on (1) or off (0).
    pub const MAGNETOMETER: Self = Self(7);
}

/// The content of a meta record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Meta {
    /// A base-station beacon was received: its clock against the node's
    /// (the record's timestamp is the node's time of reception).
    BeaconSync {
        /// Base-station millisecond clock carried by the beacon.
        base_time_ms: u32,
        /// Beacon sequence number.
        beacon_seq: u16,
    },
    /// An event marked at the base station.
    Event {
        /// What happened.
        event: EventKind,
        /// Event argument (player id, gesture number, ...).
        value: u32,
    },
    /// A configuration value took effect.
    Config {
        /// Which setting.
        key: ConfigKey,
        /// Its new value.
        value: u32,
    },
    /// Raw HMC6343 magnetometer output (command 0x45), x, y, z counts.
    Magnetometer {
        /// Raw field, chip counts.
        raw: [i16; 3],
    },
    /// Records the node could not log.
    Loss {
        /// Why.
        reason: LossReason,
        /// How many records.
        count: u32,
    },
    /// A kind this version does not know, kept verbatim.
    Unknown {
        /// 6-bit kind code (≥ [`Meta::FIRST_FREE_KIND`]).
        kind: u8,
        /// The 48-bit payload, MSB first.
        payload: [u8; 6],
    },
}

impl Meta {
    /// The first kind code not used by a named variant.
    pub const FIRST_FREE_KIND: u8 = 5;

    /// The 6-bit kind code.
    pub const fn kind_code(&self) -> u8 {
        match self {
            Self::BeaconSync { .. } => 0,
            Self::Event { .. } => 1,
            Self::Config { .. } => 2,
            Self::Magnetometer { .. } => 3,
            Self::Loss { .. } => 4,
            Self::Unknown { kind, .. } => *kind,
        }
    }

    pub(crate) fn check(&self) -> Result<(), RecordError> {
        if let Self::Unknown { kind, .. } = *self
            && !(Self::FIRST_FREE_KIND..64).contains(&kind)
        {
            return Err(RecordError::BadMetaKind(kind));
        }
        Ok(())
    }

    fn payload(&self) -> u64 {
        let hi16_lo32 = |a: u16, b: u32| (u64::from(a) << 32) | u64::from(b);
        match *self {
            Self::BeaconSync {
                base_time_ms,
                beacon_seq,
            } => (u64::from(base_time_ms) << 16) | u64::from(beacon_seq),
            Self::Event { event, value } => hi16_lo32(event.code(), value),
            Self::Config { key, value } => hi16_lo32(key.0, value),
            Self::Magnetometer { raw } => {
                (u64::from(raw[0] as u16) << 32)
                    | (u64::from(raw[1] as u16) << 16)
                    | u64::from(raw[2] as u16)
            }
            Self::Loss { reason, count } => hi16_lo32(reason.code(), count),
            Self::Unknown { payload, .. } => {
                let [a, b, c, d, e, f] = payload;
                u64::from_be_bytes([0, 0, a, b, c, d, e, f])
            }
        }
    }

    /// Records a meta record of `kind` with payload `p` reports lost on
    /// the node (a [`Meta::Loss`] record's count; 0 for every other kind).
    #[inline]
    pub(crate) const fn lost_in(kind: u8, p: u64) -> u64 {
        if kind == 4 { p & 0xFFFF_FFFF } else { 0 }
    }

    pub(crate) fn from_parts(kind: u8, p: u64) -> Self {
        let hi = (p >> 32) as u16;
        let lo = p as u32;
        match kind {
            0 => Self::BeaconSync {
                base_time_ms: (p >> 16) as u32,
                beacon_seq: p as u16,
            },
            1 => Self::Event {
                event: EventKind::from_code(hi),
                value: lo,
            },
            2 => Self::Config {
                key: ConfigKey(hi),
                value: lo,
            },
            3 => Self::Magnetometer {
                raw: [
                    (p >> 32) as u16 as i16,
                    (p >> 16) as u16 as i16,
                    p as u16 as i16,
                ],
            },
            4 => Self::Loss {
                reason: LossReason::from_code(hi),
                count: lo,
            },
            kind => {
                let [_, _, a, b, c, d, e, f] = p.to_be_bytes();
                Self::Unknown {
                    kind,
                    payload: [a, b, c, d, e, f],
                }
            }
        }
    }
}

/// A meta record: its content and when the node logged it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MetaRecord {
    /// Low 16 bits of the node's millisecond counter.
    pub timestamp_ms: u16,
    /// What the record says.
    pub meta: Meta,
}

impl MetaRecord {
    pub(crate) fn pack(&self, w: &mut FieldPacker) {
        w.push(u64::from(self.meta.kind_code()), 6);
        w.push(u64::from(self.timestamp_ms), 16);
        w.push(self.meta.payload(), 48);
    }

    #[inline]
    pub(crate) fn read(window: Window) -> Self {
        let kind = window.field(2, 6) as u8;
        Self {
            timestamp_ms: window.field(8, 16) as u16,
            meta: Meta::from_parts(kind, window.field(24, 48)),
        }
    }
}
