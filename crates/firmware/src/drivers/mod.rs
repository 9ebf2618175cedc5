//! Drivers for the node's parts, generic over embedded-hal 1.0.

pub mod hmc6343;
pub mod mux;
pub mod nrf2401a;
