//! The analog multiplexer in front of the low-range sensors: two select
//! lines route one axis of the low-range gyroscope and the same axis of the
//! low-range accelerometer to the two mux ADC inputs.
//!
//! Select code (B, A): x = 00, y = 01, z = 10. The sampler switches the mux
//! right after a slot's conversions, so the analog path settles for almost
//! a full millisecond before the next conversion.

use crate::adc::{Axis, AxisSelect};
use embedded_hal::digital::OutputPin;

/// A 2-bit analog multiplexer driven by two GPIO select lines.
pub struct AnalogMux<A, B> {
    sel_a: A,
    sel_b: B,
    selected: Option<Axis>,
}

impl<A: OutputPin, B: OutputPin<Error = A::Error>> AnalogMux<A, B> {
    /// Takes the two select lines (A is the low bit). Nothing is driven
    /// until the first [`AxisSelect::select`].
    pub fn new(sel_a: A, sel_b: B) -> Self {
        Self {
            sel_a,
            sel_b,
            selected: None,
        }
    }

    /// The axis last selected successfully.
    pub fn selected(&self) -> Option<Axis> {
        self.selected
    }

    /// Gives the pins back.
    pub fn release(self) -> (A, B) {
        (self.sel_a, self.sel_b)
    }
}

fn drive<P: OutputPin>(pin: &mut P, high: bool) -> Result<(), P::Error> {
    if high { pin.set_high() } else { pin.set_low() }
}

impl<A: OutputPin, B: OutputPin<Error = A::Error>> AxisSelect for AnalogMux<A, B> {
    type Error = A::Error;

    fn select(&mut self, axis: Axis) -> Result<(), A::Error> {
        if self.selected == Some(axis) {
            return Ok(());
        }
        // Forget the selection first: a failed write leaves it unknown.
        self.selected = None;
        let code = axis as u8;
        drive(&mut self.sel_a, code & 1 != 0)?;
        drive(&mut self.sel_b, code & 2 != 0)?;
        self.selected = Some(axis);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as T};

    #[test]
    fn drives_the_select_code_and_skips_repeats() {
        let mut a = Pin::new(&[T::set(State::Low), T::set(State::High), T::set(State::Low)]);
        let mut b = Pin::new(&[T::set(State::Low), T::set(State::Low), T::set(State::High)]);
        let mut mux = AnalogMux::new(a.clone(), b.clone());
        mux.select(Axis::X).unwrap();
        mux.select(Axis::X).unwrap(); // no pin traffic
        mux.select(Axis::Y).unwrap();
        mux.select(Axis::Z).unwrap();
        assert_eq!(mux.selected(), Some(Axis::Z));
        a.done();
        b.done();
    }
}
