//! The `inkine` pipeline commands as a library: `import`, `calibrate`,
//! `fuse` and `stats` are functions on an open [`inkine_store::Store`], so
//! the binary and the day-scale benchmark (`benches/day.rs`) run the same
//! code.
//!
//! The binary (`src/main.rs`) declares every command module itself; this
//! library holds the pipeline's modules and what they use. A module added
//! here must only reach modules that are here too.

pub mod args;
pub mod calibrate;
pub mod export;
pub mod fuse;
pub mod import;
pub mod output;
pub mod people;
pub mod simulate;
pub mod stats;
