//! `snake bench train`: the trainer's throughput on the crawl task under each preset, measured one
//! after the other in the same run on the same machine; with `--minutes`, each preset also trains
//! from scratch for that long and the reward curves go against wall-clock time in one plot.

use std::path::PathBuf;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use snake_env::{Episode, SnakeEnv};
use snake_rl::{Control, EpisodeEnd, Observer, Trainer};

use crate::commands::eval::Summary;
use crate::train::log::{moving_average, write_curves};
use crate::train::preset::{Learning, Preset};
use crate::train::{Task, rollout};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    learning: Learning,
    /// Wall-clock seconds each preset is timed for, after its warm-up.
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Also train each preset from scratch for this many minutes, and plot reward against time.
    #[arg(long)]
    minutes: Option<f64>,
    /// Seed of the training runs.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where the plots go.
    #[arg(long, default_value = "target/bench-train")]
    out: PathBuf,
}

const PRESETS: [Preset; 2] = [Preset::Thesis, Preset::Fast];

/// A trainer for `preset` on the task.
fn trainer(args: &Args, preset: Preset) -> Result<Trainer<SnakeEnv>, String> {
    let task = preset.task(&args.learning.task);
    let config = snake_rl::Config { seed: args.seed, ..preset.config(args.learning.algorithm) };
    Trainer::new(config, task.envs(preset.envs())?).map_err(|e| e.to_string())
}

/// Transitions and updates per second once the warm-up's random actions are over.
struct Rate {
    transitions: f64,
    updates: f64,
}

fn rate(args: &Args, preset: Preset) -> Result<Rate, String> {
    let mut t = trainer(args, preset)?;
    let round = t.envs().len() as u64;
    t.run(t.config.learning_starts + 4 * round, &mut ());
    let (steps, updates, start) = (t.steps, t.agent.updates(), Instant::now());
    while start.elapsed().as_secs_f64() < args.seconds {
        t.run(8 * round, &mut ());
    }
    let s = start.elapsed().as_secs_f64();
    Ok(Rate { transitions: (t.steps - steps) as f64 / s, updates: (t.agent.updates() - updates) as f64 / s })
}

/// Each episode's reward and forward speed at the wall-clock second it ended.
struct Curve {
    start: Instant,
    end: f64,
    bar: ProgressBar,
    rewards: Vec<(f64, f64)>,
    speeds: Vec<(f64, f64)>,
}

impl Observer<Episode> for Curve {
    fn episode(&mut self, end: EpisodeEnd<Episode>) -> Control {
        let t = self.start.elapsed().as_secs_f64();
        self.rewards.push((t, end.summary.reward));
        self.speeds.push((t, end.summary.forward_speed));
        self.bar.set_position(t as u64);
        self.bar.set_message(format!("{} transitions, reward {:.0}", end.total_steps, end.summary.reward));
        if t >= self.end { Control::Stop } else { Control::Continue }
    }
}

const EVAL_EPISODES: u64 = 10;

/// What the deterministic policy does at the end of a run, on the 1 ms plant.
fn evaluate(args: &Args, policy: &snake_rl::Policy) -> Result<Summary, String> {
    let mut env = SnakeEnv::new(Task { physics_ms: None, ..args.learning.task.clone() }.config()?)
        .map_err(|e| e.to_string())?;
    let episodes = (0..EVAL_EPISODES)
        .map(|k| rollout(&mut env, 1_000_000 + k, &mut |o, _| policy.act(o), |_| {}).map(|r| r.0))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Summary::of(&episodes))
}

fn curve(args: &Args, preset: Preset, minutes: f64) -> Result<(Curve, Trainer<SnakeEnv>), String> {
    let mut t = trainer(args, preset)?;
    let end = minutes * 60.0;
    let bar = ProgressBar::new(end as u64);
    bar.set_style(
        ProgressStyle::with_template(&format!("{:>6} {{bar:30}} {{pos}}/{{len}} s {{msg}}", preset.name()))
            .map_err(|e| e.to_string())?,
    );
    let mut c = Curve { start: Instant::now(), end, bar, rewards: Vec::new(), speeds: Vec::new() };
    while t.run(u64::MAX, &mut c) != snake_rl::Outcome::Stopped {}
    c.bar.finish_and_clear();
    Ok((c, t))
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(crate::error::Error::input(format!("--seconds {}: must be positive", args.seconds)));
    }
    if let Some(m) = args.minutes.filter(|m| !(m.is_finite() && *m > 0.0)) {
        return Err(crate::error::Error::input(format!("--minutes {m}: must be positive")));
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "{} on {} modules, {cores} cores, each preset timed for {} s after its warm-up",
        args.learning.algorithm.label(),
        args.learning.task.modules,
        args.seconds
    );
    println!("preset  envs  physics  batch  transitions/update  n-step  transitions/s  updates/s");
    let mut rates = Vec::new();
    for preset in PRESETS {
        let r = rate(args, preset)?;
        let c = preset.config(args.learning.algorithm);
        println!(
            "{:<6}  {:>4}  {:>4} ms  {:>5}  {:>18}  {:>6}  {:>13.0}  {:>9.0}",
            preset.name(),
            preset.envs(),
            args.learning.task.physics_ms.unwrap_or(preset.physics_ms()),
            c.batch_size,
            c.train_freq as f64 / c.gradient_steps.max(1) as f64,
            c.n_step,
            r.transitions,
            r.updates
        );
        rates.push(r);
    }
    if let [old, new] = rates.as_slice() {
        println!("fast / thesis: {:.2}x the transitions per second", new.transitions / old.transitions);
    }
    let Some(minutes) = args.minutes else { return Ok(()) };
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let (mut rewards, mut speeds) = (Vec::new(), Vec::new());
    for preset in PRESETS {
        let (c, t) = curve(args, preset, minutes)?;
        let smooth = moving_average(&c.rewards.iter().map(|p| p.1).collect::<Vec<_>>(), 20);
        let at = |f: f64| {
            let i = c.rewards.iter().position(|p| p.0 >= f * minutes * 60.0).unwrap_or(c.rewards.len());
            smooth.get(i.saturating_sub(1)).copied().unwrap_or(f64::NAN)
        };
        let e = evaluate(args, &t.policy())?;
        println!(
            "{:<6} after {minutes} min: {} transitions, {} updates, {} episodes; reward (20-episode mean) at \
             1/4, 1/2, 3/4, all of the time {:.0} {:.0} {:.0} {:.0}",
            preset.name(),
            t.steps,
            t.agent.updates(),
            c.rewards.len(),
            at(0.25),
            at(0.5),
            at(0.75),
            at(1.0),
        );
        println!(
            "{:<6} its policy on the 1 ms plant, {EVAL_EPISODES} episodes: success {:.0} %, {:.3} m/s, cost of \
             transport {:.3}",
            "",
            e.success_rate * 100.0,
            e.forward_speed,
            e.cost_of_transport.unwrap_or(f64::NAN)
        );
        rewards.push((preset.name(), c.rewards));
        speeds.push((preset.name(), c.speeds));
    }
    let what = format!("{} on {} modules", args.learning.algorithm.label(), args.learning.task.modules);
    for (file, y, runs) in
        [("reward-time.svg", "episode reward", rewards), ("speed-time.svg", "forward speed, m/s", speeds)]
    {
        let path = args.out.join(file);
        write_curves(&path, &format!("{what}: {y} against wall-clock time"), ("wall-clock s", y), &runs)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
