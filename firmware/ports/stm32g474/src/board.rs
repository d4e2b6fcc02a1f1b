//! Clocks: the 16 MHz HSI through the PLL to 170 MHz (the G474's top speed, boost mode on), the
//! FDCAN and ADC kernel clocks from it; the HSI48 for the RNG.

use embassy_stm32::Config;
use embassy_stm32::rcc::{self, mux};

/// Core and APB clock, Hz.
pub const SYSCLK_HZ: u32 = 170_000_000;

/// The chip configuration both images start with.
pub fn config() -> Config {
    let mut config = Config::default();
    // 16 MHz / 4 * 85 / 2 = 170 MHz.
    config.rcc.pll = Some(rcc::Pll {
        source: rcc::PllSource::HSI,
        prediv: rcc::PllPreDiv::DIV4,
        mul: rcc::PllMul::MUL85,
        divp: None,
        divq: None,
        divr: Some(rcc::PllRDiv::DIV2),
    });
    config.rcc.sys = rcc::Sysclk::PLL1_R;
    config.rcc.boost = true;
    // 170 MHz divides into 1 Mbit/s bits of 10 time quanta (prescaler 17), what embassy's bit
    // timing takes at that rate.
    config.rcc.mux.fdcansel = mux::Fdcansel::PCLK1;
    config.rcc.mux.adc12sel = mux::Adcsel::SYS;
    // The RNG's 48 MHz clock: a joint's session salt is a random number drawn at boot.
    config.rcc.hsi48 = Some(rcc::Hsi48Config { sync_from_usb: false });
    config.rcc.mux.clk48sel = mux::Clk48sel::HSI48;
    config
}
