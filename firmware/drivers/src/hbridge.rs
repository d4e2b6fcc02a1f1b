//! A joint's motor power stage: a brushed DC gearmotor on a VNH5019-class H-bridge (PWM input,
//! INA/INB direction inputs, an analog current-sense output).

use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;

/// What the control tick drives a joint's motor through.
pub trait MotorDriver {
    /// Applies `torque` N m at the joint, which turns at `speed` rad/s.
    fn drive(&mut self, torque: f32, speed: f32);
    /// The motor current the driver senses, A, signed by the direction it drives.
    fn current(&mut self) -> f32;
}

/// The bridge's current-sense output, as the port's ADC reads it.
pub trait CurrentSense {
    /// The reading, counts of a 12-bit conversion against 3.3 V.
    fn counts(&mut self) -> u16;
}

/// The motor and supply behind the bridge. The torque constant is the joint firmware's
/// (`JointConfig::torque_constant` at boot, at the joint output), so that the current the joint
/// expects for a torque is the current this driver asks for.
#[derive(Clone, Copy, Debug)]
pub struct MotorModel {
    /// N m per A at the joint output (and V s/rad of back-EMF, the same constant in SI units).
    pub torque_constant: f32,
    /// Winding resistance, ohm.
    pub resistance_ohm: f32,
    /// Supply voltage, V.
    pub bus_v: f32,
}

/// Current-sense output of the bridge: 0.14 V per A (VNH5019 carrier), read against 3.3 V by a
/// 12-bit ADC.
const AMPS_PER_COUNT: f32 = 3.3 / 4095.0 / 0.14;

/// An H-bridge driven in voltage mode: the torque becomes the current `torque / Kt`, the voltage
/// `R i + Kt ω` (with the back-EMF of the measured speed), and the duty `V / V_bus`. Zero torque
/// turns both half-bridges low (brake to ground), the bridge's rest state.
///
/// A pin or PWM error cannot be reported from inside the control tick: it is counted
/// ([`HBridge::errors`]) and the bridge is put to rest.
#[derive(Debug)]
pub struct HBridge<P, A, B, S> {
    model: MotorModel,
    pwm: P,
    ina: A,
    inb: B,
    sense: S,
    forward: bool,
    errors: u32,
}

impl<P: SetDutyCycle, A: OutputPin, B: OutputPin, S: CurrentSense> HBridge<P, A, B, S> {
    /// The bridge on a PWM channel (set fully off here), its two direction pins and its
    /// current-sense input.
    pub fn new(model: MotorModel, pwm: P, ina: A, inb: B, sense: S) -> Self {
        let mut bridge = Self { model, pwm, ina, inb, sense, forward: true, errors: 0 };
        bridge.rest();
        bridge
    }

    /// Pin or PWM operations that failed (each put the bridge to rest).
    pub fn errors(&self) -> u32 {
        self.errors
    }

    fn rest(&mut self) {
        let ok = self.ina.set_low().is_ok()
            & self.inb.set_low().is_ok()
            & self.pwm.set_duty_cycle_fully_off().is_ok();
        self.count(ok);
    }

    fn count(&mut self, ok: bool) {
        if !ok {
            self.errors = self.errors.saturating_add(1);
        }
    }
}

impl<P: SetDutyCycle, A: OutputPin, B: OutputPin, S: CurrentSense> MotorDriver for HBridge<P, A, B, S> {
    fn drive(&mut self, torque: f32, speed: f32) {
        let m = self.model;
        let volts = m.resistance_ohm * torque / m.torque_constant + m.torque_constant * speed;
        let duty = (volts / m.bus_v).clamp(-1.0, 1.0);
        // NaN fails both comparisons and gives zero duty.
        let magnitude = if duty > 0.0 {
            duty
        } else if duty < 0.0 {
            -duty
        } else {
            0.0
        };
        if torque == 0.0 || magnitude == 0.0 {
            self.rest();
            return;
        }
        self.forward = duty > 0.0;
        let pins = if self.forward {
            self.ina.set_high().is_ok() & self.inb.set_low().is_ok()
        } else {
            self.ina.set_low().is_ok() & self.inb.set_high().is_ok()
        };
        let max = self.pwm.max_duty_cycle();
        // The magnitude is in (0, 1], so the product is within the PWM's range.
        let ok = pins && self.pwm.set_duty_cycle((magnitude * f32::from(max)) as u16).is_ok();
        if ok {
            return;
        }
        self.count(false);
        self.rest();
    }

    fn current(&mut self) -> f32 {
        let amps = f32::from(self.sense.counts()) * AMPS_PER_COUNT;
        if self.forward { amps } else { -amps }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use embedded_hal_mock::eh1::MockError;
    use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as PinTx};
    use embedded_hal_mock::eh1::pwm::{Mock as Pwm, Transaction as PwmTx};

    use super::*;

    const MODEL: MotorModel = MotorModel { torque_constant: 0.5, resistance_ohm: 2.0, bus_v: 24.0 };
    /// 20 kHz at 170 MHz: the STM32 port's timer period.
    const MAX: u16 = 8500;

    struct Sense(u16);
    impl CurrentSense for Sense {
        fn counts(&mut self) -> u16 {
            self.0
        }
    }

    fn low() -> PinTx {
        PinTx::set(State::Low)
    }

    fn high() -> PinTx {
        PinTx::set(State::High)
    }

    /// Runs `f` on a bridge whose pins and PWM expect exactly these transactions after the rest
    /// state `new` sets.
    fn bridge(
        pwm: &[PwmTx],
        ina: &[PinTx],
        inb: &[PinTx],
        f: impl FnOnce(&mut HBridge<Pwm, Pin, Pin, Sense>),
    ) {
        let pwm = Pwm::new(&[&[PwmTx::set_duty_cycle(0)], pwm].concat());
        let ina = Pin::new(&[&[low()], ina].concat());
        let inb = Pin::new(&[&[low()], inb].concat());
        let mut b = HBridge::new(MODEL, pwm, ina, inb, Sense(1000));
        f(&mut b);
        b.pwm.done();
        b.ina.done();
        b.inb.done();
    }

    #[test]
    fn a_forward_torque_drives_ina_high_at_the_duty_of_r_i_plus_the_back_emf() {
        // 1 N m at 2 rad/s: 2 A, 4 V + 1 V of back-EMF = 5 V of 24: duty 0.2083.
        let duty = (5.0f32 / 24.0 * f32::from(MAX)) as u16;
        bridge(&[PwmTx::max_duty_cycle(MAX), PwmTx::set_duty_cycle(duty)], &[high()], &[low()], |b| {
            b.drive(1.0, 2.0);
            let amps = 1000.0 * AMPS_PER_COUNT;
            assert!((b.current() - amps).abs() < 1e-6, "the sense reads positive driving forward");
        });
    }

    #[test]
    fn a_reverse_torque_drives_inb_high_and_the_current_reads_negative() {
        // -1 N m at rest: -4 V, duty 1/6; the saturating cases clamp at full duty.
        let duty = (4.0f32 / 24.0 * f32::from(MAX)) as u16;
        let pwm = [
            PwmTx::max_duty_cycle(MAX),
            PwmTx::set_duty_cycle(duty),
            PwmTx::max_duty_cycle(MAX),
            PwmTx::set_duty_cycle(MAX),
        ];
        bridge(&pwm, &[low(), low()], &[high(), high()], |b| {
            b.drive(-1.0, 0.0);
            assert!(b.current() < 0.0);
            b.drive(-100.0, 0.0);
        });
    }

    #[test]
    fn zero_or_nan_torque_rests_the_bridge() {
        let rest = [PwmTx::set_duty_cycle(0), PwmTx::set_duty_cycle(0)];
        bridge(&rest, &[low(), low()], &[low(), low()], |b| {
            b.drive(0.0, 3.0);
            b.drive(f32::NAN, 0.0);
            assert_eq!(b.errors(), 0);
        });
    }

    #[test]
    fn a_failing_pin_is_counted_and_the_bridge_rests() {
        let failing = PinTx::set(State::High).with_error(MockError::Io(std::io::ErrorKind::Other));
        let pwm = [PwmTx::max_duty_cycle(MAX), PwmTx::set_duty_cycle(0)];
        bridge(&pwm, &[failing, low()], &[low(), low()], |b| {
            b.drive(1.0, 0.0);
            assert_eq!(b.errors(), 1);
        });
    }
}
