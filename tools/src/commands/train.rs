//! `snake train`: TD3 or SAC on the crawling task, with a progress bar, a per-episode log, the
//! reward curve, checkpoints, and at the end the float actor and its quantized blob.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use snake_rl::{
    Algorithm, Config, Control, EpisodeEnd, Observer, SacConfig, Td3Config, Trainer, UpdateReport,
};
use snake_sim::env::Episode;

use crate::train::log::{EpisodeLog, Record, read, write_reward_curves};
use crate::train::{Crawl, Task, export};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    task: Task,
    /// The algorithm.
    #[arg(long, default_value = "td3", value_parser = ["td3", "sac"])]
    algorithm: String,
    /// Transitions to train for, summed over the environments.
    #[arg(long, default_value_t = 100_000)]
    steps: u64,
    /// Environments stepped in parallel.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u64).range(1..=64))]
    envs: u64,
    /// Seed of everything random in the run.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Hyperparameters (JSON, `snake_rl::Config`) instead of the defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Checkpoint every this many transitions.
    #[arg(long, default_value_t = 10_000)]
    checkpoint_every: u64,
    /// Continue the run checkpointed in --out.
    #[arg(long)]
    resume: bool,
    /// Where the log, plots, checkpoint and exported policy go.
    #[arg(long, default_value = "target/train")]
    out: PathBuf,
}

struct Progress {
    bar: ProgressBar,
    log: EpisodeLog,
    error: Option<String>,
    steps: u64,
    updates: u64,
}

impl Observer<Episode> for Progress {
    fn episode(&mut self, end: EpisodeEnd<Episode>) -> Control {
        let s = &end.summary;
        self.steps = end.total_steps;
        self.bar.set_position(end.total_steps);
        self.bar.set_message(format!(
            "episode {} reward {:.0} speed {:.3} m/s ({:?})",
            end.episode,
            s.reward,
            s.forward_speed,
            s.end.map_or("", |e| if e.is_failure() { "failed" } else { "full" })
        ));
        let record =
            Record { episode: end.episode, env: end.env, total_steps: end.total_steps, summary: end.summary };
        match self.log.write(&record) {
            Ok(()) => Control::Continue,
            Err(e) => {
                self.error = Some(e);
                Control::Stop
            }
        }
    }

    fn update(&mut self, report: &UpdateReport) -> Control {
        self.steps = report.total_steps;
        self.updates = report.updates;
        self.bar.set_position(report.total_steps);
        Control::Continue
    }
}

fn config(args: &Args) -> Result<Config, String> {
    let mut config = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?
        }
        None => Config::default(),
    };
    config.seed = args.seed;
    if args.config.is_none() {
        config.algorithm = match args.algorithm.as_str() {
            "sac" => Algorithm::Sac(SacConfig::default()),
            _ => Algorithm::Td3(Td3Config::default()),
        };
    }
    Ok(config)
}

pub fn exec(args: &Args) -> Result<(), String> {
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let checkpoint = args.out.join("checkpoint.safetensors");
    let envs = args.task.envs(args.envs as usize)?;
    let mut trainer = if args.resume {
        Trainer::load(&checkpoint, envs).map_err(|e| format!("{}: {e}", checkpoint.display()))?
    } else {
        let config = config(args)?;
        let _ = std::fs::remove_file(args.out.join("episodes.jsonl"));
        std::fs::write(
            args.out.join("config.json"),
            serde_json::to_string_pretty(&config).map_err(|e| e.to_string())?,
        )
        .map_err(|e| e.to_string())?;
        Trainer::new(config, envs).map_err(|e| format!("{e:?}"))?
    };
    // A resumed run's step count is in its log.
    let start = if args.resume {
        read(&args.out.join("episodes.jsonl"))?.last().map_or(0, |r| r.total_steps)
    } else {
        0
    };
    let bar = ProgressBar::new(start + args.steps).with_position(start);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps {elapsed}/{duration} {msg}")
            .map_err(|e| e.to_string())?,
    );
    let log = EpisodeLog::open(&args.out.join("episodes.jsonl"))?;
    let mut progress = Progress { bar, log, error: None, steps: start, updates: 0 };
    let chunk = args.checkpoint_every.max(1);
    for done in (0..args.steps).step_by(chunk as usize) {
        trainer.run(chunk.min(args.steps - done), &mut progress);
        if let Some(e) = progress.error.take() {
            return Err(e);
        }
        trainer.save(&checkpoint).map_err(|e| format!("{}: {e}", checkpoint.display()))?;
    }
    progress.bar.finish();
    finish(args, &trainer, &progress)
}

fn finish(args: &Args, trainer: &Trainer<Crawl>, progress: &Progress) -> Result<(), String> {
    let records = read(&args.out.join("episodes.jsonl"))?;
    let returns: Vec<f64> = records.iter().map(|r| r.summary.reward).collect();
    let title = format!("{} on {} modules", args.algorithm.to_uppercase(), args.task.modules);
    write_reward_curves(&args.out.join("reward.svg"), &title, &[(&args.algorithm, returns)])?;
    let report = export(&trainer.policy(), &args.task, &args.out)?;
    let last: Vec<&Record> = records.iter().rev().take(20).collect();
    let mean = |f: fn(&Record) -> f64| last.iter().map(|r| f(r)).sum::<f64>() / last.len().max(1) as f64;
    println!("{} episodes, {} transitions, {} updates", records.len(), progress.steps, progress.updates);
    println!(
        "last {} episodes: reward {:.0}, forward speed {:.3} m/s, {:.0} % reached the time limit",
        last.len(),
        mean(|r| r.summary.reward),
        mean(|r| r.summary.forward_speed),
        100.0 * mean(|r| f64::from(u8::from(r.summary.end.is_some_and(|e| !e.is_failure()))))
    );
    println!("{report}");
    println!(
        "wrote episodes.jsonl, reward.svg, checkpoint.safetensors, policy.safetensors, policy.blob in {}",
        args.out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{eval, parse};

    /// The whole pipeline on a small budget: train, checkpoint, resume, export both forms, and
    /// evaluate them; the quantized policy drives the robot as the float one does.
    #[test]
    fn train_resume_export_and_evaluate_both_forms() {
        let out = std::env::temp_dir().join(format!("snake-train-{}", std::process::id()));
        let base = format!(
            "--modules 5 --envs 2 --checkpoint-every 300 --episode-seconds 4 --out {}",
            out.display()
        );
        super::exec(&parse(&format!("{base} --steps 600"))).unwrap();
        super::exec(&parse(&format!("{base} --steps 300 --resume"))).unwrap();
        let log = super::read(&out.join("episodes.jsonl")).unwrap();
        assert!(
            log.len() >= 2 && log.last().unwrap().total_steps > 600,
            "the resumed run logged on: {} episodes",
            log.len()
        );
        assert!(out.join("reward.svg").exists());
        let speeds: Vec<f64> = ["policy.safetensors", "policy.blob"]
            .iter()
            .map(|file| {
                let line = format!(
                    "--modules 5 --episodes 2 --episode-seconds 4 --policy {} --out {}",
                    out.join(file).display(),
                    out.join("eval").display()
                );
                let r = eval::evaluate(&parse(&line)).unwrap();
                assert_eq!(r.episodes.len(), 2);
                r.forward_speed
            })
            .collect();
        assert!((speeds[0] - speeds[1]).abs() < 0.02, "float {} vs quantized {}", speeds[0], speeds[1]);
        let wrong =
            format!("--modules 7 --policy {} --out {}", out.join("policy.blob").display(), out.display());
        assert!(eval::evaluate(&parse(&wrong)).is_err(), "a 5-module blob on 7 modules");
        std::fs::remove_dir_all(&out).unwrap();
    }
}
