//! `snake decode`: a candump log as protocol messages, one per line, or as JSON Lines with each
//! message's signals named as the DBC (`snake dbc`) names them.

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
    /// One JSON object per frame: time, interface, id, the DBC's message name and its signals in SI
    /// units (enumerations and flags as their codes), or the decoder's error.
    #[arg(long)]
    json: bool,
}

enum Decoded {
    Robot(Message),
    Plant(PlantMessage),
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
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
        let decoded = match d.frame {
            BusFrame::Classic(f) => Message::decode(id.raw(), f.data()).map(Decoded::Robot),
            BusFrame::Fd(f) => PlantMessage::decode(id.raw(), f.data()).map(Decoded::Plant),
        };
        refused += usize::from(decoded.is_err());
        if args.json {
            let mut line = serde_json::json!({ "t": d.at, "iface": iface, "id": id.raw() });
            match decoded {
                Ok(Decoded::Robot(m)) => {
                    let signals: serde_json::Map<_, _> =
                        m.signals().iter().map(|s| (s.name.to_string(), s.value.into())).collect();
                    line["name"] = m.frame_name().map(|n| n.to_string()).into();
                    line["signals"] = signals.into();
                }
                Ok(Decoded::Plant(m)) => line["plant"] = format!("{m:?}").into(),
                Err(e) => line["error"] = e.to_string().into(),
            }
            println!("{line}");
        } else {
            let text = match decoded {
                Ok(Decoded::Robot(m)) => format!("{m:?}"),
                Ok(Decoded::Plant(m)) => format!("{m:?}"),
                Err(e) => format!("refused: {e}"),
            };
            println!("{:>12.6} {iface} {:03X} {text}", d.at, id.raw());
        }
        shown += 1;
    }
    eprintln!("{shown} frames shown, {refused} refused by the decoder, {} in the log", frames.len());
    Ok(())
}
