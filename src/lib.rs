//! inkine: from the recordings of wearable six-axis IMU nodes to joint angles,
//! joint forces and joint torques at 1 kHz.
//!
//! This root crate is the facade: each stage lives in its own crate under
//! `crates/`, re-exported here, and knows nothing of the stages after it.
//! [`pipeline`] alone knows their order: a session's cards through decoding,
//! calibration, fusion and statistics, with the store as input and output
//! (what the `inkine` command line runs), or without the database
//! ([`decode_cards`], [`fuse_session`]).

pub use inkine_calib as calib;
pub use inkine_frames as frames;
pub use inkine_fusion as fusion;
pub use inkine_pipeline as pipeline;
pub use inkine_protocol as protocol;
pub use inkine_store as store;

pub use inkine_pipeline::{
    AlignedStream, Athlete, DecodedSession, MemoryError, MemoryGesture, PipelineSettings,
    SessionError, SessionFusion, aligned_streams, decode_cards, fuse_session,
};
