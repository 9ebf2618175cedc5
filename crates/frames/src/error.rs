//! The one error type of the crate: a value that cannot be a rotation or a frame name.

use core::fmt;

/// Why a value could not be turned into a rotation or a frame.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameError {
    /// A component was NaN or infinite.
    NotFinite,
    /// A quaternion's norm was too far from 1 to be an orientation
    /// (the tolerance is [`crate::UNIT_NORM_TOLERANCE`]).
    NotUnit {
        /// The norm that was found.
        norm: f64,
    },
    /// A matrix was not orthonormal with determinant +1.
    NotRotation {
        /// ‖MᵀM − I‖ (Frobenius) of the matrix that was given.
        orthogonality_error: f64,
        /// Its determinant.
        determinant: f64,
    },
    /// A string did not name an earth frame (`y-up`, `enu` or `ned`).
    UnknownEarthFrame(String),
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite => write!(f, "rotation has a NaN or infinite component"),
            Self::NotUnit { norm } => write!(
                f,
                "quaternion norm {norm} is not 1 (tolerance {})",
                crate::UNIT_NORM_TOLERANCE
            ),
            Self::NotRotation {
                orthogonality_error,
                determinant,
            } => write!(
                f,
                "matrix is not a rotation: |MtM - I| = {orthogonality_error}, det = {determinant}"
            ),
            Self::UnknownEarthFrame(s) => {
                write!(f, "unknown earth frame {s:?}: expected y-up, enu or ned")
            }
        }
    }
}

impl std::error::Error for FrameError {}
