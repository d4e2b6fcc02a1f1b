//! The subcommands.

mod bench;
mod budget;
mod curves;
mod dbc;
mod decode;
mod eval;
mod gait_search;
mod pareto;
mod posture;
mod quantize;
mod replay;
mod run;
mod sign;
mod train;

use clap::{Parser, Subcommand};

/// What the exit code says (`crate::error::Failure`).
const EXIT_CODES: &str = "Exit codes:
  0  success
  1  a check asked for did not hold (--min-success, --min-speed, a posture missed)
  2  usage: a command line the parser refused
  3  input refused: a spec, blob, posture, log, key or flag value
  4  a file could not be read or written
  5  the run failed: a bus, the simulator or the trainer";

/// Software of a modular snake robot: firmware, policy and simulator.
#[derive(Debug, Parser)]
#[command(name = "snake", version, after_help = EXIT_CODES)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the snake: the joint and brain firmware against the simulated robot, in lockstep.
    Run(run::Args),
    /// Speed figures measured side by side (`snake bench sil`).
    Bench(bench::Args),
    /// Robot-bus load of a running snake, with worst-case bit stuffing.
    Budget(budget::Args),
    /// A candump log decoded into protocol messages.
    Decode(decode::Args),
    /// The robot bus as a DBC database (cantools, SavvyCAN, Wireshark), from the protocol's layouts.
    Dbc(dbc::Args),
    /// Float actor weights (safetensors) -> policy blob, with the quantization report.
    Quantize(quantize::Args),
    /// Train the crawling policy (TD3 or SAC) in the simulator.
    Train(train::Args),
    /// Evaluate a trained policy, float or quantized, for K episodes.
    Eval(eval::Args),
    /// The best serpenoid gait under the joint limits, by grid search.
    GaitSearch(gait_search::Args),
    /// Reward curves of several training runs in one plot.
    Curves(curves::Args),
    /// Learned gaits against a gait search's serpenoids: speed, cost of transport, both fronts.
    Pareto(pareto::Args),
    /// A pitch-axis posture (L-shape, arch, ...) run by the brain's planner, with its plots.
    Posture(posture::Args),
    /// A candump log sent again onto a SocketCAN interface at its recorded pace.
    Replay(replay::Args),
    /// A new key pair for signing policy blobs (`policy.key`, `policy.pub`).
    Keygen(sign::KeygenArgs),
    /// Sign policy blobs in place (the brain runs signed blobs only).
    Sign(sign::SignCommand),
}

impl Command {
    pub fn exec(self) -> Result<(), crate::error::Error> {
        match self {
            Command::Run(args) => run::exec(&args),
            Command::Bench(args) => bench::exec(&args),
            Command::Budget(args) => budget::exec(&args),
            Command::Decode(args) => decode::exec(&args),
            Command::Dbc(args) => dbc::exec(&args),
            Command::Quantize(args) => quantize::exec(&args),
            Command::Train(args) => train::exec(&args),
            Command::Eval(args) => eval::exec(&args),
            Command::Pareto(args) => pareto::exec(&args),
            Command::GaitSearch(args) => gait_search::exec(&args),
            Command::Curves(args) => curves::exec(&args),
            Command::Posture(args) => posture::exec(&args),
            Command::Replay(args) => replay::exec(&args),
            Command::Keygen(args) => sign::keygen(&args),
            Command::Sign(args) => sign::sign(&args),
        }
    }
}

/// One subcommand's arguments parsed from `line`, as the command line would give them.
#[cfg(test)]
fn parse<A: clap::Args>(line: &str) -> A {
    #[derive(Parser)]
    struct One<A: clap::Args> {
        #[command(flatten)]
        args: A,
    }
    One::<A>::try_parse_from(std::iter::once("snake").chain(line.split_whitespace()))
        .unwrap_or_else(|e| unreachable!("{line}: {e}"))
        .args
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Failure;

    #[test]
    fn the_help_lists_every_exit_code() {
        for (_, code, what) in Failure::ALL {
            assert!(EXIT_CODES.contains(&format!("  {code}  {what}")), "{code} {what}");
        }
    }
}
