//! Why a calibration procedure refused its input, or a model could not be
//! built. Every error names what it was looking at (`what`: sensor, axis,
//! run or pose) so a technician knows which recording to redo.

use std::fmt;

/// The expected sign of a fitted slope: whether counts grow (`Positive`) or
/// fall (`Negative`) with the physical value along the axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Sign {
    /// Counts rise with the value.
    Positive,
    /// Counts fall with the value (an axis mounted reversed).
    Negative,
}

impl Sign {
    /// The sign of `x` (zero counts as positive).
    pub fn of(x: f64) -> Self {
        if x < 0.0 {
            Self::Negative
        } else {
            Self::Positive
        }
    }

    /// +1.0 or −1.0.
    pub fn factor(self) -> f64 {
        match self {
            Self::Positive => 1.0,
            Self::Negative => -1.0,
        }
    }
}

impl fmt::Display for Sign {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Positive => "positive",
            Self::Negative => "negative",
        })
    }
}

/// Why a procedure refused to produce a fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Fewer points (runs, poses, samples) than the fit needs.
    #[error("{what}: {count} points, at least {needed} needed")]
    TooFewPoints {
        /// What was being fitted.
        what: String,
        /// Points given.
        count: usize,
        /// Points needed.
        needed: usize,
    },
    /// A run or pose that should be steady is not: its samples spread more
    /// than the limit.
    #[error("{what}: not static, spread {spread:.3} {unit} exceeds {limit:.3} {unit}")]
    NotStatic {
        /// Which run or pose.
        what: String,
        /// The measured spread (standard deviation, or drift between halves).
        spread: f64,
        /// The allowed spread.
        limit: f64,
        /// Unit of `spread` and `limit`.
        unit: &'static str,
    },
    /// Samples at the ADC limits (0 or 1023) or beyond the range: the true
    /// value is unknown.
    #[error("{what}: {count} of {total} samples saturated")]
    Saturated {
        /// Which run or pose.
        what: String,
        /// Saturated samples.
        count: usize,
        /// All samples.
        total: usize,
    },
    /// The fitted slope's sign contradicts the axis the recording was
    /// declared to exercise (wrong axis, or the node mounted upside down).
    #[error("{what}: slope {slope:.5} counts per SI unit, but the axis expects a {expected} slope")]
    SignContradiction {
        /// Which axis.
        what: String,
        /// The fitted slope.
        slope: f64,
        /// The sign the axis should have.
        expected: Sign,
    },
    /// The fit went through, but its worst residual exceeds the threshold.
    #[error("{what}: worst residual {worst:.5} {unit} exceeds the limit {limit:.5} {unit}")]
    ResidualsTooLarge {
        /// Which fit.
        what: String,
        /// Largest absolute residual.
        worst: f64,
        /// The threshold.
        limit: f64,
        /// Unit of both.
        unit: &'static str,
    },
    /// The references do not determine the fit (all at one value, or
    /// directions that do not span space).
    #[error("{what}: the reference values do not determine a fit ({why})")]
    Degenerate {
        /// Which fit.
        what: String,
        /// What is missing.
        why: &'static str,
    },
    /// A NaN or infinity in the input.
    #[error("{what}: non-finite input value")]
    NonFinite {
        /// Where it was.
        what: String,
    },
}

/// Why a calibration model is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A slope that is not a normal float (zero, subnormal, non-finite) or
    /// whose magnitude is outside the plausible range.
    #[error(
        "{what}: slope {slope:e} counts per SI unit is not plausible: its magnitude must be a normal float in {:e}..={:e}",
        crate::model::MIN_SLOPE_COUNTS_PER_SI,
        crate::model::MAX_SLOPE_COUNTS_PER_SI
    )]
    BadSlope {
        /// Which channel.
        what: String,
        /// The slope.
        slope: f64,
    },
    /// An offset that is not finite.
    #[error("{what}: offset {offset} is not finite")]
    BadOffset {
        /// Which channel.
        what: String,
        /// The offset.
        offset: f64,
    },
    /// A magnetometer scale that is not a normal float or is outside the
    /// plausible range.
    #[error(
        "magnetometer {axis}: scale {scale:e} µT per count is not plausible: it must be a normal float in {:e}..={:e}",
        crate::model::MIN_MAG_SCALE_UT_PER_COUNT,
        crate::model::MAX_MAG_SCALE_UT_PER_COUNT
    )]
    BadMagScale {
        /// The chip axis.
        axis: &'static str,
        /// The scale.
        scale: f64,
    },
    /// A magnetometer offset that is not finite.
    #[error("magnetometer {axis}: offset {offset} is not finite")]
    BadMagOffset {
        /// The chip axis.
        axis: &'static str,
        /// The offset.
        offset: f64,
    },
    /// A measured mounting that is not a finite unit quaternion.
    #[error(
        "mounting: the measured rotation {wxyz:?} (w, x, y, z) has norm {norm}, not a finite unit quaternion (norm within {} of 1)",
        crate::mounting::UNIT_NORM_TOLERANCE
    )]
    BadMounting {
        /// Its components.
        wxyz: [f64; 4],
        /// Its norm.
        norm: f64,
    },
    /// A full 3×3 model whose matrix is singular.
    #[error("{what}: the 3×3 sensitivity matrix is singular")]
    SingularMatrix {
        /// Which sensor.
        what: String,
    },
    /// An axis map that is not a rotation (repeats an axis, or mirrors).
    #[error("axis map {0} is not a proper rotation")]
    BadAxisMap(String),
}
