//! A fixed closed-loop scenario whose torques must come out with the same bits on every target:
//! the x86 tests and the Cortex-M4 image under QEMU run it and compare with `golden/tick.txt`.
//!
//! One joint in Position mode, with the notch on, steps to 20 deg and back against a rigid joint
//! (inertia 0.05 kg m², damping 1.1 N m s/rad) integrated with plain f32 arithmetic, which IEEE 754
//! makes identical everywhere; the controller's own transcendental functions are micromath's.

use crate::{Command, Joint, JointConfig, Sensor};

/// Control ticks in the scenario.
pub const TICKS: usize = 600;
/// Every how many ticks a torque is printed.
pub const EVERY: usize = 25;
const DT: f32 = 0.005;
const INERTIA: f32 = 0.05;
const DAMPING: f32 = 1.1;
const TARGET: f32 = 0.349_065_85;

/// The scenario's joint and plant.
#[derive(Debug)]
pub struct GoldenRun {
    /// The controller under test.
    pub joint: Joint,
    angle: f32,
    speed: f32,
    /// Torque of the last tick; the motor draws current for it.
    torque: f32,
    tick: usize,
}

impl Default for GoldenRun {
    fn default() -> Self {
        let config = JointConfig { notch_hz: 40.0, notch_width_hz: 10.0, ..JointConfig::default() };
        Self { joint: Joint::new(config, DT), angle: 0.0, speed: 0.0, torque: 0.0, tick: 0 }
    }
}

impl GoldenRun {
    /// The command due at this tick, if any: the step out, and at half time the step back.
    pub fn command(&self) -> Option<Command> {
        let target = match self.tick {
            1 => TARGET,
            t if t == TICKS / 2 => 0.0,
            _ => return None,
        };
        Some(Command::Position { target, speed: None, feedforward: 0.0 })
    }

    /// This tick's sensor reading.
    pub fn sensor(&self) -> Sensor {
        Sensor {
            angle: self.angle,
            speed: self.speed,
            current: self.torque / self.joint.config().torque_constant,
        }
    }

    /// Applies `torque` for one tick.
    pub fn advance(&mut self, torque: f32) {
        self.torque = torque;
        let h = DT / 10.0;
        for _ in 0..10 {
            self.speed += h * (torque - DAMPING * self.speed) / INERTIA;
            self.angle += h * self.speed;
        }
        self.tick += 1;
    }

    /// Runs the whole scenario, calling `report(tick, torque bits)` every [`EVERY`] ticks.
    pub fn run(mut self, mut report: impl FnMut(usize, u32)) {
        for i in 0..TICKS {
            if let Some(c) = self.command() {
                // The scenario's targets are within range and the joint is healthy.
                let _ = self.joint.command(c);
            }
            let out = self.joint.tick(Some(self.sensor()));
            if i % EVERY == 0 {
                report(i, out.torque.to_bits());
            }
            self.advance(out.torque);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The x86 build's bits are the ones the Cortex-M4 image must print under QEMU
    /// (`.ci/qemu-test.sh` compares both with this file). `SNAKE_BLESS=1` rewrites it after a
    /// deliberate change of the arithmetic.
    #[test]
    fn the_tick_gives_the_golden_bits() {
        let mut lines = Vec::new();
        GoldenRun::default().run(|i, bits| lines.push(format!("joint {i} {bits:08x}")));
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/golden/tick.txt");
        if std::env::var_os("SNAKE_BLESS").is_some() {
            std::fs::write(path, lines.join("\n") + "\n").unwrap();
            return;
        }
        let expected = std::fs::read_to_string(path).unwrap();
        assert_eq!(lines, expected.lines().collect::<Vec<_>>(), "{path}");
    }

    /// The scenario exercises the controller: it reaches the target and comes back.
    #[test]
    fn the_scenario_reaches_the_target() {
        let mut run = GoldenRun::default();
        let mut peak = 0.0f32;
        for _ in 0..TICKS / 2 {
            if let Some(c) = run.command() {
                run.joint.command(c).unwrap();
            }
            let out = run.joint.tick(Some(run.sensor()));
            run.advance(out.torque);
            peak = peak.max(run.angle);
        }
        assert!((peak - TARGET).abs() < 0.02, "peak {peak}");
    }
}
