//! `snake replay`: a candump log sent again onto a SocketCAN interface at its recorded pace, as
//! can-utils' canplayer does (a log of `snake run` replayed to a real robot's bus, or to a
//! candump/Wireshark capture).

use std::path::PathBuf;

use snake_sil::hub::Delivery;
use snake_sil::record::parse_candump;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The candump log (`snake run` writes target/snake-run/robot-bus.log).
    log: PathBuf,
    /// The interface to send on (`vcan0`, `can0`).
    #[arg(long)]
    bus: String,
    /// Replay only the frames logged on this interface (default: all).
    #[arg(long)]
    iface: Option<String>,
    /// Pace: 2 replays twice as fast as recorded.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    if !(args.speed.is_finite() && args.speed > 0.0) {
        return Err(crate::error::Error::input(format!("--speed {}: must be positive", args.speed)));
    }
    let text = std::fs::read_to_string(&args.log).map_err(|e| format!("{}: {e}", args.log.display()))?;
    let log: Vec<Delivery> = parse_candump(&text)
        .map_err(|e| format!("{}: {e}", args.log.display()))?
        .into_iter()
        .filter(|(iface, _)| args.iface.as_ref().is_none_or(|i| i == iface))
        .map(|(_, d)| d)
        .collect();
    let sent = send(&log, args)?;
    let seconds = log.last().zip(log.first()).map_or(0.0, |(l, f)| l.at - f.at);
    println!("replayed {sent} frames ({seconds:.2} s recorded) onto {}", args.bus);
    Ok(())
}

#[cfg(target_os = "linux")]
fn send(log: &[Delivery], args: &Args) -> Result<usize, String> {
    use std::time::{Duration, Instant};

    let mut bus =
        snake_sil::socketcan_bus::SocketCanBus::open(&args.bus).map_err(|e| format!("{}: {e}", args.bus))?;
    let start = Instant::now();
    snake_sil::replay::replay(log, &mut bus, |t| {
        let due = start + Duration::from_secs_f64(t / args.speed);
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
    })
    .map_err(|e| format!("{}: {e}", args.bus))
}

#[cfg(not(target_os = "linux"))]
fn send(_: &[Delivery], _: &Args) -> Result<usize, String> {
    Err("replay onto a bus needs Linux SocketCAN".into())
}
