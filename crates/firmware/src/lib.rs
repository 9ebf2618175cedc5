//! The inkine node firmware core (thesis chapter 2): it samples the
//! sensors on the original timetable, logs protocol blocks to the SD card
//! and talks to the base station.
//!
//! `#![no_std]`, no heap, no floating point and no compare-and-swap atomics
//! (neither the AVR32 UC3B of the thesis node nor a Cortex-M0+ has them), so
//! it runs on an AVR32-class part; there is no Rust target for the UC3B
//! itself, so the RP2040 port (`crates/firmware/rp2040`) is the real-MCU
//! proof and [`host`] the simulated one.
//!
//! # Shape
//!
//! The firmware has two halves that share one [`Shared`] state:
//! - the **tick** ([`Sampler::tick`]), run by a 1 ms timer interrupt: the
//!   six high-range conversions, one low-range axis pair through the mux,
//!   one step of the compass transaction ([`schedule`]), records appended to
//!   the open log block, the 1 ms counter advanced;
//! - the **background** ([`Background::service`]), the main loop: radio
//!   frames in and out, block packing and card writes ([`logger`]), block
//!   requests and erases. It is preempted by the tick anywhere and takes the
//!   shared state only for short copies ([`SharedAccess`]), so a slow card
//!   never delays a sample; when the RAM ring is full, records are counted
//!   and the loss is logged as a `Meta::Loss` record.
//!
//! Drivers ([`drivers`]) are generic over embedded-hal 1.0 (`I2c`,
//! `OutputPin`, `InputPin`, `DelayNs`, and `SpiDevice` for the card with the
//! `sdmmc` feature) plus this crate's [`Adc`] trait (embedded-hal 1.0 has
//! none).

#![cfg_attr(not(any(test, feature = "std")), no_std)]

pub mod adc;
pub mod drivers;
#[cfg(feature = "host")]
pub mod host;
pub mod logger;
pub mod node;
pub mod radio;
pub mod sampler;
pub mod schedule;
#[cfg(feature = "sdmmc")]
pub mod sd;
pub mod shared;

pub use adc::{Adc, AdcInput, AnalogChannel, Axis, AxisSelect};
pub use logger::{BlockStore, LogQueue, Logged, PendingBlock, WriteStep, Writer};
pub use node::{Activity, Background};
pub use radio::{Radio, RxFrame};
pub use sampler::Sampler;
pub use schedule::{CompassStep, Schedule, SlotPlan};
pub use shared::{NodeConfig, Shared, SharedAccess, Stats};
