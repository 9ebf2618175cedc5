//! Kinetics at 1 kHz: per-segment pre-solver forces and torques, per-joint reaction
//! forces and net moments by Newton–Euler over the distal chain, segment momenta, in
//! world and in the proximal and distal segment frames; and the direct Newton–Euler
//! path that computes the same loads from the filtered orientations without the engine.

pub mod calibrated;
pub mod direct;
pub mod grid;
pub mod held;
pub mod input;
pub mod newton_euler;
pub mod series;

pub use held::{Ball, Carried};
pub use input::{GestureInput, InputError, NodeStream, SegmentMotion, transfer_to_com};
pub use newton_euler::{HeldState, JointLoad, joint_loads};
pub use series::{FusionMode, FusionOutput, JointSeries, Recorded, SegmentSeries, SeriesRecorder};
