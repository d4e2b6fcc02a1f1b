//! Cost of one full control tick: shaper, both loops, gain schedules, notch, limiter, fault checks.
//! `cargo bench -p snake-joint`. Prints the median of several runs; the Cortex-M4 instruction count
//! comes from the QEMU image.
// Host-only tool: the firmware's no-panic lints guard data from the bus, not this.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use std::hint::black_box;
use std::time::Instant;

use snake_joint::{Command, Joint, JointConfig, Node, NodeConfig, Sensor};
use snake_protocol::ModuleId;

const DT: f32 = 0.005;
const TICKS: usize = 200_000;
const RUNS: usize = 7;

/// Readings of a joint swinging through a sine: every branch of the loops stays live.
fn readings() -> Vec<Sensor> {
    (0..4096)
        .map(|i| {
            let t = i as f32 * DT;
            Sensor { angle: 0.3 * (2.0 * t).sin(), speed: 0.6 * (2.0 * t).cos(), current: 1.0 }
        })
        .collect()
}

fn median_ns_per_tick(mut run: impl FnMut() -> f32) -> f64 {
    let mut times: Vec<f64> = (0..RUNS)
        .map(|_| {
            let start = Instant::now();
            black_box(run());
            start.elapsed().as_nanos() as f64 / TICKS as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[RUNS / 2]
}

fn main() {
    let sensors = readings();
    let config =
        JointConfig { notch_hz: 40.0, notch_width_hz: 10.0, stuck_torque: 10.0, ..JointConfig::default() };

    let joint_ns = median_ns_per_tick(|| {
        let mut joint = Joint::new(config, DT);
        joint.tick(Some(sensors[0]));
        joint.command(Command::Position { target: 0.4, speed: None, feedforward: 0.0 }).unwrap();
        let mut sum = 0.0;
        for i in 0..TICKS {
            if i % 400 == 0 {
                let target = if i % 800 == 0 { -0.4 } else { 0.4 };
                let _ = joint.command(Command::Position { target, speed: None, feedforward: 0.0 });
            }
            sum += joint.tick(Some(black_box(sensors[i % sensors.len()]))).torque;
        }
        sum
    });

    let node_ns = median_ns_per_tick(|| {
        let id = ModuleId::new(3).unwrap();
        let secret = snake_protocol::auth::RobotSecret::DEVELOPMENT.module(id);
        let mut node = Node::new(NodeConfig { id, dt: DT, heartbeat_s: 0.1, secret, boot_salt: 0 }, config);
        let mut sum = 0.0;
        for i in 0..TICKS {
            let s = sensors[i % sensors.len()];
            sum += node.tick(black_box([Some(s), Some(s)]))[0];
            while node.poll_transmit().is_some() {}
        }
        sum
    });

    println!("joint control tick (position mode, notch on): {joint_ns:.1} ns/tick");
    println!(
        "node tick (both joints, watchdog, publication):  {node_ns:.1} ns/tick ({:.2} x one joint)",
        node_ns / joint_ns
    );
    println!("at 200 Hz one joint uses {:.4} % of a core of this machine", joint_ns * 200.0 / 1e9 * 100.0);
}
