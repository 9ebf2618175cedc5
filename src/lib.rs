//! inkine: from the recordings of wearable six-axis IMU nodes to joint angles,
//! joint forces and joint torques at 1 kHz.
//!
//! This root crate is the pipeline facade: it alone knows the order of the
//! stages (protocol → calib → fusion; the store and the CLI sit on top). Each
//! stage lives in its own crate under `crates/`, re-exported here, and knows
//! nothing of the stages after it. [`session`] joins them: a session's cards,
//! decoded, calibrated and put on the base station's clock for fusion;
//! [`pipeline`] runs the rest: framing, orientation and joint loads.

pub use inkine_calib as calib;
pub use inkine_frames as frames;
pub use inkine_fusion as fusion;
pub use inkine_protocol as protocol;

pub mod pipeline;
pub mod session;

pub use pipeline::{
    Athlete, FusedGesture, PipelineError, PipelineSettings, SessionFusion, fuse_session,
};
pub use session::{AlignedStream, DecodedSession, SessionError, aligned_streams, decode_cards};
