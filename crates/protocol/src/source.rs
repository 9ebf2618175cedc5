//! Where the streaming decoder's bytes come from: a window onto the image
//! at the decoder's position, at least as long as it asks for (shorter only
//! at the end of the image), and a consume that moves past bytes it has
//! dealt with. One block state machine ([`crate::LogDecoder`]) runs over
//! either source:
//!
//! - [`ReadSource`], over any [`std::io::Read`]: the image is copied in
//!   64 KiB chunks into the source's own buffer and decoded from there.
//! - [`BufSource`], over any [`std::io::BufRead`]: blocks are decoded
//!   straight out of the reader's own buffer (`fill_buf`), with no copy at
//!   all for `&[u8]` or `Cursor<Vec<u8>>`, and only the kernel's copy for a
//!   `BufReader<File>`. Only a block (or a magic scan) that straddles two
//!   `fill_buf` slices is copied, into a one-block carry.

use crate::block::BLOCK_LEN;
use std::io::{self, BufRead, Read};

/// Bytes the read source asks its reader for at a time.
const READ_CHUNK: usize = 64 * 1024;

pub(crate) mod sealed {
    use std::io;

    /// The window and consume every source provides; private, so that
    /// [`super::Source`] cannot be implemented outside the crate.
    pub trait Window {
        /// The bytes from the current position: at least `want` of them
        /// (`want` ≤ one block), fewer only at the end of the image. Until
        /// the next `consume`, repeated calls show the same bytes.
        fn window(&mut self, want: usize) -> io::Result<&[u8]>;

        /// Moves past `n` bytes, no more than the last window showed.
        fn consume(&mut self, n: usize);

        /// Bytes taken from the reader so far.
        fn bytes_read(&self) -> u64;
    }
}

/// A source of log image bytes for [`crate::LogDecoder`]: [`ReadSource`]
/// ([`crate::LogDecoder::new`]) or [`BufSource`]
/// ([`crate::LogDecoder::from_buf_read`]). Sealed.
pub trait Source: sealed::Window {}

/// Reads an image through [`std::io::Read`] in 64 KiB chunks into its own
/// buffer. [`crate::LogDecoder::new`] builds one.
pub struct ReadSource<R> {
    reader: R,
    buf: Vec<u8>,
    start: usize,
    end: usize,
    eof: bool,
    bytes_read: u64,
}

impl<R: Read> ReadSource<R> {
    pub(crate) fn new(reader: R) -> Self {
        Self {
            reader,
            buf: vec![0; READ_CHUNK + BLOCK_LEN],
            start: 0,
            end: 0,
            eof: false,
            bytes_read: 0,
        }
    }

    /// Tops the buffer up to at least one block, unless the reader is done.
    fn fill(&mut self) -> io::Result<()> {
        if self.end - self.start >= BLOCK_LEN || self.eof {
            return Ok(());
        }
        self.buf.copy_within(self.start..self.end, 0);
        self.end -= self.start;
        self.start = 0;
        while self.end < self.buf.len() {
            match self.reader.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    break;
                }
                Ok(n) => {
                    self.end += n;
                    self.bytes_read += n as u64;
                    if self.end - self.start >= BLOCK_LEN && self.end >= READ_CHUNK {
                        break;
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }
}

impl<R: Read> sealed::Window for ReadSource<R> {
    #[inline]
    fn window(&mut self, want: usize) -> io::Result<&[u8]> {
        debug_assert!(want <= BLOCK_LEN);
        self.fill()?;
        Ok(&self.buf[self.start..self.end])
    }

    #[inline]
    fn consume(&mut self, n: usize) {
        self.start += n;
    }

    fn bytes_read(&self) -> u64 {
        self.bytes_read
    }
}

impl<R: Read> Source for ReadSource<R> {}

/// Decodes straight out of a [`std::io::BufRead`]'s own buffer.
/// [`crate::LogDecoder::from_buf_read`] builds one.
///
/// The reader is consumed only past bytes the decoder is done with. When
/// the reader's slice holds less than the decoder wants, its bytes move
/// into the carry (they are consumed from the reader) and the window is
/// completed with a copy of the start of the next slice, which stays in
/// the reader until the decoder moves past it: then the carry empties and
/// decoding is back in the reader's buffer.
pub struct BufSource<B> {
    reader: B,
    /// `carry[start..taken]`: bytes consumed from the reader, not yet by the
    /// decoder; `carry[taken..end]`: a copy of the reader's next bytes.
    /// Empty (`start == taken`) while decoding in the reader's buffer.
    carry: Box<[u8; BLOCK_LEN]>,
    start: usize,
    taken: usize,
    end: usize,
    bytes_read: u64,
}

impl<B: BufRead> BufSource<B> {
    pub(crate) fn new(reader: B) -> Self {
        Self {
            reader,
            carry: Box::new([0; BLOCK_LEN]),
            start: 0,
            taken: 0,
            end: 0,
            bytes_read: 0,
        }
    }

    /// Moves the carry's unconsumed bytes to its front.
    fn compact(&mut self) {
        if self.start > 0 {
            self.carry.copy_within(self.start..self.taken, 0);
            self.taken -= self.start;
            self.start = 0;
        }
    }

    /// Builds a window of at least `want` bytes in the carry (fewer at the
    /// end of the image).
    #[inline(never)]
    fn fill_carry(&mut self, want: usize) -> io::Result<()> {
        self.compact();
        loop {
            let old = self.taken;
            if available(&mut self.reader)? == 0 {
                self.end = old;
                return Ok(());
            }
            let slice = self.reader.fill_buf()?;
            if old + slice.len() >= want {
                // the window completes with a copy of the next bytes, which
                // the reader keeps until the decoder moves past them
                let peek = slice.len().min(BLOCK_LEN - old);
                self.carry[old..old + peek].copy_from_slice(&slice[..peek]);
                self.end = old + peek;
                return Ok(());
            }
            // too short to complete the window: take all of it
            let n = slice.len();
            self.carry[old..old + n].copy_from_slice(slice);
            self.taken = old + n;
            self.reader.consume(n);
            self.bytes_read += n as u64;
        }
    }
}

/// How many bytes the reader's `fill_buf` offers, retried when interrupted
/// (0 at the end of the image). A following `fill_buf` returns them
/// without reading: the reader has them buffered.
#[inline(always)]
fn available<B: BufRead>(reader: &mut B) -> io::Result<usize> {
    loop {
        match reader.fill_buf() {
            Ok(slice) => return Ok(slice.len()),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
}

impl<B: BufRead> sealed::Window for BufSource<B> {
    #[inline]
    fn window(&mut self, want: usize) -> io::Result<&[u8]> {
        debug_assert!(want <= BLOCK_LEN);
        if self.start == self.taken {
            let len = available(&mut self.reader)?;
            if len == 0 {
                return Ok(&[]);
            }
            if len >= want {
                return self.reader.fill_buf();
            }
            // a short slice: the window moves into the carry
            self.start = 0;
            self.taken = 0;
            self.end = 0;
        }
        if self.end - self.start < want {
            self.fill_carry(want)?;
        }
        Ok(&self.carry[self.start..self.end])
    }

    #[inline]
    fn consume(&mut self, n: usize) {
        let old = self.taken - self.start;
        if n < old {
            // still inside the carry; its copy of the reader's next bytes
            // stays valid: the reader has not moved
            self.start += n;
            return;
        }
        // past the carry: the rest is in the reader
        self.start = 0;
        self.taken = 0;
        self.end = 0;
        let rest = n - old;
        if rest > 0 {
            self.reader.consume(rest);
            self.bytes_read += rest as u64;
        }
    }

    fn bytes_read(&self) -> u64 {
        self.bytes_read
    }
}

impl<B: BufRead> Source for BufSource<B> {}
