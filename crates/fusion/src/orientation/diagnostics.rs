//! What the filter reports besides the orientation: flags for the current state and
//! counters of what happened to every measurement.

/// The filter's state flags. Each stays as set until the next verdict on the same kind
/// of measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Flags {
    /// The attitude is not yet known to [`super::Settings::initialised_std_rad`]
    /// (tilt; and heading, when the settings name a heading source).
    pub initialising: bool,
    /// The last completed rest window found the node at rest.
    pub at_rest: bool,
    /// The last accelerometer window was refused by the gravity (high-g) gate.
    pub gravity_rejected: bool,
    /// The last heading sample was refused (magnetic disturbance, compass during
    /// motion, or no horizontal field).
    pub heading_rejected: bool,
    /// The last magnetometer sample disagreed with the magnetic reference.
    pub magnetic_disturbance: bool,
}

/// Counts since the filter was created or reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Accelerometer windows used for a gravity update.
    pub gravity_updates: u64,
    /// Accelerometer windows refused by the gravity gate.
    pub gravity_rejections: u64,
    /// Heading samples used.
    pub heading_updates: u64,
    /// Heading samples refused.
    pub heading_rejections: u64,
    /// Rest windows used for a zero-rate (bias) update.
    pub rest_updates: u64,
    /// Samples ignored because they were not finite or had a non-positive time step.
    pub invalid_samples: u64,
}
