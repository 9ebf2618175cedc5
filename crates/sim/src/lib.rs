//! The virtual athlete (placeholder docs, expanded below).

pub mod body;
pub mod chain;
pub mod dynamics;
pub mod math;
pub mod profile;
