//! `brain-node`: the brain as a Linux process on the SocketCAN robot bus.
//!
//! `brain-node --modules 9 --bus vcan0`: the brain's control period starts when the estimator's
//! body state of module 1 arrives (host-sim sends the body states at the control rate, so the
//! brain follows the simulator's time, as it would follow a motion-capture feed).

use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use snake_brain::{Brain, BrainConfig};
use snake_sil::faulty::{FaultArgs, FaultySender};
use snake_sil::runner::BrainRunner;
use snake_sil::socketcan_bus::SocketCanBus;

/// The brain on SocketCAN.
#[derive(Debug, Parser)]
#[command(name = "brain-node", version)]
struct Args {
    /// Modules in the robot.
    #[arg(long, value_parser = clap::value_parser!(u8).range(4..=63))]
    modules: u8,
    /// Robot-bus interface.
    #[arg(long, default_value = "vcan0")]
    bus: String,
    /// Control rate, Hz: the rate of the body states.
    #[arg(long, default_value_t = 100)]
    hz: u32,
    /// Faults the brain injects into what it sends on the robot bus.
    #[command(flatten)]
    faults: FaultArgs,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("brain-node: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let gait = snake_sil::lockstep::brain_gait(&snake_sil::SilConfig::new(usize::from(args.modules)).gait);
    let brain = Brain::new(BrainConfig { modules: args.modules, gait, lost_after: 5 });
    let robot =
        FaultySender::new(SocketCanBus::open(&args.bus)?, args.faults.faults()?, args.faults.fault_seed);
    let mut runner = BrainRunner::new(brain, robot);
    let period = 1.0 / args.hz.max(1) as f32;
    let mut periods = 0u32;
    loop {
        if runner.pump_until_period(Duration::from_millis(50))? {
            runner.period(periods as f32 * period)?;
            periods += 1;
        } else if periods == 0 {
            // Waiting for the simulator: say the brain is there.
            runner.heartbeat()?;
        }
    }
}
