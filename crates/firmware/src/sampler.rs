//! The tick half: everything the 1 ms timer interrupt does. One call of
//! [`Sampler::tick`] is one slot of Fig. 2.5; it never waits on a
//! peripheral beyond a conversion or a short I2C transfer, and it never
//! touches the card.

use crate::adc::{Adc, AdcInput, Axis, AxisSelect};
use crate::drivers::hmc6343::{Hmc6343, cmd};
use crate::schedule::CompassStep;
use crate::shared::Shared;
use embedded_hal::i2c::I2c;
use inkine_protocol::record::ADC_MAX;
use inkine_protocol::{CompassRecord, ImuRecord, LossReason, Meta, Record};

const HIGH_INPUTS: [AdcInput; 6] = [
    AdcInput::HighGyro(Axis::X),
    AdcInput::HighGyro(Axis::Y),
    AdcInput::HighGyro(Axis::Z),
    AdcInput::HighAcc(Axis::X),
    AdcInput::HighAcc(Axis::Y),
    AdcInput::HighAcc(Axis::Z),
];

/// All three axes of a low-range set converted.
const LOW_COMPLETE: u8 = 0b111;
/// A conversion of the current set failed.
const LOW_FAILED: u8 = 0b1000;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Request {
    /// No transaction (or one cut by the start of sampling).
    Idle,
    Sent,
    Unacked,
    Failed,
}

/// The sampling half of the node: ADC, mux and compass.
pub struct Sampler<A, M, I> {
    adc: A,
    mux: M,
    compass: Hmc6343<I>,
    low_gyro: [u16; 3],
    low_acc: [u16; 3],
    /// Axes of the current low-range set converted so far (bit per axis);
    /// `LOW_FAILED` once one of them failed.
    low_have: u8,
    heading: Request,
    mag: Request,
}

impl<A: Adc, M: AxisSelect, I: I2c> Sampler<A, M, I> {
    /// Takes the converter, the low-range mux and the compass bus.
    pub fn new(adc: A, mux: M, i2c: I) -> Self {
        Self {
            adc,
            mux,
            compass: Hmc6343::new(i2c),
            low_gyro: [0; 3],
            low_acc: [0; 3],
            low_have: 0,
            heading: Request::Idle,
            mag: Request::Idle,
        }
    }

    fn convert(&mut self, input: AdcInput) -> Option<u16> {
        match self.adc.read(input) {
            Ok(v) if v <= ADC_MAX => Some(v),
            _ => None,
        }
    }

    fn fault<const N: usize>(s: &mut Shared<N>, reason: LossReason) {
        match reason {
            LossReason::AdcFault | LossReason::CompassTimeout => {
                s.stats.fault_lost = s.stats.fault_lost.saturating_add(1);
            }
            _ => {}
        }
        s.log.count_lost(1);
        s.log_meta(Meta::Loss { reason, count: 1 });
    }

    /// One 1 ms slot: advances the counter (so it reads `t` throughout
    /// millisecond `t`), then samples if sampling is on.
    pub fn tick<const N: usize>(&mut self, s: &mut Shared<N>) {
        s.now_ms = s.now_ms.wrapping_add(1);
        if s.sampling {
            if s.slot == 0 {
                // A set or a compass transaction in flight at the start
                // belongs to no recording.
                self.low_have = 0;
                self.heading = Request::Idle;
                self.mag = Request::Idle;
            }
            self.sample(s);
            s.slot = s.slot.wrapping_add(1);
        }
    }

    fn sample<const N: usize>(&mut self, s: &mut Shared<N>) {
        let now = s.now_ms;
        let stamp = now as u16;
        let plan = s.config.schedule.plan(now);

        // Six high-range channels.
        let mut high = [0u16; 6];
        let mut high_ok = true;
        for (v, input) in high.iter_mut().zip(HIGH_INPUTS) {
            match self.convert(input) {
                Some(x) => *v = x,
                None => high_ok = false,
            }
        }
        if high_ok {
            s.log(Record::High(ImuRecord {
                gyro: [high[0], high[1], high[2]],
                acc: [high[3], high[4], high[5]],
                timestamp_ms: stamp,
            }));
        } else {
            Self::fault(s, LossReason::AdcFault);
        }

        // One low-range axis pair through the mux. At the first slot the mux
        // may still point elsewhere; selecting an axis it already routes
        // costs no pin traffic.
        let axis = plan.low_axis;
        let bit = 1u8 << axis.index();
        if axis == Axis::X {
            self.low_have = 0;
        }
        let mut ok = !(s.slot == 0 && self.mux.select(axis).is_err());
        let i = axis.index();
        match (
            self.convert(AdcInput::LowGyroMux),
            self.convert(AdcInput::LowAccMux),
        ) {
            (Some(g), Some(a)) => {
                self.low_gyro[i] = g;
                self.low_acc[i] = a;
            }
            _ => ok = false,
        }
        // Switch now so the analog path settles for the rest of the slot.
        if self.mux.select(axis.next()).is_err() {
            ok = false;
        }
        // A set counts from its x slot on; one cut by the start is skipped.
        if axis == Axis::X || self.low_have != 0 {
            self.low_have |= if ok { bit } else { LOW_FAILED };
        }
        if plan.low_complete {
            match self.low_have {
                0 => {}
                LOW_COMPLETE => {
                    s.log(Record::Low(ImuRecord {
                        gyro: self.low_gyro,
                        acc: self.low_acc,
                        timestamp_ms: stamp,
                    }));
                }
                _ => Self::fault(s, LossReason::AdcFault),
            }
            self.low_have = 0;
        }

        if let Some(step) = plan.compass {
            self.compass_step(step, now, s);
        }
    }

    fn send(&mut self, command: u8) -> Request {
        match self.compass.request(command) {
            Ok(()) => Request::Sent,
            Err(_) => Request::Unacked,
        }
    }

    fn resend(&mut self, r: Request, command: u8) -> Request {
        match r {
            Request::Unacked => match self.compass.request(command) {
                Ok(()) => Request::Sent,
                Err(_) => Request::Failed,
            },
            other => other,
        }
    }

    /// Records are stamped with their RxData slot, `now`.
    fn compass_step<const N: usize>(&mut self, step: CompassStep, now: u32, s: &mut Shared<N>) {
        let stamp = now as u16;
        match step {
            CompassStep::RequestHeading => self.heading = self.send(cmd::POST_HEADING),
            CompassStep::AckHeading => self.heading = self.resend(self.heading, cmd::POST_HEADING),
            CompassStep::ReadHeading => {
                match core::mem::replace(&mut self.heading, Request::Idle) {
                    Request::Idle => {}
                    Request::Sent => match self.compass.read_heading() {
                        Ok(h) => {
                            s.log(Record::Compass(CompassRecord {
                                heading_decideg: h.heading_decideg,
                                pitch_decideg: h.pitch_decideg,
                                roll_decideg: h.roll_decideg,
                                timestamp_ms: stamp,
                            }));
                        }
                        Err(_) => Self::fault(s, LossReason::CompassTimeout),
                    },
                    Request::Unacked | Request::Failed => {
                        Self::fault(s, LossReason::CompassTimeout)
                    }
                }
            }
            CompassStep::RequestMag => self.mag = self.send(cmd::POST_MAG),
            CompassStep::AckMag => self.mag = self.resend(self.mag, cmd::POST_MAG),
            CompassStep::ReadMag => match core::mem::replace(&mut self.mag, Request::Idle) {
                Request::Idle => {}
                Request::Sent => match self.compass.read_magnetometer() {
                    Ok(raw) => {
                        s.log_meta(Meta::Magnetometer { raw });
                    }
                    Err(_) => Self::fault(s, LossReason::CompassTimeout),
                },
                Request::Unacked | Request::Failed => Self::fault(s, LossReason::CompassTimeout),
            },
        }
    }

    /// The converter, mux and compass bus.
    pub fn parts(&mut self) -> (&mut A, &mut M, &mut Hmc6343<I>) {
        (&mut self.adc, &mut self.mux, &mut self.compass)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::NodeConfig;
    use core::cell::RefCell;
    use embedded_hal::i2c::{ErrorKind, ErrorType, Operation};
    use std::rc::Rc;
    use std::vec::Vec;

    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum Ev {
        Convert(AdcInput, Option<Axis>),
        Select(Axis),
        I2cWrite(u8),
        I2cRead,
    }

    #[derive(Default)]
    struct Trace {
        events: Vec<(u32, Ev)>,
        mux: Option<Axis>,
        now: u32,
    }

    type T = Rc<RefCell<Trace>>;
    struct FakeAdc(T);
    struct FakeMux(T);
    struct FakeI2c(T);

    impl Adc for FakeAdc {
        type Error = ();
        fn read(&mut self, input: AdcInput) -> Result<u16, ()> {
            let mut t = self.0.borrow_mut();
            let ev = Ev::Convert(input, t.mux);
            let now = t.now;
            t.events.push((now, ev));
            Ok(input.index().into())
        }
    }
    impl AxisSelect for FakeMux {
        type Error = ();
        fn select(&mut self, axis: Axis) -> Result<(), ()> {
            let mut t = self.0.borrow_mut();
            t.mux = Some(axis);
            let now = t.now;
            t.events.push((now, Ev::Select(axis)));
            Ok(())
        }
    }
    impl ErrorType for FakeI2c {
        type Error = ErrorKind;
    }
    impl I2c for FakeI2c {
        fn transaction(&mut self, addr: u8, ops: &mut [Operation<'_>]) -> Result<(), ErrorKind> {
            assert_eq!(addr, 0x19);
            let mut t = self.0.borrow_mut();
            let now = t.now;
            for op in ops {
                match op {
                    Operation::Write(b) => t.events.push((now, Ev::I2cWrite(b[0]))),
                    Operation::Read(_) => t.events.push((now, Ev::I2cRead)),
                }
            }
            Ok(())
        }
    }

    #[test]
    fn exact_conversion_and_bus_sequence_over_many_compass_periods() {
        let trace: T = Rc::default();
        let mut s = Sampler::new(
            FakeAdc(trace.clone()),
            FakeMux(trace.clone()),
            FakeI2c(trace.clone()),
        );
        let mut cfg = NodeConfig::new(1);
        cfg.schedule.magnetometer = true;
        let mut sh: Shared<4> = Shared::new(cfg, 0);
        sh.start_sampling();
        let periods = 12u32;
        let mut drained = crate::logger::PendingBlock::new();
        for _ in 0..periods * 150 {
            trace.borrow_mut().now = sh.now_ms + 1;
            s.tick(&mut sh);
            while sh.log.take(&mut drained) {}
        }
        let events = trace.borrow().events.clone();
        let mut i = 0;
        for slot in 0..periods * 150 {
            let t = slot + 1;
            // Phases follow the counter, which reads 1 in the first slot.
            let axis = Axis::ALL[(t % 3) as usize];
            let mut want: Vec<Ev> = HIGH_INPUTS
                .iter()
                .map(|&h| Ev::Convert(h, Some(axis)))
                .collect();
            if slot == 0 {
                want.clear();
                // Before the first select the mux state is unknown.
                want.extend(HIGH_INPUTS.iter().map(|&h| Ev::Convert(h, None)));
                want.push(Ev::Select(axis));
            }
            want.push(Ev::Convert(AdcInput::LowGyroMux, Some(axis)));
            want.push(Ev::Convert(AdcInput::LowAccMux, Some(axis)));
            want.push(Ev::Select(axis.next()));
            // The heading transaction of 0..=5 is cut by the start at 1 (its
            // read at 5 does nothing); the magnetometer's of 6..=11 is whole.
            match t % 150 {
                0 => want.push(Ev::I2cWrite(0x50)),
                5 if t > 150 => want.push(Ev::I2cRead),
                6 => want.push(Ev::I2cWrite(0x45)),
                11 => want.push(Ev::I2cRead),
                _ => {}
            }
            for w in want {
                assert_eq!(events[i], (t, w), "slot {slot}");
                i += 1;
            }
        }
        assert_eq!(i, events.len());
        assert_eq!(sh.stats.fault_lost, 0);
    }
}
