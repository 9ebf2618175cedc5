//! The virtual athlete (placeholder docs, expanded below).

pub mod body;
pub mod chain;
pub mod compass;
pub mod dynamics;
pub mod filter;
pub mod gesture;
pub mod log;
pub mod math;
pub mod profile;
pub mod scenario;
pub mod sensor;
pub mod skeleton;
pub mod truth;
