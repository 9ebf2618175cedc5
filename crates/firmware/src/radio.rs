//! The radio interface the node core talks through, and the padding rule
//! for fixed-width ShockBurst payloads.
//!
//! A ShockBurst radio carries a fixed payload width, so frames shorter than
//! [`MAX_FRAME_LEN`] travel zero padded; [`frame_len`] recovers the length
//! from the frame's kind byte.

use inkine_protocol::{Frame, FrameError, MAX_FRAME_LEN};

/// A received payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RxFrame {
    /// Bytes written into the caller's buffer (padding included).
    pub len: usize,
    /// The node's 1 ms counter when the packet arrived, if the port latched
    /// it (e.g. on the data-ready edge); otherwise the core uses the time it
    /// polled.
    pub node_time_ms: Option<u32>,
}

/// A packet radio: non-blocking receive, blocking transmit of one payload.
pub trait Radio {
    /// Link or pin error.
    type Error;

    /// Copies one received payload into `buf`, if one is waiting.
    fn receive(&mut self, buf: &mut [u8; MAX_FRAME_LEN]) -> Result<Option<RxFrame>, Self::Error>;

    /// Sends one payload (at most [`MAX_FRAME_LEN`] bytes) and returns to
    /// receiving.
    fn transmit(&mut self, payload: &[u8]) -> Result<(), Self::Error>;
}

/// Decodes a possibly zero-padded payload.
pub fn decode_padded(payload: &[u8]) -> Result<Frame, FrameError> {
    match Frame::decode(payload) {
        Err(FrameError::BadLength { expected, got, .. }) if expected < got => {
            Frame::decode(&payload[..expected])
        }
        other => other,
    }
}

/// The exact length of the frame at the start of a padded payload, if its
/// kind is known.
pub fn frame_len(payload: &[u8]) -> Option<usize> {
    match Frame::decode(payload) {
        Ok(_) => Some(payload.len()),
        Err(FrameError::BadLength { expected, .. }) => Some(expected),
        Err(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_frames_decode() {
        let f = Frame::Beacon {
            base_time_ms: 123_456,
            seq: 7,
        };
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = f.encode(&mut buf);
        assert_eq!(n, 9);
        assert_eq!(frame_len(&buf), Some(9));
        assert_eq!(decode_padded(&buf), Ok(f));
        buf[3] ^= 1;
        assert_eq!(decode_padded(&buf), Err(FrameError::BadChecksum));
        assert!(decode_padded(&[0x99; 25]).is_err());
    }
}
