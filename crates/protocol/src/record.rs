//! Sample records: the four record types a node logs, and their bit layout.
//!
//! Every record starts with its 2-bit type, so a reader always knows how many
//! bits follow; the thesis lists the type last, which would make a stream of
//! back-to-back records undecodable. Field order after the type follows the
//! thesis (equations 2.1–2.3). All fields are MSB first, records are packed
//! back to back with no alignment.

mod meta;

pub use meta::{ConfigKey, EventKind, LossReason, Meta, MetaRecord};

use crate::bits::{BitWriter, FieldPacker, Window};
use core::fmt;

/// Bits per ADC sample on the node (the UC3B's 10-bit converter).
pub const ADC_BITS: u32 = 10;
/// Largest ADC sample value.
pub const ADC_MAX: u16 = (1 << ADC_BITS) - 1;

/// Bits in a high- or low-range record (2 + 6 × 10 + 16).
pub const IMU_RECORD_BITS: usize = 78;
/// Bits in a compass record (2 + 3 × 16 + 16).
pub const COMPASS_RECORD_BITS: usize = 66;
/// Bits in a meta record (2 + 6 + 16 + 48).
pub const META_RECORD_BITS: usize = 72;
/// The shortest record, which bounds how many fit in a block.
pub const MIN_RECORD_BITS: usize = COMPASS_RECORD_BITS;

/// The 2-bit sample type that leads every record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum RecordKind {
    /// High-range gyroscope (±10000 °/s) and accelerometer (±120 g), every 1 ms.
    High = 0,
    /// Low-range gyroscope (±300 °/s) and accelerometer (±6 g), one full set every 3 ms.
    Low = 1,
    /// HMC6343 heading, pitch and roll, every 150 ms.
    Compass = 2,
    /// Everything else a log must carry: beacon sync, events, configuration,
    /// raw magnetometer, counted losses.
    Meta = 3,
}

impl RecordKind {
    /// All kinds, in code order.
    pub const ALL: [RecordKind; 4] = [Self::High, Self::Low, Self::Compass, Self::Meta];

    /// The kind for a 2-bit code (only the low two bits are used).
    pub const fn from_code(code: u8) -> Self {
        match code & 0b11 {
            0 => Self::High,
            1 => Self::Low,
            2 => Self::Compass,
            _ => Self::Meta,
        }
    }

    /// Length of a record of this kind in bits, type included.
    pub const fn bit_len(self) -> usize {
        match self {
            Self::High | Self::Low => IMU_RECORD_BITS,
            Self::Compass => COMPASS_RECORD_BITS,
            Self::Meta => META_RECORD_BITS,
        }
    }
}

/// One six-channel inertial sample in raw 10-bit ADC counts (0..=1023).
///
/// Channel order is the node's, as the thesis names it: gyroscope pitch, roll,
/// yaw and accelerometer x, y, z. Which body axis each channel is on is
/// calibration data (`inkine-calib`), not protocol.
///
/// For a low-range record the six channels are sampled in three consecutive
/// 1 ms slots (x-axis pair first); `timestamp_ms` is the slot of the last
/// pair, the instant the record was complete and logged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ImuRecord {
    /// Gyroscope pitch, roll, yaw channels, raw counts.
    pub gyro: [u16; 3],
    /// Accelerometer x, y, z channels, raw counts.
    pub acc: [u16; 3],
    /// Low 16 bits of the node's millisecond counter.
    pub timestamp_ms: u16,
}

/// One HMC6343 heading/pitch/roll reading, in tenths of a degree as the
/// chip reports it (heading 0..=3600, pitch and roll −900..=900).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct CompassRecord {
    /// Heading, tenths of a degree.
    pub heading_decideg: u16,
    /// Pitch, tenths of a degree.
    pub pitch_decideg: i16,
    /// Roll, tenths of a degree.
    pub roll_decideg: i16,
    /// Low 16 bits of the node's millisecond counter when the data was read.
    pub timestamp_ms: u16,
}

/// Any record a node logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Record {
    /// High-range inertial sample.
    High(ImuRecord),
    /// Low-range inertial sample.
    Low(ImuRecord),
    /// Compass sample.
    Compass(CompassRecord),
    /// Meta record.
    Meta(MetaRecord),
}

/// Why a record could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordError {
    /// A 10-bit ADC field holds a value above [`ADC_MAX`].
    AdcOutOfRange {
        /// Which field (`"gyro[1]"`, `"acc[2]"`, ...).
        field: &'static str,
        /// The offending value.
        value: u16,
    },
    /// A meta kind code that does not fit its 6-bit field or that collides
    /// with a known kind.
    BadMetaKind(u8),
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::AdcOutOfRange { field, value } => {
                write!(f, "{field} = {value} does not fit a 10-bit ADC field")
            }
            Self::BadMetaKind(k) => write!(f, "meta kind {k} is not a free 6-bit code"),
        }
    }
}

impl core::error::Error for RecordError {}

const GYRO_NAMES: [&str; 3] = ["gyro[0]", "gyro[1]", "gyro[2]"];
const ACC_NAMES: [&str; 3] = ["acc[0]", "acc[1]", "acc[2]"];

impl ImuRecord {
    fn check(&self) -> Result<(), RecordError> {
        for (i, &v) in self.gyro.iter().enumerate() {
            if v > ADC_MAX {
                return Err(RecordError::AdcOutOfRange {
                    field: GYRO_NAMES[i],
                    value: v,
                });
            }
        }
        for (i, &v) in self.acc.iter().enumerate() {
            if v > ADC_MAX {
                return Err(RecordError::AdcOutOfRange {
                    field: ACC_NAMES[i],
                    value: v,
                });
            }
        }
        Ok(())
    }

    fn pack(&self, w: &mut FieldPacker) {
        for v in self.gyro.iter().chain(self.acc.iter()) {
            w.push(u64::from(*v), ADC_BITS);
        }
        w.push(u64::from(self.timestamp_ms), 16);
    }

    #[inline]
    fn read(window: Window) -> Self {
        let ch = |i: u32| window.field(2 + i * ADC_BITS, ADC_BITS) as u16;
        Self {
            gyro: [ch(0), ch(1), ch(2)],
            acc: [ch(3), ch(4), ch(5)],
            timestamp_ms: window.field(62, 16) as u16,
        }
    }
}

impl CompassRecord {
    fn pack(&self, w: &mut FieldPacker) {
        w.push(u64::from(self.heading_decideg), 16);
        w.push(u64::from(self.pitch_decideg as u16), 16);
        w.push(u64::from(self.roll_decideg as u16), 16);
        w.push(u64::from(self.timestamp_ms), 16);
    }

    #[inline]
    fn read(window: Window) -> Self {
        Self {
            heading_decideg: window.field(2, 16) as u16,
            pitch_decideg: window.field(18, 16) as u16 as i16,
            roll_decideg: window.field(34, 16) as u16 as i16,
            timestamp_ms: window.field(50, 16) as u16,
        }
    }
}

impl Record {
    /// The record's type.
    pub const fn kind(&self) -> RecordKind {
        match self {
            Self::High(_) => RecordKind::High,
            Self::Low(_) => RecordKind::Low,
            Self::Compass(_) => RecordKind::Compass,
            Self::Meta(_) => RecordKind::Meta,
        }
    }

    /// Low 16 bits of the node's millisecond counter for this record.
    pub const fn timestamp_ms(&self) -> u16 {
        match self {
            Self::High(r) | Self::Low(r) => r.timestamp_ms,
            Self::Compass(r) => r.timestamp_ms,
            Self::Meta(r) => r.timestamp_ms,
        }
    }

    /// The same record with another timestamp.
    pub const fn with_timestamp(mut self, timestamp_ms: u16) -> Self {
        match &mut self {
            Self::High(r) | Self::Low(r) => r.timestamp_ms = timestamp_ms,
            Self::Compass(r) => r.timestamp_ms = timestamp_ms,
            Self::Meta(r) => r.timestamp_ms = timestamp_ms,
        }
        self
    }

    /// Length in bits, type included.
    pub const fn bit_len(&self) -> usize {
        self.kind().bit_len()
    }

    /// Checks that every field fits its width.
    pub fn validate(&self) -> Result<(), RecordError> {
        match self {
            Self::High(r) | Self::Low(r) => r.check(),
            Self::Compass(_) => Ok(()),
            Self::Meta(m) => m.meta.check(),
        }
    }

    /// Appends the record to a bit stream. Validate first.
    pub(crate) fn write(&self, w: &mut BitWriter<'_>) {
        let mut p = FieldPacker::default();
        p.push(self.kind() as u64, 2);
        match self {
            Self::High(r) | Self::Low(r) => r.pack(&mut p),
            Self::Compass(r) => r.pack(&mut p),
            Self::Meta(r) => r.pack(&mut p),
        }
        let (bits, nbits) = p.finish();
        w.write_left_aligned(bits, nbits);
    }

    /// Decodes a record from a left-aligned 128-bit window. Every bit pattern
    /// decodes to some record; the window must hold at least `bit_len` bits.
    #[inline]
    pub(crate) fn read(window: Window) -> Self {
        match RecordKind::from_code((window.hi >> 62) as u8) {
            RecordKind::High => Self::High(ImuRecord::read(window)),
            RecordKind::Low => Self::Low(ImuRecord::read(window)),
            RecordKind::Compass => Self::Compass(CompassRecord::read(window)),
            RecordKind::Meta => Self::Meta(MetaRecord::read(window)),
        }
    }

    /// Encodes the record alone, left-aligned and zero padded, into `out`
    /// (at least 10 bytes). Returns the number of bytes used. This is the
    /// form of the golden vectors.
    pub fn encode_standalone(&self, out: &mut [u8]) -> Result<usize, RecordError> {
        self.validate()?;
        let nbytes = self.bit_len().div_ceil(8);
        let out = &mut out[..nbytes];
        out.fill(0);
        let mut w = BitWriter::new(out, 0);
        self.write(&mut w);
        Ok(nbytes)
    }

    /// Decodes a record encoded by [`Record::encode_standalone`]; `None` if
    /// `bytes` is shorter than the record its type announces.
    pub fn decode_standalone(bytes: &[u8]) -> Option<Self> {
        let first = *bytes.first()?;
        let kind = RecordKind::from_code(first >> 6);
        if bytes.len() * 8 < kind.bit_len() {
            return None;
        }
        Some(Self::read(crate::bits::BitReader::new(bytes).peek128()))
    }
}
