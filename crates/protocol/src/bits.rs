//! MSB-first bit packing: the one place that knows how records sit in a block
//! payload. Writers and readers work on caller-provided byte slices, so the
//! firmware needs no allocation.

/// Appends fields of up to 64 bits, most significant bit first.
pub(crate) struct BitWriter<'a> {
    buf: &'a mut [u8],
    bit_pos: usize,
}

impl<'a> BitWriter<'a> {
    /// A writer that starts at bit `bit_pos` of `buf`; bits past it must be zero.
    pub(crate) fn new(buf: &'a mut [u8], bit_pos: usize) -> Self {
        Self { buf, bit_pos }
    }

    pub(crate) fn bit_pos(&self) -> usize {
        self.bit_pos
    }

    /// Writes the first `nbits` of a left-aligned field. The caller checks
    /// capacity first. Whole bytes at a time: the firmware calls this for
    /// every record, 1400 times a second.
    pub(crate) fn write_left_aligned(&mut self, bits: u128, nbits: u32) {
        debug_assert!(nbits <= 120);
        debug_assert!(self.bit_pos + nbits as usize <= self.buf.len() * 8);
        let shift = (self.bit_pos % 8) as u32;
        let first = self.bit_pos / 8;
        let nbytes = (shift + nbits).div_ceil(8) as usize;
        let bytes = (bits >> shift).to_be_bytes();
        self.buf[first] |= bytes[0];
        self.buf[first + 1..first + nbytes].copy_from_slice(&bytes[1..nbytes]);
        self.bit_pos += nbits as usize;
    }
}

#[inline(always)]
fn be_u64(bytes: &[u8]) -> u64 {
    let mut word = [0u8; 8];
    word.copy_from_slice(&bytes[..8]);
    u64::from_be_bytes(word)
}

/// Packs fields MSB first into a left-aligned 128-bit word.
#[derive(Default)]
pub(crate) struct FieldPacker {
    bits: u128,
    len: u32,
}

impl FieldPacker {
    /// Appends the low `nbits` of `value`.
    #[inline]
    pub(crate) fn push(&mut self, value: u64, nbits: u32) {
        let masked = u128::from(value) & ((1u128 << nbits) - 1);
        self.bits |= masked << (128 - self.len - nbits);
        self.len += nbits;
    }

    pub(crate) fn finish(self) -> (u128, u32) {
        (self.bits, self.len)
    }
}

/// Reads fields of up to 64 bits, most significant bit first. Reading past
/// the end yields zero bits; callers bound their reads by [`BitReader::remaining`].
pub(crate) struct BitReader<'a> {
    buf: &'a [u8],
    bit_pos: usize,
}

impl<'a> BitReader<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Self { buf, bit_pos: 0 }
    }

    /// A reader from bit `start_bit` of `buf`. A window may extend past the
    /// field being read (into a block's CRC, say): the caller ignores those
    /// bits, which saves a bounds fallback on all but the last records.
    pub(crate) fn window(buf: &'a [u8], start_bit: usize) -> Self {
        Self {
            buf,
            bit_pos: start_bit,
        }
    }

    /// The next 128 bits from the current position, left-aligned. One wide
    /// load per record keeps the decoder near memory speed.
    #[inline]
    pub(crate) fn peek128(&self) -> Window {
        let byte = self.bit_pos / 8;
        let shift = (self.bit_pos % 8) as u32;
        let (hi, lo) = match self.buf.get(byte..byte + 16) {
            Some(src) => (be_u64(&src[..8]), be_u64(&src[8..])),
            None => self.tail_words(byte),
        };
        // shift < 8: the bits moving from lo to hi, without a shift by 64
        Window {
            hi: (hi << shift) | ((lo >> 1) >> (63 - shift)),
            lo: lo << shift,
        }
    }

    /// The last bytes of the buffer, zero padded to two words.
    #[cold]
    fn tail_words(&self, byte: usize) -> (u64, u64) {
        let mut bytes = [0u8; 16];
        if let Some(src) = self.buf.get(byte..) {
            bytes[..src.len()].copy_from_slice(src);
        }
        (be_u64(&bytes[..8]), be_u64(&bytes[8..]))
    }
}

/// 128 bits of a bit stream, left-aligned, as two words (u128 shifts cost
/// more than two u64 ones on every target we build for).
#[derive(Clone, Copy)]
pub(crate) struct Window {
    pub(crate) hi: u64,
    pub(crate) lo: u64,
}

impl Window {
    /// `nbits` (1..=64) starting `offset` bits in; constant arguments fold
    /// to a shift or two.
    #[inline(always)]
    pub(crate) fn field(self, offset: u32, nbits: u32) -> u64 {
        if offset + nbits <= 64 {
            (self.hi << offset) >> (64 - nbits)
        } else if offset >= 64 {
            (self.lo << (offset - 64)) >> (64 - nbits)
        } else {
            let lo_bits = nbits - (64 - offset);
            (((self.hi << offset) >> offset) << lo_bits) | (self.lo >> (64 - lo_bits))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_msb_first_across_bytes() {
        let mut buf = [0u8; 4];
        let mut p = FieldPacker::default();
        p.push(0b10, 2);
        p.push(0x3FF, 10);
        p.push(0x5, 4);
        let (bits, n) = p.finish();
        let mut w = BitWriter::new(&mut buf, 0);
        w.write_left_aligned(bits, n);
        assert_eq!(w.bit_pos(), 16);
        assert_eq!(buf, [0b1011_1111, 0b1111_0101, 0, 0]);
    }

    #[test]
    fn reader_sees_what_writer_wrote() {
        let mut buf = [0u8; 20];
        let mut w = BitWriter::new(&mut buf, 0);
        let mut p = FieldPacker::default();
        p.push(1, 3);
        p.push(0xDEAD_BEEF_CAFE, 48);
        let (bits, n) = p.finish();
        w.write_left_aligned(bits, n);
        let win = BitReader::new(&buf).peek128();
        assert_eq!(win.field(0, 3), 1);
        assert_eq!(win.field(3, 48), 0xDEAD_BEEF_CAFE);
        let win = BitReader::window(&buf, 5).peek128();
        assert_eq!(win.field(0, 46), 0xDEAD_BEEF_CAFE & ((1 << 46) - 1));
        // fields that straddle the two words of the window
        let w = Window {
            hi: 0x0123_4567_89AB_CDEF,
            lo: 0xFEDC_BA98_7654_3210,
        };
        assert_eq!(w.field(56, 16), 0xEFFE);
        assert_eq!(w.field(62, 16), 0xFFB7); // 11 + 1111 1110 1101 11
        assert_eq!(w.field(64, 8), 0xFE);
    }
}
