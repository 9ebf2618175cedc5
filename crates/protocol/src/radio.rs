//! Radio frames of the base-station link.
//!
//! Each frame fits the nRF2401A's ShockBurst payload: 256 bits less a 40-bit
//! address and a 16-bit CRC leaves 25 bytes, which an nRF24L01+ also carries
//! in its compatible mode. A frame is `kind: u8`, a fixed body for that kind
//! (big-endian fields), then a CRC-16/CCITT-FALSE over kind and body. The
//! radio's own CRC guards the air; ours guards everything between the radio
//! and the code, and makes a bad frame an error rather than a command.

use crate::block::BLOCK_LEN;
use crate::record::EventKind;
use core::fmt;

/// The largest frame in bytes.
pub const MAX_FRAME_LEN: usize = 25;
/// Data bytes carried by one [`Frame::BlockChunk`].
pub const CHUNK_LEN: usize = 16;
/// Chunks that make up one 512-byte block.
pub const CHUNKS_PER_BLOCK: u8 = (BLOCK_LEN / CHUNK_LEN) as u8;
/// Node address that every node obeys.
pub const BROADCAST: u8 = 0xFF;

/// A command from the base station to a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Command {
    /// Start sampling and logging.
    StartSampling,
    /// Stop sampling; the open block is flushed.
    StopSampling,
    /// Change one setting (see [`crate::ConfigKey`]).
    Reconfigure {
        /// The setting, a [`crate::ConfigKey`] code.
        key: u16,
        /// Its new value.
        value: u32,
    },
    /// Erase the log and restart block numbering at 0.
    EraseLog,
    /// Send one logged block back in [`CHUNKS_PER_BLOCK`] chunks.
    RequestBlock {
        /// The block's sequence number.
        sequence: u32,
    },
    /// Mark an event in the log.
    MarkEvent {
        /// What happened.
        event: EventKind,
        /// Event argument.
        value: u32,
    },
}

/// How a node answered a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AckStatus {
    /// Done.
    Ok,
    /// Not allowed now (e.g. erase while sampling).
    Rejected,
    /// Try again later (e.g. a block transfer is already running).
    Busy,
    /// The requested block does not exist.
    NotFound,
}

impl AckStatus {
    const fn code(self) -> u8 {
        match self {
            Self::Ok => 0,
            Self::Rejected => 1,
            Self::Busy => 2,
            Self::NotFound => 3,
        }
    }

    const fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            0 => Self::Ok,
            1 => Self::Rejected,
            2 => Self::Busy,
            3 => Self::NotFound,
            _ => return None,
        })
    }
}

/// A node's state, as it reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct NodeStatus {
    /// The reporting node.
    pub node: u8,
    /// Whether it is sampling.
    pub sampling: bool,
    /// Its 32-bit millisecond counter.
    pub node_time_ms: u32,
    /// Blocks written to the card since the last erase.
    pub blocks_written: u32,
    /// Records lost since the last erase (also logged as meta records).
    pub records_lost: u32,
    /// Battery voltage in mV.
    pub battery_mv: u16,
}

/// Every frame on the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Frame {
    /// The base station's 200 Hz time beacon.
    Beacon {
        /// Base-station millisecond clock.
        base_time_ms: u32,
        /// Beacon sequence number.
        seq: u16,
    },
    /// A command to one node or to all ([`BROADCAST`]).
    Command {
        /// Addressed node.
        target: u8,
        /// Sequence number the node echoes in its [`Frame::Ack`].
        cmd_seq: u8,
        /// What to do.
        command: Command,
    },
    /// A node acknowledges a command.
    Ack {
        /// The answering node.
        node: u8,
        /// The command's sequence number.
        cmd_seq: u8,
        /// Outcome.
        status: AckStatus,
    },
    /// A node reports its state.
    Status(NodeStatus),
    /// One of the [`CHUNKS_PER_BLOCK`] pieces of a requested block.
    BlockChunk {
        /// The sending node.
        node: u8,
        /// The block's sequence number.
        sequence: u32,
        /// Chunk index, 0..[`CHUNKS_PER_BLOCK`].
        chunk: u8,
        /// Block bytes `chunk * CHUNK_LEN ..`.
        data: [u8; CHUNK_LEN],
    },
}

/// Why bytes are not a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FrameError {
    /// No bytes at all.
    Empty,
    /// A kind byte this version does not know.
    UnknownKind(u8),
    /// The length does not match the kind.
    BadLength {
        /// The kind byte.
        kind: u8,
        /// Bytes the kind needs.
        expected: usize,
        /// Bytes received.
        got: usize,
    },
    /// The checksum does not match.
    BadChecksum,
    /// A field holds a value outside its range.
    BadField(&'static str),
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => f.write_str("empty frame"),
            Self::UnknownKind(k) => write!(f, "unknown frame kind 0x{k:02x}"),
            Self::BadLength {
                kind,
                expected,
                got,
            } => {
                write!(
                    f,
                    "frame kind 0x{kind:02x} needs {expected} bytes, got {got}"
                )
            }
            Self::BadChecksum => f.write_str("frame checksum mismatch"),
            Self::BadField(name) => write!(f, "frame field {name} out of range"),
        }
    }
}

impl core::error::Error for FrameError {}

mod kind {
    pub const BEACON: u8 = 0x01;
    pub const START: u8 = 0x10;
    pub const STOP: u8 = 0x11;
    pub const RECONFIGURE: u8 = 0x12;
    pub const ERASE: u8 = 0x13;
    pub const REQUEST_BLOCK: u8 = 0x14;
    pub const MARK_EVENT: u8 = 0x15;
    pub const ACK: u8 = 0x20;
    pub const STATUS: u8 = 0x21;
    pub const BLOCK_CHUNK: u8 = 0x22;
}

/// Body length (without kind byte and CRC) for each kind.
const fn body_len(k: u8) -> Option<usize> {
    Some(match k {
        kind::BEACON => 6,
        kind::START | kind::STOP | kind::ERASE => 2,
        kind::RECONFIGURE | kind::MARK_EVENT => 8,
        kind::REQUEST_BLOCK => 6,
        kind::ACK => 3,
        kind::STATUS => 16,
        kind::BLOCK_CHUNK => 6 + CHUNK_LEN,
        _ => return None,
    })
}

/// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF), bitwise: frames are short
/// and a table would cost the firmware 512 bytes of flash.
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

struct Out<'a> {
    buf: &'a mut [u8; MAX_FRAME_LEN],
    len: usize,
}

impl Out<'_> {
    fn put(&mut self, bytes: &[u8]) {
        self.buf[self.len..self.len + bytes.len()].copy_from_slice(bytes);
        self.len += bytes.len();
    }
}

struct In<'a> {
    bytes: &'a [u8],
}

impl In<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        out.copy_from_slice(&self.bytes[..N]);
        self.bytes = &self.bytes[N..];
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_be_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_be_bytes(self.take())
    }
}

impl Frame {
    fn kind_byte(&self) -> u8 {
        match self {
            Self::Beacon { .. } => kind::BEACON,
            Self::Command { command, .. } => match command {
                Command::StartSampling => kind::START,
                Command::StopSampling => kind::STOP,
                Command::Reconfigure { .. } => kind::RECONFIGURE,
                Command::EraseLog => kind::ERASE,
                Command::RequestBlock { .. } => kind::REQUEST_BLOCK,
                Command::MarkEvent { .. } => kind::MARK_EVENT,
            },
            Self::Ack { .. } => kind::ACK,
            Self::Status(_) => kind::STATUS,
            Self::BlockChunk { .. } => kind::BLOCK_CHUNK,
        }
    }

    /// Encodes the frame into `buf`; returns its length in bytes.
    pub fn encode(&self, buf: &mut [u8; MAX_FRAME_LEN]) -> usize {
        let mut o = Out { buf, len: 0 };
        o.put(&[self.kind_byte()]);
        match *self {
            Self::Beacon { base_time_ms, seq } => {
                o.put(&base_time_ms.to_be_bytes());
                o.put(&seq.to_be_bytes());
            }
            Self::Command {
                target,
                cmd_seq,
                command,
            } => {
                o.put(&[target, cmd_seq]);
                match command {
                    Command::StartSampling | Command::StopSampling | Command::EraseLog => {}
                    Command::Reconfigure { key, value } => {
                        o.put(&key.to_be_bytes());
                        o.put(&value.to_be_bytes());
                    }
                    Command::RequestBlock { sequence } => o.put(&sequence.to_be_bytes()),
                    Command::MarkEvent { event, value } => {
                        o.put(&event.code().to_be_bytes());
                        o.put(&value.to_be_bytes());
                    }
                }
            }
            Self::Ack {
                node,
                cmd_seq,
                status,
            } => o.put(&[node, cmd_seq, status.code()]),
            Self::Status(s) => {
                o.put(&[s.node, u8::from(s.sampling)]);
                o.put(&s.node_time_ms.to_be_bytes());
                o.put(&s.blocks_written.to_be_bytes());
                o.put(&s.records_lost.to_be_bytes());
                o.put(&s.battery_mv.to_be_bytes());
            }
            Self::BlockChunk {
                node,
                sequence,
                chunk,
                data,
            } => {
                o.put(&[node]);
                o.put(&sequence.to_be_bytes());
                o.put(&[chunk]);
                o.put(&data);
            }
        }
        let crc = crc16(&o.buf[..o.len]);
        o.put(&crc.to_be_bytes());
        o.len
    }

    /// Decodes one frame. Any byte string gives a frame or an error, never a panic.
    pub fn decode(bytes: &[u8]) -> Result<Self, FrameError> {
        let (&k, _) = bytes.split_first().ok_or(FrameError::Empty)?;
        let body = body_len(k).ok_or(FrameError::UnknownKind(k))?;
        let expected = 1 + body + 2;
        if bytes.len() != expected {
            return Err(FrameError::BadLength {
                kind: k,
                expected,
                got: bytes.len(),
            });
        }
        let (covered, crc) = bytes.split_at(1 + body);
        if crc16(covered) != u16::from_be_bytes([crc[0], crc[1]]) {
            return Err(FrameError::BadChecksum);
        }
        let mut i = In {
            bytes: &covered[1..],
        };
        Ok(match k {
            kind::BEACON => Self::Beacon {
                base_time_ms: i.u32(),
                seq: i.u16(),
            },
            kind::ACK => {
                let node = i.u8();
                let cmd_seq = i.u8();
                let status =
                    AckStatus::from_code(i.u8()).ok_or(FrameError::BadField("ack status"))?;
                Self::Ack {
                    node,
                    cmd_seq,
                    status,
                }
            }
            kind::STATUS => {
                let node = i.u8();
                let sampling = match i.u8() {
                    0 => false,
                    1 => true,
                    _ => return Err(FrameError::BadField("status sampling flag")),
                };
                Self::Status(NodeStatus {
                    node,
                    sampling,
                    node_time_ms: i.u32(),
                    blocks_written: i.u32(),
                    records_lost: i.u32(),
                    battery_mv: i.u16(),
                })
            }
            kind::BLOCK_CHUNK => {
                let node = i.u8();
                let sequence = i.u32();
                let chunk = i.u8();
                if chunk >= CHUNKS_PER_BLOCK {
                    return Err(FrameError::BadField("block chunk index"));
                }
                Self::BlockChunk {
                    node,
                    sequence,
                    chunk,
                    data: i.take(),
                }
            }
            _ => {
                let target = i.u8();
                let cmd_seq = i.u8();
                let command = match k {
                    kind::START => Command::StartSampling,
                    kind::STOP => Command::StopSampling,
                    kind::ERASE => Command::EraseLog,
                    kind::RECONFIGURE => Command::Reconfigure {
                        key: i.u16(),
                        value: i.u32(),
                    },
                    kind::REQUEST_BLOCK => Command::RequestBlock { sequence: i.u32() },
                    _ => Command::MarkEvent {
                        event: EventKind::from_code(i.u16()),
                        value: i.u32(),
                    },
                };
                Self::Command {
                    target,
                    cmd_seq,
                    command,
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc16_check_value() {
        // The catalogue check value of CRC-16/CCITT-FALSE.
        assert_eq!(crc16(b"123456789"), 0x29B1);
    }

    #[test]
    fn every_kind_fits_shockburst() {
        for k in 0..=255u8 {
            if let Some(body) = body_len(k) {
                assert!(1 + body + 2 <= MAX_FRAME_LEN, "kind {k:#x}");
            }
        }
    }

    #[test]
    fn bad_frames_are_errors() {
        assert_eq!(Frame::decode(&[]), Err(FrameError::Empty));
        assert_eq!(
            Frame::decode(&[0x99, 0, 0]),
            Err(FrameError::UnknownKind(0x99))
        );
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = Frame::Beacon {
            base_time_ms: 5,
            seq: 1,
        }
        .encode(&mut buf);
        assert!(matches!(
            Frame::decode(&buf[..n - 1]),
            Err(FrameError::BadLength { .. })
        ));
        buf[2] ^= 1;
        assert_eq!(Frame::decode(&buf[..n]), Err(FrameError::BadChecksum));
    }
}
