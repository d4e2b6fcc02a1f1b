//! `snake curves`: the reward curves of several training runs in one plot (thesis fig. 5.1).

use std::path::PathBuf;

use crate::train::log::{read, write_reward_curves};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Runs as LABEL=DIR, DIR holding a run's `episodes.jsonl`.
    #[arg(required = true)]
    runs: Vec<String>,
    /// Plot title.
    #[arg(long, default_value = "Episode reward")]
    title: String,
    /// The SVG to write.
    #[arg(long)]
    out: PathBuf,
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let runs = args
        .runs
        .iter()
        .map(|r| {
            let (label, dir) = r.split_once('=').ok_or_else(|| format!("{r:?}: expected LABEL=DIR"))?;
            let returns =
                read(&PathBuf::from(dir).join("episodes.jsonl"))?.iter().map(|e| e.summary.reward).collect();
            Ok((label, returns))
        })
        .collect::<Result<Vec<_>, String>>()?;
    write_reward_curves(&args.out, &args.title, &runs)?;
    println!("wrote {}", args.out.display());
    Ok(())
}
