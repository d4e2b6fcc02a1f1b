//! Steps per second and realtime factor of the simulator for N = 5, 9, 11, both ground models, dt
//! 1 ms and 5 ms, under the built-in gait, and what the armature costs the fast model (9 modules,
//! 1 ms, with and without, in the same run): `cargo bench -p snake-sim`.

use std::time::Instant;

use snake_sim::gait::{GaitDriver, Serpenoid};
use snake_sim::run::run_gait;
use snake_sim::{GroundModel, RobotSpec, Sim};

/// Simulated seconds per measurement.
const SECONDS: f64 = 4.0;

/// Steps per second of `spec` under the built-in gait, and its mean speed.
fn measure(spec: RobotSpec) -> Option<(f64, f64, f32)> {
    let mut sim = Sim::new(spec).ok()?;
    let start = Instant::now();
    let (summary, _) = run_gait(&mut sim, &GaitDriver::new(Serpenoid::default()), SECONDS, 1.0, |_| {});
    let wall = start.elapsed().as_secs_f64();
    Some((sim.steps() as f64 / wall, SECONDS / wall, summary.mean_speed))
}

fn main() {
    println!(
        "{:>7} {:>7} {:>5} {:>11} {:>9} {:>10}",
        "modules", "ground", "dt", "steps/s", "realtime", "speed m/s"
    );
    for ground in [GroundModel::Fast, GroundModel::Wheels] {
        for dt in [0.001, 0.005] {
            for modules in [5, 9, 11] {
                let spec = RobotSpec { modules, ground, dt, ..RobotSpec::default() };
                let Some((steps, realtime, speed)) = measure(spec) else { continue };
                let name = if ground == GroundModel::Fast { "fast" } else { "wheels" };
                println!(
                    "{modules:>7} {name:>7} {:>3}ms {steps:>11.0} {realtime:>8.1}x {speed:>10.3}",
                    dt * 1e3
                );
            }
        }
    }
    let fast9 = RobotSpec { modules: 9, dt: 0.001, ..RobotSpec::default() };
    let with = measure(fast9.clone()).map_or(0.0, |m| m.0);
    let without = measure(RobotSpec { armature: 0.0, ..fast9 }).map_or(0.0, |m| m.0);
    println!(
        "armature: fast, 9 modules, 1 ms: {with:.0} steps/s with it, {without:.0} without ({:.0} %)",
        100.0 * with / without
    );
}
