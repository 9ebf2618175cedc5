//! inkine: from the recordings of wearable six-axis IMU nodes to joint angles,
//! joint forces and joint torques at 1 kHz.
//!
//! This root crate is the pipeline facade: it alone knows the order of the
//! stages (protocol → calib → fusion → store). Each stage lives in its own
//! crate under `crates/` and knows nothing of the stages after it.

pub use inkine_protocol as protocol;
