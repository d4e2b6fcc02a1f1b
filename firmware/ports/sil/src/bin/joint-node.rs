//! `joint-node`: one module's joint firmware as a Linux process on SocketCAN buses.
//!
//! `joint-node --id 3 --bus vcan0 --plant vcan1`: the node ticks once per sensor frame from the
//! plant link and answers it; everything it does is `snake_joint::Node`'s.

use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use snake_joint::{JointConfig, Node, NodeConfig};
use snake_protocol::{Function, ID_MAX, ModuleId};
use snake_sil::faulty::{FaultArgs, FaultySender};
use snake_sil::runner::JointRunner;
use snake_sil::socketcan_bus::SocketCanBus;

/// One module's joint firmware on SocketCAN.
#[derive(Debug, Parser)]
#[command(name = "joint-node", version)]
struct Args {
    /// The module's node id, 1..=63.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=63))]
    id: u8,
    /// Robot-bus interface.
    #[arg(long, default_value = "vcan0")]
    bus: String,
    /// Plant-link interface.
    #[arg(long, default_value = "vcan1")]
    plant: String,
    /// Control period, s: the simulator's physics step.
    #[arg(long, default_value_t = 0.001)]
    dt: f32,
    /// Command watchdog, s: no valid command for this long turns torque off; 0: off (default: the
    /// robot's).
    #[arg(long)]
    watchdog: Option<f32>,
    /// Faults this node injects into what it sends on the robot bus.
    #[command(flatten)]
    faults: FaultArgs,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("joint-node {}: {e}", args.id);
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    if !(args.dt.is_finite() && args.dt > 0.0 && args.dt <= 0.01) {
        return Err(format!("--dt {}: between 0 and 0.01 s", args.dt).into());
    }
    let id = ModuleId::new(args.id).ok_or("--id: 1..=63")?;
    let mut joint = JointConfig::robot();
    if let Some(s) = args.watchdog {
        if !(0.0..=10.0).contains(&s) {
            return Err(format!("--watchdog {s}: 0 to 10 s").into());
        }
        joint.watchdog_s = s;
    }
    // Every process start is a boot: the clock's nanoseconds make its salt.
    let boot_salt = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH)?.as_nanos() as u64;
    let secret = snake_protocol::auth::RobotSecret::DEVELOPMENT.module(id);
    let node = Node::new(NodeConfig { id, dt: args.dt, heartbeat_s: 0.1, secret, boot_salt }, joint);
    let faults = args.faults.faults()?;
    let robot = FaultySender::new(
        SocketCanBus::open(&args.bus)?,
        faults,
        args.faults.fault_seed ^ u64::from(args.id),
    );
    let plant = SocketCanBus::open(&args.plant)?;
    // The module's wiring: only its own sensor frames.
    plant.set_filter(((Function::PlantSensor as u16) << 6) | u16::from(args.id), ID_MAX)?;
    let mut runner = JointRunner::new(node, robot, plant);
    loop {
        runner.pump(Duration::from_millis(50))?;
    }
}
