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

    /// Writes the low `nbits` of `value`. The caller checks capacity first.
    pub(crate) fn write(&mut self, value: u64, nbits: u32) {
        debug_assert!(nbits <= 64);
        debug_assert!(self.bit_pos + nbits as usize <= self.buf.len() * 8);
        let mut remaining = nbits;
        while remaining > 0 {
            let byte = self.bit_pos / 8;
            let used = (self.bit_pos % 8) as u32;
            let free = 8 - used;
            let take = free.min(remaining);
            let shift = remaining - take;
            let chunk = ((value >> shift) & ((1u64 << take) - 1)) as u8;
            self.buf[byte] |= chunk << (free - take);
            self.bit_pos += take as usize;
            remaining -= take;
        }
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

    pub(crate) fn remaining(&self) -> usize {
        (self.buf.len() * 8).saturating_sub(self.bit_pos)
    }

    /// The next 128 bits from the current position, left-aligned. One wide
    /// load per record keeps the decoder near memory speed.
    #[inline]
    pub(crate) fn peek128(&self) -> u128 {
        let byte = self.bit_pos / 8;
        let shift = (self.bit_pos % 8) as u32;
        let mut window = [0u8; 16];
        if let Some(src) = self.buf.get(byte..byte + 16) {
            window.copy_from_slice(src);
        } else if let Some(src) = self.buf.get(byte..) {
            window[..src.len()].copy_from_slice(src);
        }
        u128::from_be_bytes(window) << shift
    }

    #[inline]
    pub(crate) fn advance(&mut self, nbits: usize) {
        self.bit_pos += nbits;
    }
}

/// Extracts `nbits` starting `offset` bits into a left-aligned window.
#[inline]
pub(crate) fn field(window: u128, offset: u32, nbits: u32) -> u64 {
    ((window << offset) >> (128 - nbits)) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_msb_first_across_bytes() {
        let mut buf = [0u8; 4];
        let mut w = BitWriter::new(&mut buf, 0);
        w.write(0b10, 2);
        w.write(0x3FF, 10);
        w.write(0x5, 4);
        assert_eq!(w.bit_pos(), 16);
        assert_eq!(buf, [0b1011_1111, 0b1111_0101, 0, 0]);
    }

    #[test]
    fn reader_sees_what_writer_wrote() {
        let mut buf = [0u8; 20];
        let mut w = BitWriter::new(&mut buf, 0);
        w.write(1, 3);
        w.write(0xDEAD_BEEF_CAFE, 48);
        let mut r = BitReader::new(&buf);
        let win = r.peek128();
        assert_eq!(field(win, 0, 3), 1);
        assert_eq!(field(win, 3, 48), 0xDEAD_BEEF_CAFE);
        r.advance(51);
        assert_eq!(r.remaining(), 160 - 51);
    }
}
