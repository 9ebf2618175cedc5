//! Arbitrary bytes as a radio frame: an error or a frame that re-encodes to
//! the same bytes, never a panic.
#![no_main]

use inkine_protocol::{Frame, MAX_FRAME_LEN};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(frame) = Frame::decode(data) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = frame.encode(&mut buf);
        assert_eq!(&buf[..n], data);
    }
});
