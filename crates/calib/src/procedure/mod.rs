//! The calibration procedures: each is a function from recordings (the
//! counts of a run or pose, with its known reference) to a fit with
//! residuals and a quality verdict, or a [`crate::FitError`] that says what
//! is wrong with the input.
//!
//! | file | procedure | thesis |
//! |---|---|---|
//! | [`gyro_rate`] | gyroscope lines from turntable and drill runs | 2.3.2, 2.3.6 |
//! | [`acc_static`] | low-range accelerometer lines from ±1 g, 0 g (±45°) poses | 2.3.5 |
//! | [`acc_centripetal`] | high-range accelerometer lines from drill runs | 2.3.3 |
//! | [`flat_line`] | the iterative flat-line detector | 2.3.4 |
//! | [`offset`] | offset recalibration with its sigma | 2.3.4 |
//! | [`density`] | Gaussian versus kernel density, sigma ratio | Fig. 2.9 |
//! | [`multi_position`] | full 3×3 model (scale, cross-axis, offset) | beyond |
//! | [`alignment`] | node-to-segment offset quaternion from a static pose | 5.4.1 |
//!
//! [`line_fit`] and [`samples`] hold what they share.

pub mod acc_centripetal;
pub mod acc_static;
pub mod alignment;
pub mod density;
pub mod flat_line;
pub mod gyro_rate;
pub mod line_fit;
pub mod multi_position;
pub mod offset;
pub mod samples;

pub use acc_centripetal::{SpinFitSettings, SpinRun, fit_acc_centripetal, rpm_for_g};
pub use acc_static::{StaticFitSettings, StaticPose, fit_acc_static};
pub use alignment::{Alignment, AlignmentSettings, align_node};
pub use density::{DensityCheck, gaussian_vs_kde};
pub use flat_line::{FlatLine, FlatLineSettings, find_flat_line};
pub use gyro_rate::{RateFitSettings, RateRun, fit_gyro_rate};
pub use line_fit::{FitPoint, LineFit, Quality, Verdict};
pub use multi_position::{FullFit, MultiPositionSettings, Position, fit_full_model};
pub use offset::{OffsetRecalibration, OffsetSettings, recalibrate_offset};
pub use samples::{RunAverage, SteadyLimits};
