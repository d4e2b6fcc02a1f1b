//! `snake decode`: a candump log as protocol messages, one per line.

use std::path::PathBuf;

use snake_protocol::Message;
use snake_protocol::plant::PlantMessage;
use snake_sil::BusFrame;
use snake_sil::record::parse_candump;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A candump log (`candump -l`, or the robot-bus.log of `snake run`).
    log: PathBuf,
    /// Show only frames whose identifier's function code is this (0..=31; see the protocol table).
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=31))]
    function: Option<u8>,
    /// Stop after this many frames.
    #[arg(long)]
    limit: Option<usize>,
}

pub fn exec(args: &Args) -> Result<(), String> {
    let text =
        std::fs::read_to_string(&args.log).map_err(|e| format!("cannot read {}: {e}", args.log.display()))?;
    let frames = parse_candump(&text).map_err(|e| format!("{}: {e}", args.log.display()))?;
    let (mut shown, mut refused) = (0usize, 0usize);
    for (iface, d) in &frames {
        let id = d.frame.id();
        if args.function.is_some_and(|f| f != id.function_code()) {
            continue;
        }
        if args.limit.is_some_and(|l| shown >= l) {
            break;
        }
        let text = match d.frame {
            BusFrame::Classic(f) => Message::decode(id.raw(), f.data()).map(|m| format!("{m:?}")),
            BusFrame::Fd(f) => PlantMessage::decode(id.raw(), f.data()).map(|m| format!("{m:?}")),
        };
        let text = text.unwrap_or_else(|e| {
            refused += 1;
            format!("refused: {e}")
        });
        println!("{:>12.6} {iface} {:03X} {text}", d.at, id.raw());
        shown += 1;
    }
    eprintln!("{shown} frames shown, {refused} refused by the decoder, {} in the log", frames.len());
    Ok(())
}
