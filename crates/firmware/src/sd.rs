//! The log's block area on an SD card, through embedded-sdmmc's
//! `BlockDevice` (its `SdCard` drives the card over an embedded-hal
//! `SpiDevice`); the FAT layer is not used (see [`crate::logger`] for why).
//!
//! The area starts at sector [`LOG_AREA_START`] (1 MiB in), leaving room for
//! an MBR whose single partition of type 0xDA ("non-filesystem data") covers
//! the area, so a desktop OS shows the card without offering to format it;
//! `dd skip=2048` of the card is the host port's image.

use crate::logger::BlockStore;
use embedded_sdmmc::{Block, BlockDevice, BlockIdx};
use inkine_protocol::BLOCK_LEN;

/// First sector of the log area.
pub const LOG_AREA_START: u32 = 2048;

/// The log area of a block device.
pub struct SdArea<D> {
    dev: D,
    first: u32,
    capacity: u32,
}

impl<D: BlockDevice> SdArea<D> {
    /// `capacity` sectors from `first`.
    pub fn new(dev: D, first: u32, capacity: u32) -> Self {
        Self {
            dev,
            first,
            capacity,
        }
    }

    /// Everything from [`LOG_AREA_START`] to the end of the card (this is
    /// where an SD card is initialised, so errors surface here).
    pub fn whole_card(dev: D) -> Result<Self, D::Error> {
        let n = dev.num_blocks()?.0;
        Ok(Self::new(
            dev,
            LOG_AREA_START,
            n.saturating_sub(LOG_AREA_START),
        ))
    }

    /// Gives the device back.
    pub fn release(self) -> D {
        self.dev
    }
}

/// A card error, or a sector outside the area.
#[derive(Debug)]
pub enum SdError<E> {
    /// The device failed.
    Device(E),
    /// Beyond the log area.
    OutOfRange,
}

impl<D: BlockDevice> BlockStore for SdArea<D> {
    type Error = SdError<D::Error>;

    fn capacity_blocks(&self) -> u32 {
        self.capacity
    }

    fn write_block(&mut self, index: u32, block: &[u8; BLOCK_LEN]) -> Result<(), Self::Error> {
        if index >= self.capacity {
            return Err(SdError::OutOfRange);
        }
        let mut b = Block::new();
        b.contents.copy_from_slice(block);
        self.dev
            .write(core::slice::from_ref(&b), BlockIdx(self.first + index))
            .map_err(SdError::Device)
    }

    fn read_block(&mut self, index: u32, block: &mut [u8; BLOCK_LEN]) -> Result<(), Self::Error> {
        if index >= self.capacity {
            return Err(SdError::OutOfRange);
        }
        let mut b = [Block::new()];
        self.dev
            .read(&mut b, BlockIdx(self.first + index))
            .map_err(SdError::Device)?;
        block.copy_from_slice(&b[0].contents);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logger::{LogQueue, WriteStep, Writer};
    use core::cell::RefCell;
    use embedded_sdmmc::BlockCount;
    use inkine_protocol::{ImuRecord, Record, decode_all};

    #[derive(Debug)]
    struct E;
    impl core::fmt::Display for E {
        fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            f.write_str("ram card error")
        }
    }
    impl core::error::Error for E {}

    struct RamCard(RefCell<Vec<Block>>);
    impl BlockDevice for RamCard {
        type Error = E;
        fn read(&self, blocks: &mut [Block], start: BlockIdx) -> Result<(), E> {
            for (i, b) in blocks.iter_mut().enumerate() {
                *b = self.0.borrow().get(start.0 as usize + i).ok_or(E)?.clone();
            }
            Ok(())
        }
        fn write(&self, blocks: &[Block], start: BlockIdx) -> Result<(), E> {
            for (i, b) in blocks.iter().enumerate() {
                *self.0.borrow_mut().get_mut(start.0 as usize + i).ok_or(E)? = b.clone();
            }
            Ok(())
        }
        fn num_blocks(&self) -> Result<BlockCount, E> {
            Ok(BlockCount(self.0.borrow().len() as u32))
        }
    }

    #[test]
    fn the_log_lands_after_the_reserved_start_and_reads_back() {
        let card = RamCard(RefCell::new(vec![Block::new(); 2048 + 16]));
        let area = SdArea::whole_card(card).unwrap();
        assert_eq!(area.capacity_blocks(), 16);
        let mut q = LogQueue::<2>::new(0);
        let mut w = Writer::new(area, 0);
        for t in 0..120u16 {
            q.push(
                Record::High(ImuRecord {
                    timestamp_ms: t,
                    ..Default::default()
                }),
                2,
                u32::from(t),
            );
            w.step(|o| q.take(o));
        }
        q.flush();
        while w.step(|o| q.take(o)) != WriteStep::Idle {}
        let mut back = [0u8; BLOCK_LEN];
        w.read(1, &mut back).unwrap();
        let card = w.release().release();
        let sectors = card.0.borrow();
        assert!(sectors[..2048].iter().all(|b| b.contents == [0; 512]));
        assert_eq!(back, sectors[2049].contents);
        let image: Vec<u8> = sectors[2048..].iter().flat_map(|b| b.contents).collect();
        let (recs, _) = decode_all(&image[..]).unwrap();
        assert_eq!(recs.len(), 120);
        let mut area = SdArea::new(RamCard(RefCell::new(vec![])), 0, 0);
        assert!(matches!(
            area.write_block(0, &back),
            Err(SdError::OutOfRange)
        ));
    }
}
