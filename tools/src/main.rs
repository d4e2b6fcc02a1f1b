//! `snake`: the command line of the snake-robot project.

mod commands;
mod error;
mod keys;
mod quantize;
mod train;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = commands::Cli::parse();
    match cli.command.exec() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    }
}
