//! A joint's motor power stage on this board: `snake_drivers::HBridge` (the voltage-mode drive,
//! tested on the host) on a TIM1 PWM channel, two GPIO direction pins, and the bridge's current
//! sense on an ADC channel.

use embassy_stm32::adc::{Adc, AnyAdcChannel, Instance as AdcInstance, SampleTime};
use embassy_stm32::gpio::Output;
use embassy_stm32::timer::GeneralInstance4Channel;
use embassy_stm32::timer::simple_pwm::SimplePwmChannel;
use snake_drivers::{CurrentSense, HBridge, MotorModel};

/// The bridge's current-sense output on an ADC channel.
pub struct AdcSense<'d, A: AdcInstance> {
    adc: Adc<'d, A>,
    channel: AnyAdcChannel<'d, A>,
}

impl<A: AdcInstance<Regs = embassy_stm32::pac::adc::Adc>> CurrentSense for AdcSense<'_, A> {
    fn counts(&mut self) -> u16 {
        self.adc.blocking_read(&mut self.channel, SampleTime::CYCLES24_5)
    }
}

/// A joint's bridge on this board's peripherals.
pub type Bridge<'d, T, A> = HBridge<SimplePwmChannel<'d, T>, Output<'d>, Output<'d>, AdcSense<'d, A>>;

/// The bridge on one PWM channel (enabled here), its two direction pins and its current-sense
/// channel on `adc`.
pub fn bridge<'d, T: GeneralInstance4Channel, A: AdcInstance<Regs = embassy_stm32::pac::adc::Adc>>(
    model: MotorModel,
    mut pwm: SimplePwmChannel<'d, T>,
    ina: Output<'d>,
    inb: Output<'d>,
    adc: Adc<'d, A>,
    channel: AnyAdcChannel<'d, A>,
) -> Bridge<'d, T, A> {
    pwm.enable();
    HBridge::new(model, pwm, ina, inb, AdcSense { adc, channel })
}
