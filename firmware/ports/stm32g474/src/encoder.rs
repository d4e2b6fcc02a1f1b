//! A joint's position sensor on this board: `snake_drivers::Quadrature` (tested on the host) on a
//! 16-bit timer in encoder mode (x4 decoding).

use embassy_stm32::timer::GeneralInstance4Channel;
use embassy_stm32::timer::qei::Qei;
use snake_drivers::{Quadrature, QuadratureCounter};

/// A timer in encoder mode (its auto-reload at 0xFFFF, the default).
pub struct Timer<'d, T: GeneralInstance4Channel>(pub Qei<'d, T>);

impl<T: GeneralInstance4Channel> QuadratureCounter for Timer<'_, T> {
    fn count(&self) -> u16 {
        self.0.count()
    }
}

/// The encoder counted by `qei`; its angle is zero where the module powered up.
pub fn quadrature<T: GeneralInstance4Channel>(qei: Qei<'_, T>) -> Quadrature<Timer<'_, T>> {
    Quadrature::new(Timer(qei))
}
