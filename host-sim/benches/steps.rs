//! Steps per second and realtime factor of the simulator for N = 5, 9, 11, both ground models, dt
//! 1 ms and 5 ms, under the built-in gait, and what the armature costs the fast model (9 modules,
//! 1 ms, with and without, in the same run): `cargo bench -p snake-sim`.
//!
//! `cargo bench -p snake-sim -- --only SECONDS` runs the fast model alone (9 modules, 1 ms) for
//! SECONDS: what an instruction counter such as callgrind measures, where the machine's load
//! moves the timings (docs/sim.md).

use std::time::Instant;

use snake_sim::gait::{GaitDriver, Serpenoid};
use snake_sim::run::run_gait;
use snake_sim::{GroundModel, RobotSpec, Sim};

/// Simulated seconds per measurement.
const SECONDS: f64 = 4.0;

/// Steps per second of `spec` under the built-in gait over `seconds`, the realtime factor, and
/// its mean speed.
fn measure(spec: RobotSpec, seconds: f64) -> Option<(f64, f64, f32)> {
    let mut sim = Sim::new(spec).ok()?;
    let start = Instant::now();
    let (summary, _) = run_gait(&mut sim, &GaitDriver::new(Serpenoid::default()), seconds, 1.0, |_| {});
    let wall = start.elapsed().as_secs_f64();
    Some((sim.steps() as f64 / wall, seconds / wall, summary.mean_speed))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--only") {
        let Some(seconds) = args.get(i + 1).and_then(|s| s.parse::<f64>().ok()).filter(|s| *s > 0.0) else {
            eprintln!("--only takes the simulated seconds to run, a positive number");
            std::process::exit(2);
        };
        let spec = RobotSpec { modules: 9, dt: 0.001, ..RobotSpec::default() };
        if let Some((steps, _, speed)) = measure(spec, seconds) {
            println!("fast, 9 modules, 1 ms, {seconds} s: {steps:.0} steps/s, {speed:.3} m/s");
        }
        return;
    }
    println!(
        "{:>7} {:>7} {:>5} {:>11} {:>9} {:>10}",
        "modules", "ground", "dt", "steps/s", "realtime", "speed m/s"
    );
    for ground in [GroundModel::Fast, GroundModel::Wheels] {
        for dt in [0.001, 0.005] {
            for modules in [5, 9, 11] {
                let spec = RobotSpec { modules, ground, dt, ..RobotSpec::default() };
                let Some((steps, realtime, speed)) = measure(spec, SECONDS) else { continue };
                let name = if ground == GroundModel::Fast { "fast" } else { "wheels" };
                println!(
                    "{modules:>7} {name:>7} {:>3}ms {steps:>11.0} {realtime:>8.1}x {speed:>10.3}",
                    dt * 1e3
                );
            }
        }
    }
    let fast9 = RobotSpec { modules: 9, dt: 0.001, ..RobotSpec::default() };
    let with = measure(fast9.clone(), SECONDS).map_or(0.0, |m| m.0);
    let without = measure(RobotSpec { armature: 0.0, ..fast9 }, SECONDS).map_or(0.0, |m| m.0);
    println!(
        "armature: fast, 9 modules, 1 ms: {with:.0} steps/s with it, {without:.0} without ({:.0} %)",
        100.0 * with / without
    );
}
