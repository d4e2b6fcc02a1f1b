//! A joint's motor power stage: a brushed DC gearmotor on a VNH5019-class H-bridge (PWM input,
//! INA/INB direction inputs, an analog current-sense output).

use embassy_stm32::adc::{Adc, AnyAdcChannel, Instance as AdcInstance, SampleTime};
use embassy_stm32::gpio::Output;
use embassy_stm32::timer::GeneralInstance4Channel;
use embassy_stm32::timer::simple_pwm::SimplePwmChannel;

/// What the control tick drives a joint's motor through.
pub trait MotorDriver {
    /// Applies `torque` N m at the joint, which turns at `speed` rad/s.
    fn drive(&mut self, torque: f32, speed: f32);
    /// The motor current the driver senses, A, signed by the direction it drives.
    fn current(&mut self) -> f32;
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
pub struct HBridge<'d, T: GeneralInstance4Channel, A: AdcInstance> {
    model: MotorModel,
    pwm: SimplePwmChannel<'d, T>,
    ina: Output<'d>,
    inb: Output<'d>,
    adc: Adc<'d, A>,
    sense: AnyAdcChannel<'d, A>,
    forward: bool,
}

impl<'d, T: GeneralInstance4Channel, A: AdcInstance> HBridge<'d, T, A> {
    /// The bridge on one PWM channel (enabled here), its two direction pins and its current-sense
    /// channel on `adc`.
    pub fn new(
        model: MotorModel,
        mut pwm: SimplePwmChannel<'d, T>,
        ina: Output<'d>,
        inb: Output<'d>,
        adc: Adc<'d, A>,
        sense: AnyAdcChannel<'d, A>,
    ) -> Self {
        pwm.set_duty_cycle_fully_off();
        pwm.enable();
        Self { model, pwm, ina, inb, adc, sense, forward: true }
    }
}

impl<T: GeneralInstance4Channel, A: AdcInstance<Regs = embassy_stm32::pac::adc::Adc>> MotorDriver
    for HBridge<'_, T, A>
{
    fn drive(&mut self, torque: f32, speed: f32) {
        let m = self.model;
        let volts = m.resistance_ohm * torque / m.torque_constant + m.torque_constant * speed;
        let duty = (volts / m.bus_v).clamp(-1.0, 1.0);
        // NaN fails both comparisons and gives zero duty.
        let forward = duty > 0.0;
        let magnitude = if forward {
            duty
        } else if duty < 0.0 {
            -duty
        } else {
            0.0
        };
        if torque == 0.0 || magnitude == 0.0 {
            self.ina.set_low();
            self.inb.set_low();
            self.pwm.set_duty_cycle_fully_off();
            return;
        }
        self.forward = forward;
        if forward {
            self.ina.set_high();
            self.inb.set_low();
        } else {
            self.ina.set_low();
            self.inb.set_high();
        }
        let max = self.pwm.max_duty_cycle();
        self.pwm.set_duty_cycle((magnitude * max as f32) as u32);
    }

    fn current(&mut self) -> f32 {
        let counts = self.adc.blocking_read(&mut self.sense, SampleTime::CYCLES24_5);
        let amps = f32::from(counts) * AMPS_PER_COUNT;
        if self.forward { amps } else { -amps }
    }
}
