//! A residual actor's base alone, the zero action, evaluated as `snake eval` evaluates a policy:
//! what a residual actor starts from (docs/reconfiguration.md, Residual actors).
//!
//! `cargo run --release -p snake-tools --example residual_base -- --faults random --randomise 1
//! --episodes 20 --seed 1000` gives the figure for experiment 7's unseen draws.

use clap::Parser;
use snake_env::{SnakeEnv, Task};

#[derive(Parser)]
struct Args {
    #[command(flatten)]
    task: Task,
    /// Episodes.
    #[arg(long, default_value_t = 20)]
    episodes: u64,
    /// Seed of the first episode; episode k uses seed + k.
    #[arg(long, default_value_t = 1000)]
    seed: u64,
}

fn main() -> Result<(), String> {
    let args = Args::parse();
    let config = Task { residual: true, ..args.task }.config().map_err(|e| e.to_string())?;
    let mut env = SnakeEnv::new(config).map_err(|e| e.to_string())?;
    let zero = vec![0.0; env.layout().action_len()];
    let (mut lasted, mut speed) = (0, 0.0);
    println!("seed  end         speed m/s  energy J  faults");
    for seed in args.seed..args.seed + args.episodes {
        env.reset(seed).map_err(|e| e.to_string())?;
        while env.step(&zero).end.is_none() {}
        let e = env.episode();
        lasted += u32::from(!e.end.is_some_and(|end| end.is_failure()));
        speed += e.forward_speed;
        println!(
            "{seed:>4}  {:<10}  {:>9.3}  {:>8.1}  {}",
            format!("{:?}", e.end.unwrap_or(snake_env::End::TimeLimit)),
            e.forward_speed,
            e.energy,
            e.faults.len()
        );
    }
    let n = args.episodes.max(1) as f64;
    println!("success {:.0} %, forward speed {:.3} m/s", 100.0 * f64::from(lasted) / n, speed / n);
    Ok(())
}
