//! A joint's position sensor: an incremental quadrature encoder on the motor shaft, counted by a
//! 16-bit timer in encoder mode (x4 decoding).

use embassy_stm32::timer::GeneralInstance4Channel;
use embassy_stm32::timer::qei::Qei;

/// What the control tick reads from a joint's position sensor.
pub trait Encoder {
    /// The joint's angle (rad) and speed (rad/s) now, `dt` seconds after the last sample; `None`
    /// when the sensor gives no valid reading (the joint firmware then counts toward its
    /// sensor-invalid fault).
    fn sample(&mut self, dt: f32) -> Option<(f32, f32)>;
}

/// Counts per joint revolution: a 500-line encoder (2,000 counts with x4 decoding) behind a 100:1
/// gearbox, 0.0018 deg per count.
pub const COUNTS_PER_REV: f32 = 200_000.0;

/// A quadrature encoder on a timer. The angle is relative to where the module powered up, so the
/// snake is laid straight before power-on (no index pulse is used).
pub struct Quadrature<'d, T: GeneralInstance4Channel> {
    qei: Qei<'d, T>,
    last: u16,
    counts: i32,
}

impl<'d, T: GeneralInstance4Channel> Quadrature<'d, T> {
    /// The encoder counted by `qei` (its auto-reload at 0xFFFF, the default).
    pub fn new(qei: Qei<'d, T>) -> Self {
        let last = qei.count();
        Self { qei, last, counts: 0 }
    }
}

impl<T: GeneralInstance4Channel> Encoder for Quadrature<'_, T> {
    fn sample(&mut self, dt: f32) -> Option<(f32, f32)> {
        let now = self.qei.count();
        // The 16-bit counter wraps; a tick moves far less than half its range (about 36 counts
        // at the speed limit and 1 kHz), so the wrapped difference is the motion.
        let delta = now.wrapping_sub(self.last) as i16;
        self.last = now;
        self.counts = self.counts.wrapping_add(i32::from(delta));
        let rad_per_count = core::f32::consts::TAU / COUNTS_PER_REV;
        let speed = if dt > 0.0 { f32::from(delta) * rad_per_count / dt } else { 0.0 };
        Some((self.counts as f32 * rad_per_count, speed))
    }
}
