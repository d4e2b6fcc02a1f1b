//! A joint's position sensor: an incremental quadrature encoder on the motor shaft, counted by a
//! 16-bit timer in encoder mode (x4 decoding).

/// What the control tick reads from a joint's position sensor.
pub trait Encoder {
    /// The joint's angle (rad) and speed (rad/s) now, `dt` seconds after the last sample; `None`
    /// when the sensor gives no valid reading (the joint firmware then counts toward its
    /// sensor-invalid fault).
    fn sample(&mut self, dt: f32) -> Option<(f32, f32)>;
}

/// A port's 16-bit quadrature counter (a timer in encoder mode, auto-reload at 0xFFFF).
pub trait QuadratureCounter {
    /// The count now, wrapping.
    fn count(&self) -> u16;
}

/// Counts per joint revolution: a 500-line encoder (2,000 counts with x4 decoding) behind a 100:1
/// gearbox, 0.0018 deg per count.
pub const COUNTS_PER_REV: f32 = 200_000.0;

/// A quadrature encoder on a counter. The angle is relative to where the module powered up, so the
/// snake is laid straight before power-on (no index pulse is used).
#[derive(Debug)]
pub struct Quadrature<C> {
    counter: C,
    last: u16,
    counts: i32,
}

impl<C: QuadratureCounter> Quadrature<C> {
    /// The encoder counted by `counter`; its angle is zero now.
    pub fn new(counter: C) -> Self {
        let last = counter.count();
        Self { counter, last, counts: 0 }
    }
}

impl<C: QuadratureCounter> Encoder for Quadrature<C> {
    fn sample(&mut self, dt: f32) -> Option<(f32, f32)> {
        let now = self.counter.count();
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

#[cfg(test)]
mod tests {
    use core::cell::Cell;

    use super::*;

    struct Counter<'a>(&'a Cell<u16>);
    impl QuadratureCounter for Counter<'_> {
        fn count(&self) -> u16 {
            self.0.get()
        }
    }

    #[test]
    fn counts_through_the_wrap_in_both_directions() {
        let raw = Cell::new(0xFFF0);
        let mut q = Quadrature::new(Counter(&raw));
        let rad = core::f32::consts::TAU / COUNTS_PER_REV;
        raw.set(0x0010); // +32 counts across the wrap
        let (angle, speed) = q.sample(0.001).unwrap();
        assert!((angle - 32.0 * rad).abs() < 1e-7 && (speed - 32.0 * rad / 0.001).abs() < 1e-3);
        raw.set(0xFFE0); // -48 counts back across it
        let (angle, speed) = q.sample(0.001).unwrap();
        assert!((angle + 16.0 * rad).abs() < 1e-7 && speed < 0.0);
        assert_eq!(q.sample(0.0).map(|(_, s)| s), Some(0.0), "no time, no speed");
    }

    #[test]
    fn a_quarter_joint_turn_is_a_quarter_of_the_counts() {
        let raw = Cell::new(0);
        let mut q = Quadrature::new(Counter(&raw));
        let mut angle = 0.0;
        // 50,000 counts in steps of 40, wrapping the 16-bit counter.
        for _ in 0..1250 {
            raw.set(raw.get().wrapping_add(40));
            angle = q.sample(0.001).unwrap().0;
        }
        assert!((angle - core::f32::consts::FRAC_PI_2).abs() < 1e-4, "{angle}");
    }
}
