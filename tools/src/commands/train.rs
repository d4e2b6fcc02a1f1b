//! `snake train`: TD3 or SAC on the crawling task, with a progress bar, a per-episode log, the
//! reward curve, checkpoints, and at the end the float actor and its quantized blob.
//!
//! With `--actor modular`, TD3 trains one shared per-joint network (`snake_rl::ActorShape::Shared`)
//! on robots of the lengths of `--mix` at once, through [`ModularEnv`]: it runs on any length.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use snake_env::{Episode, MODULES, ModularEnv, SnakeEnv, Task};
use snake_rl::{
    ActorShape, Algorithm, Config, Control, Env, EpisodeEnd, NoiseConfig, Observer, Trainer, UpdateReport,
    Window,
};

use crate::keys::SignArgs;
use crate::train::export;
use crate::train::log::{EpisodeLog, Record, read, write_reward_curves};
use crate::train::preset::{Learning, Preset};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    learning: Learning,
    /// The actor: `dense` (the thesis's: one network from the whole observation, for one length)
    /// or `modular` (TD3 only: one network per joint, its weights shared, that any length runs).
    #[arg(long, value_enum, default_value_t = ActorName::Dense)]
    actor: ActorName,
    /// The lengths a modular actor trains on at once, e.g. `5,7,9,11`: environment i has the
    /// (i mod K)-th (default: --modules alone).
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u8))]
    mix: Vec<u8>,
    /// A modular actor that also reads each joint's fault flag: whether the brain still drives it
    /// (`snake_policy::modular::Window::FAULTS`), as the brain feeds it.
    #[arg(long)]
    fault_flags: bool,
    /// A modular actor that reads the fault flags and a clock: each joint's phase of a travelling
    /// wave at 0.5 Hz (`snake_policy::modular::Window::CLOCK`), which the brain counts in control
    /// periods.
    #[arg(long)]
    clock: bool,
    /// The run's transitions, summed over the environments; a resumed run trains up to it.
    #[arg(long, default_value_t = 100_000)]
    steps: u64,
    /// The settings: `fast` (16 environments, 2 ms physics, one update per 4 transitions, 3-step
    /// returns) or `thesis` (SB3's defaults, 2 environments, 1 ms physics). `--envs`,
    /// `--physics-ms` and `--config` override it.
    #[arg(long, value_enum, default_value_t = Preset::Fast)]
    preset: Preset,
    /// Environments stepped in parallel (default: the preset's).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=256))]
    envs: Option<u64>,
    /// Seed of everything random in the run.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Hyperparameters (JSON, `snake_rl::Config`) instead of the defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Checkpoint every this many transitions (the checkpoint holds the replay buffer: up to 450
    /// MB).
    #[arg(long, default_value_t = 100_000)]
    checkpoint_every: u64,
    /// Continue the run checkpointed in --out (with the same task, preset and --envs) up to
    /// --steps: bit for bit the run that was not interrupted.
    #[arg(long)]
    resume: bool,
    /// Where the log, plots, checkpoint and exported policy go.
    #[arg(long, default_value = "target/train")]
    out: PathBuf,
    #[command(flatten)]
    key: SignArgs,
}

/// The actor's shape, as `--actor` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ActorName {
    Dense,
    Modular,
}

struct Progress {
    bar: ProgressBar,
    log: EpisodeLog,
    error: Option<String>,
}

impl Observer<Episode> for Progress {
    fn episode(&mut self, end: EpisodeEnd<Episode>) -> Control {
        let s = &end.summary;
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
        None => args.preset.config(args.learning.algorithm),
    };
    config.seed = args.seed;
    if args.actor == ActorName::Modular {
        match &mut config.algorithm {
            Algorithm::Td3(td3) => {
                td3.actor = ActorShape::Shared(window(args));
                if args.config.is_none() {
                    td3.exploration = MODULAR_EXPLORATION;
                }
            }
            Algorithm::Sac(_) => return Err("--actor modular is TD3's: SAC's actor is dense".into()),
        }
    }
    Ok(config)
}

/// A modular actor's exploration unless `--config` gives one: three times the dense actor's. With the
/// dense actor's (sigma 0.1), two of three seeds on `--mix 5,7,9,11` never left a crawl of 0.05 m/s
/// that the too-slow limit ends after 3.5 s; every joint runs the same network, so the actor's first
/// gaits differ along the body only as much as the noise makes them (docs/reconfiguration.md).
const MODULAR_EXPLORATION: NoiseConfig = NoiseConfig::OrnsteinUhlenbeck { sigma: 0.3, theta: 0.15, dt: 0.01 };

/// The modular actor's window: with the fault flags, or the flags and the clock, if asked for.
fn window(args: &Args) -> Window {
    match (args.clock, args.fault_flags) {
        (true, _) => Window::CLOCK,
        (false, true) => Window::FAULTS,
        (false, false) => Window::SNAKE,
    }
}

/// The lengths of `--mix`, or the task's alone.
fn mix(args: &Args, task: &Task) -> Result<Vec<u8>, String> {
    if (args.fault_flags || args.clock) && args.actor == ActorName::Dense {
        return Err(
            "--fault-flags and --clock are read by the modular actor: they need --actor modular".into()
        );
    }
    match (args.actor, args.mix.is_empty()) {
        (ActorName::Dense, false) => {
            Err("--mix trains several lengths at once: it needs --actor modular".into())
        }
        (_, true) => Ok(vec![task.modules]),
        (ActorName::Modular, false) => match args.mix.iter().find(|&&n| !MODULES.contains(&n)) {
            Some(n) => {
                Err(format!("--mix: {n} modules: a robot has {} to {}", MODULES.start(), MODULES.end()))
            }
            None => Ok(args.mix.clone()),
        },
    }
}

/// `count` environments of the lengths of `lengths` in turn, padded to the longest, observed through
/// `window`.
fn modular_envs(
    task: &Task,
    lengths: &[u8],
    count: usize,
    window: Window,
) -> Result<Vec<ModularEnv>, String> {
    let rows = usize::from(lengths.iter().copied().max().unwrap_or(task.modules)).saturating_sub(1);
    task.mix(lengths)
        .iter()
        .cycle()
        .take(count)
        .map(|task| {
            let config = task.config()?;
            let env = SnakeEnv::new(config).map_err(|e| e.to_string())?;
            ModularEnv::new(env, rows, window).map_err(|e| e.to_string())
        })
        .collect()
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let count = args.envs.map_or(args.preset.envs(), |n| n as usize);
    let task = args.preset.task(&args.learning.task);
    let lengths = mix(args, &task)?;
    match args.actor {
        ActorName::Dense => {
            let trainer = train(args, task.envs(count)?)?;
            let report = export(
                &trainer.policy(),
                std::slice::from_ref(&args.learning.task),
                &args.out,
                &args.key.signer()?,
            )?;
            Ok(finish(args, &trainer, &report)?)
        }
        ActorName::Modular => {
            let trainer = train(args, modular_envs(&task, &lengths, count, window(args))?)?;
            // Calibrated and measured on every length it trained on.
            let report =
                export(&trainer.policy(), &args.learning.task.mix(&lengths), &args.out, &args.key.signer()?)?;
            Ok(finish(args, &trainer, &report)?)
        }
    }
}

/// Trains on `envs` up to `--steps`, from scratch or from the checkpoint, checkpointing as it goes.
fn train<E: Env<Episode = Episode>>(args: &Args, envs: Vec<E>) -> Result<Trainer<E>, crate::error::Error> {
    let checkpoint = args.out.join("checkpoint.safetensors");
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
    let start = trainer.steps;
    if args.resume {
        keep_log_until(&args.out.join("episodes.jsonl"), start)?;
    }
    let bar = ProgressBar::new(args.steps.max(start)).with_position(start);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps {elapsed}/{duration} {msg}")
            .map_err(|e| e.to_string())?,
    );
    let log = EpisodeLog::open(&args.out.join("episodes.jsonl"))?;
    let mut progress = Progress { bar, log, error: None };
    let chunk = args.checkpoint_every.max(1);
    // Chunks end on multiples of --checkpoint-every, so an interrupted run checkpoints where the
    // whole one did.
    while trainer.steps < args.steps {
        let next = (trainer.steps / chunk + 1) * chunk;
        trainer.run(next.min(args.steps) - trainer.steps, &mut progress);
        if let Some(e) = progress.error.take() {
            return Err(e.into());
        }
        trainer.save(&checkpoint).map_err(|e| format!("{}: {e}", checkpoint.display()))?;
    }
    progress.bar.finish();
    Ok(trainer)
}

/// Drops the episodes a run logged after its last checkpoint: the resumed run runs them again.
fn keep_log_until(path: &std::path::Path, steps: u64) -> Result<(), String> {
    let records = read(path)?;
    if records.last().is_some_and(|r| r.total_steps > steps) {
        let _ = std::fs::remove_file(path);
        let mut log = EpisodeLog::open(path)?;
        for r in records.iter().filter(|r| r.total_steps <= steps) {
            log.write(r)?;
        }
    }
    Ok(())
}

/// Prints the run's summary and the export's `report`, and plots the reward curve.
fn finish<E: Env>(args: &Args, trainer: &Trainer<E>, report: &str) -> Result<(), String> {
    let records = read(&args.out.join("episodes.jsonl"))?;
    let returns: Vec<f64> = records.iter().map(|r| r.summary.reward).collect();
    let robot = match args.mix.as_slice() {
        [] => format!("{} modules", args.learning.task.modules),
        mix => format!("{mix:?} modules"),
    };
    let title = format!("{} on {robot}", args.learning.algorithm.label());
    write_reward_curves(&args.out.join("reward.svg"), &title, &[(args.learning.algorithm.label(), returns)])?;
    let last: Vec<&Record> = records.iter().rev().take(20).collect();
    let mean = |f: fn(&Record) -> f64| last.iter().map(|r| f(r)).sum::<f64>() / last.len().max(1) as f64;
    println!(
        "{} episodes, {} transitions, {} updates",
        records.len(),
        trainer.steps,
        trainer.agent.updates()
    );
    if last.is_empty() {
        println!("no episode has ended yet");
    } else {
        println!(
            "last {} episodes: reward {:.0}, forward speed {:.3} m/s, {:.0} % reached the time limit",
            last.len(),
            mean(|r| r.summary.reward),
            mean(|r| r.summary.forward_speed),
            100.0 * mean(|r| f64::from(u8::from(r.summary.end.is_some_and(|e| !e.is_failure()))))
        );
    }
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

    /// The mean forward speed of `snake eval --episodes <episodes> <flags>` on the float and on the
    /// quantized policy of the run in `out`, each of which ran every episode.
    fn both_forms(out: &std::path::Path, episodes: usize, flags: &str) -> [f64; 2] {
        ["policy.safetensors", "policy.blob"].map(|file| {
            let line = format!(
                "{flags} --episodes {episodes} --policy {} --out {}",
                out.join(file).display(),
                out.join("eval").display()
            );
            let report = eval::evaluate(&parse(&line)).unwrap();
            assert_eq!(report.episodes.len(), episodes);
            report.summary.forward_speed
        })
    }

    /// The whole pipeline on a small budget: train, checkpoint, resume, export both forms, and
    /// evaluate them. The interrupted and resumed run is the uninterrupted one, bit for bit, and
    /// the quantized policy drives the robot as the float one does.
    #[test]
    fn train_resume_export_and_evaluate_both_forms() {
        let dir = std::env::temp_dir().join(format!("snake-train-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let config = dir.join("config.json");
        std::fs::write(
            &config,
            r#"{"train_freq": 2, "n_step": 3, "learning_starts": 100, "batch_size": 64}"#,
        )
        .unwrap();
        let base = |out: &str| {
            format!(
                "--modules 5 --envs 2 --checkpoint-every 300 --episode-seconds 4 --config {} --out {}",
                config.display(),
                dir.join(out).display()
            )
        };
        super::exec(&parse(&format!("{} --steps 900", base("whole")))).unwrap();
        super::exec(&parse(&format!("{} --steps 600", base("cut")))).unwrap();
        super::exec(&parse(&format!("{} --steps 900 --resume", base("cut")))).unwrap();
        let (whole, out) = (dir.join("whole"), dir.join("cut"));
        for file in ["episodes.jsonl", "policy.safetensors"] {
            assert!(
                std::fs::read(whole.join(file)).unwrap() == std::fs::read(out.join(file)).unwrap(),
                "{file}: the resumed run differs from the uninterrupted one"
            );
        }
        let log = super::read(&out.join("episodes.jsonl")).unwrap();
        assert!(
            log.len() >= 2 && log.last().unwrap().total_steps > 600,
            "the resumed run logged on: {} episodes",
            log.len()
        );
        assert!(out.join("reward.svg").exists());
        let speeds = both_forms(&out, 2, "--modules 5 --episode-seconds 4");
        assert!((speeds[0] - speeds[1]).abs() < 0.02, "float {} vs quantized {}", speeds[0], speeds[1]);
        let wrong =
            format!("--modules 7 --policy {} --out {}", out.join("policy.blob").display(), out.display());
        assert!(eval::evaluate(&parse(&wrong)).is_err(), "a 5-module blob on 7 modules");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// `--actor modular` trains one shared actor on two lengths at once and exports it, float and
    /// quantized; `snake eval` runs both forms on a third length, alike; what it cannot do is
    /// refused with the reason.
    #[test]
    fn a_modular_actor_trains_on_a_mix_and_runs_on_a_length_it_never_saw() {
        let dir = std::env::temp_dir().join(format!("snake-train-modular-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let config = dir.join("config.json");
        std::fs::write(&config, r#"{"train_freq": 2, "learning_starts": 100, "batch_size": 32}"#).unwrap();
        let out = dir.join("run");
        let line = format!(
            "--actor modular --mix 5,7 --envs 2 --steps 400 --episode-seconds 2 --config {} --out {}",
            config.display(),
            out.display()
        );
        super::exec(&parse(&line)).unwrap();
        assert!(out.join("policy.safetensors").exists() && out.join("policy.blob").exists());
        let log = super::read(&out.join("episodes.jsonl")).unwrap();
        let envs: std::collections::BTreeSet<usize> = log.iter().map(|r| r.env).collect();
        assert_eq!(envs.len(), 2, "both lengths ran episodes: {envs:?}");
        let speeds = both_forms(&out, 1, "--modules 6 --episode-seconds 2");
        assert!((speeds[0] - speeds[1]).abs() < 0.05, "float {} vs quantized {}", speeds[0], speeds[1]);
        for (wrong, why) in [
            ("--mix 5,7", "--actor modular"),
            ("--actor modular --algorithm sac", "TD3"),
            ("--actor modular --mix 5,17", "17 modules"),
        ] {
            let e = super::exec(&parse(&format!("{wrong} --steps 10 --out {}", dir.join("x").display())));
            let e = e.unwrap_err().to_string();
            assert!(e.contains(why), "{wrong}: {e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
