//! `snake bench sil`: the firmware in the loop against host-sim alone.

use std::time::Instant;

use snake_sil::{Sil, SilConfig};
use snake_sim::Sim;
use snake_sim::gait::GaitDriver;
use snake_sim::run::run_gait;

use super::median;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Modules in the robot.
    #[arg(long, default_value_t = 9, value_parser = clap::value_parser!(u8).range(4..=63))]
    modules: u8,
    /// Simulated seconds per run.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Runs of each, the median is reported.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=21))]
    runs: u32,
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let &Args { modules, seconds, runs } = args;
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(crate::error::Error::input(format!("--seconds {seconds}: must be positive")));
    }
    let cfg = SilConfig::new(usize::from(modules));
    let (mut alone, mut sil) = (Vec::new(), Vec::new());
    let mut load = 0.0;
    for _ in 0..runs {
        let mut sim = Sim::new(cfg.spec.clone()).map_err(|e| e.to_string())?;
        let start = Instant::now();
        run_gait(&mut sim, &GaitDriver::new(cfg.gait), seconds, 1.0, |_| {});
        alone.push(seconds / start.elapsed().as_secs_f64());

        let mut run = Sil::new(cfg.clone()).map_err(|e| e.to_string())?;
        let start = Instant::now();
        let report = run.run(seconds, |_| {}).map_err(|e| e.to_string())?;
        sil.push(seconds / start.elapsed().as_secs_f64());
        load = report.robot_load;
    }
    let (alone, sil) = (median(alone), median(sil));
    println!("{modules} modules, {seconds} s simulated, dt {} ms, median of {runs} runs", cfg.spec.dt * 1e3);
    println!("host-sim alone (built-in gait)      {alone:>8.1}x realtime");
    println!(
        "firmware in the loop (in-process)   {sil:>8.1}x realtime  ({:.0} % of host-sim alone)",
        sil / alone * 100.0
    );
    println!(
        "robot-bus load at {} Hz              {:>8.1} % of {} kbit/s",
        cfg.control_hz,
        load * 100.0,
        cfg.robot_bitrate / 1000
    );
    Ok(())
}
