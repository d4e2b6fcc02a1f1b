//! Steps per second and realtime factor of the simulator for N = 5, 9, 11, both ground models, dt
//! 1 ms and 5 ms, under the built-in gait: `cargo bench -p snake-sim`.

use std::time::Instant;

use snake_sim::gait::{GaitDriver, Serpenoid};
use snake_sim::run::run_gait;
use snake_sim::{GroundModel, RobotSpec, Sim};

/// Simulated seconds per measurement.
const SECONDS: f64 = 4.0;

fn main() {
    println!(
        "{:>7} {:>7} {:>5} {:>11} {:>9} {:>10}",
        "modules", "ground", "dt", "steps/s", "realtime", "speed m/s"
    );
    for ground in [GroundModel::Fast, GroundModel::Wheels] {
        for dt in [0.001, 0.005] {
            for modules in [5, 9, 11] {
                let spec = RobotSpec { modules, ground, dt, ..RobotSpec::default() };
                let Ok(mut sim) = Sim::new(spec) else { continue };
                let start = Instant::now();
                let (summary, _) =
                    run_gait(&mut sim, &GaitDriver::new(Serpenoid::default()), SECONDS, 1.0, |_| {});
                let wall = start.elapsed().as_secs_f64();
                let name = if ground == GroundModel::Fast { "fast" } else { "wheels" };
                println!(
                    "{modules:>7} {name:>7} {:>3}ms {:>11.0} {:>8.1}x {:>10.3}",
                    dt * 1e3,
                    sim.steps() as f64 / wall,
                    SECONDS / wall,
                    summary.mean_speed
                );
            }
        }
    }
}
