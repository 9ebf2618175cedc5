//! The node's analog channels and the small ADC trait the core samples
//! through (embedded-hal 1.0 has no ADC trait).
//!
//! The thesis node digitises six high-range channels on dedicated inputs and
//! the six low-range channels through an analog multiplexer in front of two
//! more inputs: one carries the selected low-range gyroscope axis, the other
//! the selected low-range accelerometer axis.

/// A node axis. Gyroscope pitch, roll and yaw are node axes x, y and z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Axis {
    /// Node x (gyro pitch).
    X = 0,
    /// Node y (gyro roll).
    Y = 1,
    /// Node z (gyro yaw).
    Z = 2,
}

impl Axis {
    /// All axes in sampling order.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// 0, 1 or 2.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The axis sampled in the slot after this one (x, y, z, x, ...).
    pub const fn next(self) -> Axis {
        match self {
            Axis::X => Axis::Y,
            Axis::Y => Axis::Z,
            Axis::Z => Axis::X,
        }
    }
}

/// A logical sensor channel: what a sample means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum AnalogChannel {
    /// High-range (±10000 °/s) gyroscope.
    HighGyro(Axis),
    /// High-range (±120 g) accelerometer.
    HighAcc(Axis),
    /// Low-range (±300 °/s) gyroscope.
    LowGyro(Axis),
    /// Low-range (±6 g) accelerometer.
    LowAcc(Axis),
}

impl AnalogChannel {
    /// The twelve channels: high gyro x..z, high acc x..z, low gyro, low acc.
    pub const ALL: [AnalogChannel; 12] = [
        AnalogChannel::HighGyro(Axis::X),
        AnalogChannel::HighGyro(Axis::Y),
        AnalogChannel::HighGyro(Axis::Z),
        AnalogChannel::HighAcc(Axis::X),
        AnalogChannel::HighAcc(Axis::Y),
        AnalogChannel::HighAcc(Axis::Z),
        AnalogChannel::LowGyro(Axis::X),
        AnalogChannel::LowGyro(Axis::Y),
        AnalogChannel::LowGyro(Axis::Z),
        AnalogChannel::LowAcc(Axis::X),
        AnalogChannel::LowAcc(Axis::Y),
        AnalogChannel::LowAcc(Axis::Z),
    ];

    /// Position in [`AnalogChannel::ALL`] (0..12).
    pub const fn index(self) -> usize {
        match self {
            AnalogChannel::HighGyro(a) => a.index(),
            AnalogChannel::HighAcc(a) => 3 + a.index(),
            AnalogChannel::LowGyro(a) => 6 + a.index(),
            AnalogChannel::LowAcc(a) => 9 + a.index(),
        }
    }
}

/// A physical ADC input of the node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum AdcInput {
    /// A high-range gyroscope axis, wired directly.
    HighGyro(Axis),
    /// A high-range accelerometer axis, wired directly.
    HighAcc(Axis),
    /// The multiplexer output carrying the selected low-range gyro axis.
    LowGyroMux,
    /// The multiplexer output carrying the selected low-range acc axis.
    LowAccMux,
}

impl AdcInput {
    /// Input number 0..8: high gyro x, y, z, high acc x, y, z, low gyro
    /// mux, low acc mux (the port maps these onto its pins).
    pub const fn index(self) -> u8 {
        match self {
            AdcInput::HighGyro(a) => a as u8,
            AdcInput::HighAcc(a) => 3 + a as u8,
            AdcInput::LowGyroMux => 6,
            AdcInput::LowAccMux => 7,
        }
    }

    /// The logical channel this input carries when the mux selects `mux`.
    pub const fn channel(self, mux: Axis) -> AnalogChannel {
        match self {
            AdcInput::HighGyro(a) => AnalogChannel::HighGyro(a),
            AdcInput::HighAcc(a) => AnalogChannel::HighAcc(a),
            AdcInput::LowGyroMux => AnalogChannel::LowGyro(mux),
            AdcInput::LowAccMux => AnalogChannel::LowAcc(mux),
        }
    }
}

/// Resolution of every sample the core logs.
pub const SAMPLE_BITS: u8 = 10;

/// A one-shot ADC with at least eight inputs.
///
/// Implementations convert one input and return the result scaled to
/// [`SAMPLE_BITS`] bits (a 12-bit converter shifts right by two). A value
/// above 1023 is treated by the core as a converter fault.
pub trait Adc {
    /// Converter error.
    type Error;

    /// Converts `input` now and returns its 10-bit value.
    fn read(&mut self, input: AdcInput) -> Result<u16, Self::Error>;
}

/// Selects which low-range axis the analog multiplexer routes to the two
/// mux inputs.
pub trait AxisSelect {
    /// Pin error.
    type Error;

    /// Routes `axis` of both low-range sensors to the mux inputs.
    fn select(&mut self, axis: Axis) -> Result<(), Self::Error>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_are_a_bijection() {
        for (i, c) in AnalogChannel::ALL.iter().enumerate() {
            assert_eq!(c.index(), i);
        }
        assert_eq!(
            AdcInput::LowAccMux.channel(Axis::Y),
            AnalogChannel::LowAcc(Axis::Y)
        );
        assert_eq!(Axis::Z.next(), Axis::X);
    }
}
