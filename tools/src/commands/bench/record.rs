//! `snake bench record`: what a recording costs a run of the main job: the same run without a
//! recorder, with `--rerun` (kept as it runs, written at the end) and with `--animate`, alternated.

use std::time::Instant;

use snake_brain::Path;
use snake_record::{FirmwareWatch, RecordArgs};
use snake_sil::{Sil, SilConfig};

use super::median;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Simulated seconds per run.
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Runs of each, the median is reported.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=21))]
    runs: u32,
}

/// One run of the main job's robot, recorded as `record` asks; its wall time, s.
fn timed(cfg: &SilConfig, seconds: f64, record: &RecordArgs, out: &std::path::Path) -> Result<f64, String> {
    let mut sil = Sil::new(cfg.clone()).map_err(|e| e.to_string())?;
    let start = Instant::now();
    let mut recorder = record.recorder(sil.sim().spec(), Path::Line)?;
    let mut watch = FirmwareWatch::default();
    sil.run_watched(seconds, |sil, _| {
        if let Some(r) = recorder.as_mut() {
            watch.sample(r, sil);
        }
    })
    .map_err(|e| e.to_string())?;
    if let Some(r) = &recorder {
        record.write(r, out)?;
    }
    Ok(start.elapsed().as_secs_f64())
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let &Args { seconds, runs } = args;
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(crate::error::Error::input(format!("--seconds {seconds}: must be positive")));
    }
    let cfg = super::super::run::main_job();
    let out = std::env::temp_dir().join(format!("snake-bench-record-{}", std::process::id()));
    let kinds = [
        ("no recording", RecordArgs::default()),
        ("--rerun", RecordArgs { rerun: Some(out.join("run.rrd")), animate: false }),
        ("--animate", RecordArgs { rerun: None, animate: true }),
    ];
    let mut walls = vec![Vec::new(); kinds.len()];
    for _ in 0..runs {
        for ((_, record), wall) in kinds.iter().zip(&mut walls) {
            wall.push(timed(&cfg, seconds, record, &out)?);
        }
    }
    let rrd = std::fs::metadata(out.join("run.rrd")).map_or(0, |m| m.len());
    let gifs: u64 = ["top.gif", "side.gif"]
        .iter()
        .filter_map(|f| std::fs::metadata(out.join(f)).ok())
        .map(|m| m.len())
        .sum();
    std::fs::remove_dir_all(&out).ok();
    let base = median(walls[0].clone());
    println!(
        "the main job ({} modules, the shipped policy), {seconds} s simulated, median of {runs} runs",
        cfg.spec.modules
    );
    for ((name, _), wall) in kinds.iter().zip(walls) {
        let wall = median(wall);
        println!("{name:<14} {wall:>7.2} s wall  {:>+6.1} %", (wall / base - 1.0) * 100.0);
    }
    println!("files: the recording {:.1} MB, the two GIFs {:.2} MB", rrd as f64 / 1e6, gifs as f64 / 1e6);
    Ok(())
}
