//! `snake bench`: speed figures measured side by side in one run.

mod record;
mod sil;
mod train;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, clap::Subcommand)]
enum What {
    /// What `--rerun` and `--animate` cost a 20 s run of the main job, measured against the run
    /// without them.
    Record(record::Args),
    /// Realtime factor of the firmware in the loop against host-sim alone, and the robot-bus load.
    Sil(sil::Args),
    /// The trainer's transitions and updates per second, the thesis's settings against the fast
    /// ones; with `--minutes`, reward against wall-clock time for both.
    Train(train::Args),
}

/// The middle of `v` (the upper one of an even count): what a noisy machine's runs report.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    match &args.what {
        What::Record(a) => record::exec(a),
        What::Sil(a) => sil::exec(a),
        What::Train(a) => train::exec(a),
    }
}
