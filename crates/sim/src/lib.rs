//! The virtual athlete (placeholder docs, expanded below).

pub mod body;
pub mod chain;
pub mod dynamics;
pub mod filter;
pub mod gesture;
pub mod math;
pub mod profile;
pub mod skeleton;
pub mod truth;
