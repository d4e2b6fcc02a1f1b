//! `brain-node`: the brain as a Linux process on the SocketCAN robot bus.
//!
//! `brain-node --modules 9 --bus vcan0`: the brain's control period starts when the estimator's
//! body state of the last module arrives (host-sim sends the body states head to tail at the control
//! rate, so the brain follows the simulator's time, as it would follow a motion-capture feed, and
//! the simulator waits for the period's Sync before it steps on).
//!
//! `--posture l-shape-7` (a name from `postures/` or a file) starts that posture at its `start_s`
//! (and releases it at its `release_s`, if any), counted in periods from the first body state, with
//! the yaw axis standing still as in `PostureFile::sil_config`; the planner's end (Done, Released,
//! Aborted) goes to stderr, as does every change of the chain it drives (a node lost, one that
//! rejoins, the chain found at boot).
//!
//! `--policy FILE` runs that signed policy blob instead of the serpenoid (with `--hz 50`, the rate
//! policies are trained at), as a brain that found it in its flash at boot; `--policy-key FILE`
//! is the public key it trusts (`snake keygen`'s `policy.pub`; default: the development key).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use snake_brain::{Brain, BrainConfig, Posture, Status};
use snake_sil::faulty::{FaultArgs, FaultySender};
use snake_sil::posture::{PostureFile, PostureFileError, report_moves};
use snake_sil::runner::BrainRunner;
use snake_sil::socketcan_bus::SocketCanBus;

/// The brain on SocketCAN.
#[derive(Debug, Parser)]
#[command(name = "brain-node", version)]
struct Args {
    /// Modules in the robot (with --discover: what the brain assumes until it finds its chain).
    #[arg(long, value_parser = clap::value_parser!(u8).range(4..=63))]
    modules: u8,
    /// Find the chain from the joint nodes' heartbeats at boot, and grow it when a node beyond it
    /// appears.
    #[arg(long)]
    discover: bool,
    /// Robot-bus interface.
    #[arg(long, default_value = "vcan0")]
    bus: String,
    /// Control rate, Hz: the rate of the body states.
    #[arg(long, default_value_t = 100)]
    hz: u32,
    /// A posture file to run on the pitch axis (a name from the shipped postures or a path); the yaw
    /// axis then stands still.
    #[arg(long)]
    posture: Option<String>,
    /// No line-of-sight steering of the serpenoid.
    #[arg(long)]
    no_steering: bool,
    /// The path the steered serpenoid follows: `straight` or `arc:RADIUS_M`.
    #[arg(long, default_value = "straight")]
    course: snake_brain::Path,
    /// A signed policy blob to run instead of the serpenoid.
    #[arg(long)]
    policy: Option<PathBuf>,
    /// The public key the policy must be signed with (64 hex digits in a file); default: the
    /// development key.
    #[arg(long)]
    policy_key: Option<PathBuf>,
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

/// A posture waiting for its start.
struct Pending {
    name: String,
    /// The first period at or after the file's `start_s`.
    period: u32,
    posture: Posture,
    /// The first period at or after its `release_s`, if it has one.
    release: Option<u32>,
}

/// The first period at or after `seconds`, less a nanosecond: a time on a period boundary must not
/// slip a period to rounding (the in-process run acts on that period).
fn period_at(seconds: f64, hz: u32) -> u32 {
    (seconds * f64::from(hz) - 1e-9).ceil() as u32
}

/// The key in `path`, or the development key.
fn trusted(path: Option<&Path>) -> Result<snake_policy::PolicyKey, String> {
    let Some(path) = path else { return Ok(snake_policy::PolicyKey::DEVELOPMENT) };
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    snake_policy::signed::parse_hex32(&text)
        .map(snake_policy::PolicyKey)
        .ok_or_else(|| format!("{}: expected a public key: 64 hex digits", path.display()))
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let modules = usize::from(args.modules);
    let hz = args.hz.max(1);
    let file = args.posture.as_deref().map(PostureFile::find).transpose()?;
    let mut pending = match &file {
        Some(f) => Some(Pending {
            name: f.name.clone(),
            period: period_at(f.start_s, hz),
            posture: f.posture_for(modules)?,
            release: f.release_s.map(|s| period_at(s, hz)),
        }),
        None => None,
    };
    let cfg = file.map_or_else(|| snake_sil::SilConfig::new(modules), |f| f.sil_config());
    let gait = cfg.gait;
    let brain = Brain::new(BrainConfig {
        modules: args.modules,
        discover: args.discover,
        gait,
        lost_after: 5,
        steering: cfg
            .steering
            .filter(|_| !args.no_steering)
            .map(|s| snake_brain::Steering { path: args.course, ..s }),
        policy_key: trusted(args.policy_key.as_deref())?,
        robot_secret: snake_protocol::auth::RobotSecret::DEVELOPMENT,
        body: snake_sil::lockstep::body_geometry(&cfg.spec),
    });
    let robot =
        FaultySender::new(SocketCanBus::open(&args.bus)?, args.faults.faults()?, args.faults.fault_seed);
    let mut runner = BrainRunner::new(brain, robot);
    if let Some(path) = &args.policy {
        let blob = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        runner.load_policy(&blob).map_err(|e| format!("{}: refused: {e:?}", path.display()))?;
    }
    let period = 1.0 / hz as f32;
    let mut periods = 0u32;
    let mut status = runner.brain.planner().status();
    let mut release = pending.as_ref().and_then(|p| p.release);
    let mut chain = runner.brain.observed().chain;
    loop {
        if runner.pump_until_period(Duration::from_millis(50))? {
            let t = periods as f32 * period;
            if let Some(p) = pending.take_if(|p| periods >= p.period) {
                runner.brain.start_posture(p.posture).map_err(PostureFileError::Posture)?;
                eprintln!("brain-node: posture {} started at {t:.2} s", p.name);
            }
            if pending.is_none() && release.take_if(|r| periods >= *r).is_some() {
                // A robot that rolled since has nothing to release: the brain goes on.
                match runner.brain.release_posture() {
                    Ok(()) => eprintln!("brain-node: posture released at {t:.2} s"),
                    Err(e) => eprintln!("brain-node: posture not released at {t:.2} s: {e:?}"),
                }
            }
            runner.period(t)?;
            periods += 1;
            let now = runner.brain.planner().status();
            if now != status && matches!(now, Status::Done | Status::Released | Status::Aborted(_)) {
                eprintln!(
                    "brain-node: posture {now:?} at {t:.2} s\n{}",
                    report_moves(runner.brain.planner()).trim_end()
                );
            }
            status = now;
            let formed = runner.brain.observed().chain;
            if formed != chain {
                eprintln!("brain-node: chain at {t:.2} s: {formed}");
                chain = formed;
            }
        } else if periods == 0 {
            // Waiting for the simulator: say the brain is there.
            runner.heartbeat()?;
        }
    }
}
