//! `snake budget`: the robot-bus load table.

use snake_protocol::busload::Schedule;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Module counts to tabulate (each at least 4).
    #[arg(long, value_delimiter = ',', default_values_t = [5u8, 7, 9, 11],
          value_parser = clap::value_parser!(u8).range(4..=63))]
    modules: Vec<u8>,
    /// Control rates in Hz.
    #[arg(long, value_delimiter = ',', default_values_t = [50u32, 100, 200],
          value_parser = clap::value_parser!(u32).range(1..=10_000))]
    rates: Vec<u32>,
    /// Heartbeat rate of every node, Hz.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(0..=1000))]
    heartbeat_hz: u32,
    /// Bus bit rate, bit/s.
    #[arg(long, default_value_t = 1_000_000, value_parser = clap::value_parser!(u32).range(10_000..=8_000_000))]
    bitrate: u32,
    /// Also list every frame kind of each schedule.
    #[arg(long)]
    detail: bool,
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    println!(
        "Robot-bus load, worst-case bit stuffing, {} kbit/s, heartbeats at {} Hz",
        args.bitrate / 1000,
        args.heartbeat_hz
    );
    print!("{:>8}", "modules");
    for hz in &args.rates {
        print!("{:>10}", format!("{hz} Hz"));
    }
    println!();
    for &modules in &args.modules {
        print!("{modules:>8}");
        for &control_hz in &args.rates {
            let s = Schedule { modules, control_hz, heartbeat_hz: args.heartbeat_hz, bitrate: args.bitrate };
            let load = s.load() * 100.0;
            let mark = if load > 100.0 {
                "!"
            } else if load > 50.0 {
                "*"
            } else {
                " "
            };
            print!("{:>9.1}{mark}", load);
        }
        println!();
    }
    println!("(* above 50 %, the usual ceiling for a bus that must stay schedulable; ! does not fit)");
    if args.detail {
        for &modules in &args.modules {
            for &control_hz in &args.rates {
                let s =
                    Schedule { modules, control_hz, heartbeat_hz: args.heartbeat_hz, bitrate: args.bitrate };
                println!("\n{modules} modules at {control_hz} Hz:");
                for line in s.lines() {
                    println!(
                        "  {:<24}{:>7} frames/s × {:>3} bits = {:>8} bit/s",
                        line.what,
                        line.frames_per_s,
                        line.bits_per_frame,
                        line.bits_per_s()
                    );
                }
                println!("  {:<24}{:>36} bit/s = {:.1} %", "total", s.bits_per_s(), s.load() * 100.0);
            }
        }
    }
    Ok(())
}
