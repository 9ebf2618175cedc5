//! The frames and the quaternion convention of inkine, defined once.
//!
//! | thing | convention |
//! |---|---|
//! | world | right-handed, +y up, +x the athlete's left, +z forward (= magnetic north by default) |
//! | segment | parallel to the world in the anatomical neutral pose; y proximal, z anterior ([`world`]) |
//! | node | the sensor board's axes; gyro pitch/roll/yaw = node x/y/z |
//! | orientation | Hamilton unit quaternion, body-to-world (`v_world = q * v_body`), stored `[w, x, y, z]` ([`quat`]) |
//! | sign | q ≡ −q; [`canonical`] picks w ≥ 0, [`closest_sign`] the one nearest a reference |
//! | compass | HMC6343 heading/pitch/roll, chip forward = node +z, right = node −x, down = node −y ([`compass`]) |
//! | thesis angles | heading/attitude/bank of eqs. 4.27–4.29, `R_y·R_z·R_x` ([`thesis`]) |
//! | earth frames | y-up world, ENU, NED ([`earth`]) |
//! | units | SI, radians; tenths of a degree only at the compass boundary |
//!
//! This is its own crate rather than a module of `inkine-fusion` because calibration,
//! which sits below fusion in the data flow, converts compass readings and aligns nodes
//! to segments with it; fusion re-exports it as `inkine_fusion::frames`. The simulator
//! keeps its own, independent maths on purpose, so that tests against it check these
//! conventions rather than assume them.
//!
//! Host maths in `f64`; nalgebra's [`nalgebra::UnitQuaternion`] is the orientation type.

pub mod compass;
pub mod earth;
mod error;
pub mod quat;
pub mod thesis;
pub mod world;

pub use compass::{CompassFrame, HeadingPitchRoll};
pub use earth::EarthFrame;
pub use error::FrameError;
pub use quat::{
    ORTHOGONALITY_TOLERANCE, Orientation, UNIT_NORM_TOLERANCE, angle_between, canonical,
    closest_sign, from_rotation_matrix, from_rotation_vector, from_wxyz, rotation_matrix,
    to_rotation_vector, to_wxyz,
};
pub use thesis::HeadingAttitudeBank;

/// The nalgebra version this crate's types come from, re-exported so that users name
/// the same `UnitQuaternion` and `Vector3`.
pub use nalgebra;
