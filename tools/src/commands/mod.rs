//! The subcommands.

mod budget;

use clap::{Parser, Subcommand};

/// Software of a modular snake robot: firmware, policy and simulator.
#[derive(Debug, Parser)]
#[command(name = "snake", version)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Robot-bus load of a running snake, with worst-case bit stuffing.
    Budget(budget::Args),
}

impl Command {
    pub fn exec(self) -> Result<(), String> {
        match self {
            Command::Budget(args) => budget::exec(&args),
        }
    }
}
