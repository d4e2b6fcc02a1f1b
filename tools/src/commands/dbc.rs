//! `snake dbc`: the robot bus as a DBC database, from the protocol's layout table.

use std::path::PathBuf;

use snake_protocol::NODE_MAX;
use snake_protocol::dbc::Dbc;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Modules in the robot: one message per node id and function.
    #[arg(long, default_value_t = 11, value_parser = clap::value_parser!(u8).range(1..=i64::from(NODE_MAX)))]
    modules: u8,
    /// Where the database goes.
    #[arg(long, default_value = "snake.dbc")]
    out: PathBuf,
}

/// The database of a robot of `modules` modules, the joint's parameter names in its value tables.
pub fn database(modules: u8) -> String {
    let params: Vec<(i32, &str)> = snake_joint::PARAMS.iter().map(|p| (i32::from(p.id.0), p.name)).collect();
    Dbc { modules, params: &params }.to_string()
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let text = database(args.modules);
    std::fs::write(&args.out, &text).map_err(|e| format!("cannot write {}: {e}", args.out.display()))?;
    let messages = text.lines().filter(|l| l.starts_with("BO_ ")).count();
    eprintln!("wrote {} ({messages} messages, {} modules)", args.out.display(), args.modules);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `protocol/snake.dbc` is what users load; it must be what the generator writes today.
    #[test]
    fn the_committed_database_is_the_generated_one() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../protocol/snake.dbc");
        let committed = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            committed == database(11),
            "protocol/snake.dbc is out of date: run `snake dbc --modules 11 --out protocol/snake.dbc`"
        );
    }
}
