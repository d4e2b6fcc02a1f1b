//! One joint against the simple plant: step response, shaper, modes, limits and fault detection.

use snake_protocol::{Fault, Limit, Mode};

use super::plant::{Plant, PlantFault};
use crate::{Command, Joint, JointConfig};

const DEG: f32 = core::f32::consts::PI / 180.0;
/// Control period: 200 Hz, one tick per 5 ms physics step.
const DT: f32 = 0.005;

/// A joint and its plant, stepped together.
struct Rig {
    joint: Joint,
    plant: Plant,
    time: f32,
    trace: Vec<(f32, f32, f32, f32)>, // time, angle, speed, torque
}

impl Rig {
    fn new(config: JointConfig, inertia: f32) -> Self {
        let mut rig =
            Self { joint: Joint::new(config, DT), plant: Plant::new(inertia), time: 0.0, trace: Vec::new() };
        rig.step(); // the joint learns where it is before the first command
        rig
    }

    fn step(&mut self) -> f32 {
        let out = self.joint.tick(Some(self.plant.sensor()));
        self.plant.apply(out.torque, DT);
        self.time += DT;
        self.trace.push((self.time, self.plant.angle, self.plant.speed, out.torque));
        out.torque
    }

    fn run(&mut self, seconds: f32) {
        for _ in 0..(seconds / DT).round() as usize {
            self.step();
        }
    }
}

/// Overshoot past `target` (fraction of the step from 0) and the time the angle entered
/// ±`band` of `target` for good, measured from `start`.
fn step_metrics(trace: &[(f32, f32, f32, f32)], start: f32, target: f32, band: f32) -> (f32, f32) {
    let peak = trace.iter().map(|t| t.1).fold(f32::MIN, f32::max);
    let overshoot = ((peak - target) / target).max(0.0);
    let last_out = trace.iter().rposition(|t| (t.1 - target).abs() > band).unwrap();
    (overshoot, trace[last_out].0 + DT - start)
}

#[test]
fn a_30_degree_step_settles_with_the_shaper_and_overshoots_without_it() {
    let target = 30.0 * DEG;
    let mut shaped = Rig::new(JointConfig::default(), 0.05);
    let start = shaped.time;
    shaped.joint.command(Command::Position { target, speed: None, feedforward: 0.0 }).unwrap();
    let predicted = shaped.joint.shaper().settle_time(1.0 * DEG);
    shaped.run(4.0);
    let (overshoot, settle) = step_metrics(&shaped.trace, start, target, 1.0 * DEG);
    let final_error = (shaped.plant.angle - target).abs();

    let mut raw = Rig::new(JointConfig { accel_limit: 0.0, ..JointConfig::default() }, 0.05);
    raw.joint.command(Command::Position { target, speed: None, feedforward: 0.0 }).unwrap();
    raw.run(4.0);
    let (raw_overshoot, raw_settle) = step_metrics(&raw.trace, start, target, 1.0 * DEG);

    println!(
        "shaped: overshoot {:.3} %, settles (±1 deg) in {settle:.3} s, predicted {predicted:.3} s, final error {:.4} deg",
        overshoot * 100.0,
        final_error / DEG
    );
    println!("unshaped: overshoot {:.3} %, settles in {raw_settle:.3} s", raw_overshoot * 100.0);
    assert!(final_error < 1.0 * DEG);
    assert!(overshoot < 0.01, "overshoot {overshoot}");
    assert!(raw_overshoot > 2.0 * overshoot, "shaped {overshoot} vs unshaped {raw_overshoot}");
    assert!((settle - predicted).abs() <= 2.0 * DT, "settled at {settle}, predicted {predicted}");
    let max_speed = shaped.trace.iter().map(|t| t.2.abs()).fold(0.0, f32::max);
    assert!(max_speed <= shaped.joint.config().speed_limit, "max speed {max_speed}");
}

#[test]
fn retargeting_mid_motion_settles_on_the_new_target() {
    let mut rig = Rig::new(JointConfig::default(), 0.05);
    rig.joint.command(Command::Position { target: 30.0 * DEG, speed: None, feedforward: 0.0 }).unwrap();
    rig.run(0.3);
    rig.joint.command(Command::Position { target: -10.0 * DEG, speed: None, feedforward: 0.0 }).unwrap();
    let start = rig.time;
    let predicted = rig.joint.shaper().settle_time(1.0 * DEG);
    rig.run(4.0);
    let last_out = rig.trace.iter().rposition(|t| (t.1 + 10.0 * DEG).abs() > 1.0 * DEG).unwrap();
    let settle = rig.trace[last_out].0 + DT - start;
    assert!((rig.plant.angle + 10.0 * DEG).abs() < 0.2 * DEG);
    assert!((settle - predicted).abs() <= 2.0 * DT, "settled at {settle}, predicted {predicted}");
}

#[test]
fn speed_mode_ramps_and_holds_the_speed() {
    let mut rig = Rig::new(JointConfig::default(), 0.05);
    rig.joint.command(Command::Speed { speed: 0.5, feedforward: 0.0 }).unwrap();
    rig.run(0.8);
    assert!((rig.plant.speed - 0.5).abs() < 0.02, "speed {}", rig.plant.speed);
    let too_fast = rig.joint.command(Command::Speed { speed: 2.0, feedforward: 0.0 });
    assert!(too_fast.is_err());
}

#[test]
fn mode_switches_are_bumpless() {
    let mut rig = Rig::new(JointConfig::default(), 0.05);
    rig.joint.command(Command::Torque(2.0)).unwrap();
    rig.run(0.1);
    let before = rig.step();
    let angle = rig.plant.angle;
    rig.joint.command(Command::Position { target: angle, speed: None, feedforward: 0.0 }).unwrap();
    let after = rig.step();
    assert!((after - before).abs() < 0.5, "torque jumped from {before} to {after}");
}

#[test]
fn stuck_joint_is_flagged_within_100_ms() {
    for command in
        [Command::Position { target: 20.0 * DEG, speed: None, feedforward: 0.0 }, Command::Torque(4.0)]
    {
        let mut rig = Rig::new(JointConfig::default(), 0.05);
        rig.plant.fault = PlantFault::Stuck;
        rig.joint.command(command).unwrap();
        let start = rig.time;
        while !rig.joint.faults().contains(Fault::Stuck) && rig.time - start < 1.0 {
            rig.step();
        }
        let flagged_after = rig.time - start;
        assert!(flagged_after <= 0.1, "{command:?}: stuck flagged after {flagged_after} s");
        assert_eq!(rig.joint.mode(), Mode::Off);
        assert_eq!(rig.step(), 0.0);
    }
}

#[test]
fn a_joint_holding_still_on_target_is_not_stuck() {
    let mut rig = Rig::new(JointConfig::default(), 0.05);
    rig.joint.command(Command::Position { target: 10.0 * DEG, speed: None, feedforward: 0.0 }).unwrap();
    rig.run(2.0);
    rig.plant.fault = PlantFault::Stuck;
    rig.run(1.0);
    assert!(rig.joint.faults().is_empty(), "{:?}", rig.joint.faults());
}

#[test]
fn unpowered_joint_is_flagged_within_100_ms() {
    let mut rig = Rig::new(JointConfig::default(), 0.05);
    rig.plant.fault = PlantFault::Unpowered;
    rig.joint.command(Command::Torque(2.0)).unwrap();
    let start = rig.time;
    while !rig.joint.faults().contains(Fault::Unpowered) && rig.time - start < 1.0 {
        rig.step();
    }
    assert!(rig.time - start <= 0.1, "unpowered flagged after {} s", rig.time - start);

    let mut healthy = Rig::new(JointConfig::default(), 0.05);
    healthy.joint.command(Command::Torque(2.0)).unwrap();
    healthy.run(0.3);
    assert!(!healthy.joint.faults().contains(Fault::Unpowered));
}

#[test]
fn torque_mode_respects_the_speed_limit_and_brakes_before_the_range_end() {
    let mut rig = Rig::new(JointConfig::default(), 0.05);
    rig.joint.command(Command::Torque(6.0)).unwrap();
    rig.run(2.0);
    // No mechanical stop in this plant: the soft limit alone brakes the joint before the end.
    let range = rig.joint.config().range;
    let peak = rig.trace.iter().map(|t| t.1).fold(f32::MIN, f32::max);
    assert!(peak <= range + 0.25 * DEG, "peak {} deg beyond {} deg", peak / DEG, range / DEG);
    assert!(rig.joint.limits().contains(Limit::Range));
    // The governor holds the speed at the limit, to float precision (1e-4 rad/s = 0.006 deg/s).
    let max_speed = rig.trace.iter().map(|t| t.2.abs()).fold(0.0, f32::max);
    assert!(max_speed <= rig.joint.config().speed_limit + 1e-4, "max speed {max_speed}");
}

#[test]
fn nan_commands_are_refused_and_sensor_loss_latches() {
    let mut rig = Rig::new(JointConfig::default(), 0.05);
    assert!(rig.joint.command(Command::Torque(f32::NAN)).is_err());
    assert!(rig.joint.command(Command::Position { target: 1.0, speed: None, feedforward: 0.0 }).is_err());
    rig.joint.command(Command::Torque(1.0)).unwrap();
    for _ in 0..3 {
        assert_eq!(rig.joint.tick(None).torque, 0.0);
    }
    assert!(rig.joint.faults().contains(Fault::SensorInvalid));
    assert!(rig.joint.command(Command::Torque(1.0)).is_err());
    rig.joint.clear_faults();
    rig.joint.command(Command::Torque(1.0)).unwrap();
}

#[test]
fn a_joint_pushed_towards_its_next_target_starts_the_move_from_where_it_is() {
    let start = |next: f32| {
        let mut rig = Rig::new(JointConfig::default(), 0.05);
        rig.joint.command(Command::Position { target: 0.0, speed: None, feedforward: 0.0 }).unwrap();
        rig.run(0.5);
        // A load (a neighbour lifting the body) has pushed the joint 15 deg off its reference.
        rig.plant.angle = 15.0 * DEG;
        rig.step();
        rig.joint.command(Command::Position { target: next, speed: None, feedforward: 0.0 }).unwrap();
        rig.joint.shaper().reference().position / DEG
    };
    // Towards 20 deg, the move starts at 15: planned from the old reference, the joint would be
    // dragged back to 0 first.
    assert!((start(20.0 * DEG) - 15.0).abs() < 0.5, "{}", start(20.0 * DEG));
    // Away from where it was pushed, the move starts from the reference as usual.
    assert!(start(-20.0 * DEG).abs() < 0.01, "{}", start(-20.0 * DEG));
}
