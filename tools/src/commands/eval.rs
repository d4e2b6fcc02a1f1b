//! `snake eval`: a trained policy, float or quantized, on any robot, surface, fault set and
//! initial-state mode for K episodes: success rate, forward speed, lateral deviation, energy, cost of
//! transport, and the first episode's module positions and velocities (thesis figs. 5.3-5.6).

use std::path::PathBuf;

use serde::Serialize;
use snake_env::{Episode, SnakeEnv};
use snake_policy::residual::Base;

use crate::keys::TrustArgs;
use snake_record::RecordArgs;
use snake_sim::{report, run};

use crate::train::actor::Actor;
use crate::train::{Task, rollout};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    task: Task,
    /// The policy: `policy.safetensors` (float) or `policy.blob` (quantized, integer inference).
    #[arg(long)]
    policy: PathBuf,
    /// Episodes.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    episodes: u64,
    /// Seed of the first episode; episode k uses seed + k.
    #[arg(long, default_value_t = 1000)]
    seed: u64,
    /// Where the report and plots go.
    #[arg(long, default_value = "target/eval")]
    out: PathBuf,
    /// Fail (exit 1, after the report) when fewer episodes than this fraction succeed.
    #[arg(long, value_parser = fraction)]
    min_success: Option<f64>,
    /// Fail when the mean forward speed is below this, m/s.
    #[arg(long)]
    min_speed: Option<f64>,
    /// The key a blob must be signed with, as the brain checks it.
    #[command(flatten)]
    trust: TrustArgs,
    /// The first episode's recording.
    #[command(flatten)]
    record: RecordArgs,
}

fn fraction(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    (0.0..=1.0).contains(&v).then_some(v).ok_or_else(|| format!("{v} is not in [0, 1]"))
}

/// What `eval.json` holds.
#[derive(Debug, Serialize)]
pub struct Report {
    pub policy: String,
    pub modules: u8,
    pub surface: String,
    pub faults: String,
    pub randomise: f32,
    /// A residual actor's base, if the policy is one.
    pub residual: Option<Base>,
    pub episodes: Vec<Episode>,
    #[serde(flatten)]
    pub summary: Summary,
}

/// The means over a set of episodes.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Summary {
    /// Fraction of the episodes that did not end in a failure.
    pub success_rate: f64,
    pub forward_speed: f64,
    pub lateral_rms: f64,
    pub energy: f64,
    /// Over the episodes that have one (those that moved forward).
    pub cost_of_transport: Option<f64>,
}

impl Summary {
    pub fn of(episodes: &[Episode]) -> Self {
        let cots: Vec<f64> = episodes.iter().filter_map(|e| e.cost_of_transport).collect();
        Self {
            success_rate: mean(
                episodes.iter().map(|e| f64::from(u8::from(!e.end.is_some_and(|e| e.is_failure())))),
            ),
            forward_speed: mean(episodes.iter().map(|e| e.forward_speed)),
            lateral_rms: mean(episodes.iter().map(|e| e.lateral_rms)),
            energy: mean(episodes.iter().map(|e| e.energy)),
            cost_of_transport: (!cots.is_empty()).then(|| mean(cots.iter().copied())),
        }
    }
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n.max(1) as f64
}

/// Runs the evaluation and returns its report (also written to `out/eval.json`). A task the
/// environment refuses is the user's input, not a failed run.
pub fn evaluate(args: &Args) -> Result<Report, crate::error::Error> {
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let actor = Actor::load(&args.policy, &args.trust.key()?.0)?;
    let mut env = SnakeEnv::new(actor.task(&args.task)?.config()?).map_err(|e| e.to_string())?;
    // In the commanded frame, which follows an arc: its course is the frame's x axis.
    let mut recorder = args.record.recorder(env.sim().spec(), snake_brain::Path::Line)?;
    let mut samples = Vec::new();
    let episodes = actor.with(env.layout(), |act| {
        (0..args.episodes)
            .map(|k| {
                let record = k == 0;
                let (e, _) = rollout(&mut env, args.seed + k, act, |env| {
                    if record {
                        samples.push(run::sample(env.sim()));
                        if let Some(r) = recorder.as_mut() {
                            r.plant(env.sim());
                        }
                    }
                })?;
                Ok(e)
            })
            .collect::<Result<Vec<Episode>, String>>()
    })??;
    report::write_csv(&args.out.join("trajectories.csv"), &samples).map_err(|e| e.to_string())?;
    report::write_plots(&args.out, &samples).map_err(|e| e.to_string())?;
    let report = Report {
        policy: args.policy.display().to_string(),
        modules: args.task.modules,
        surface: args.task.surface.clone(),
        faults: args.task.faults.clone(),
        randomise: args.task.randomise,
        residual: actor.base()?,
        summary: Summary::of(&episodes),
        episodes,
    };
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    std::fs::write(args.out.join("eval.json"), json).map_err(|e| e.to_string())?;
    if let (Some(r), Some(first)) = (recorder.as_mut(), report.episodes.first()) {
        r.fact("policy", &report.policy);
        r.fact("episode", format!("the first of {}, seed {}: {:?}", args.episodes, args.seed, first.end));
        r.fact("forward speed", format!("{:.3} m/s", first.forward_speed));
        r.fact("energy", format!("{:.1} J", first.energy));
        for path in args.record.write(r, &args.out)? {
            println!("wrote {} (the first episode)", path.display());
        }
    }
    Ok(report)
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let r = evaluate(args)?;
    let drawn = r.episodes.iter().any(|e| !e.faults.is_empty());
    let surfaces = r.episodes.iter().any(|e| e.surface.is_some());
    println!(
        "episode  seconds  end          reward   speed m/s  lateral m  energy J{}{}",
        if surfaces { "  surface drawn (mu, N/m)" } else { "" },
        if drawn { "  faults drawn" } else { "" }
    );
    for (k, e) in r.episodes.iter().enumerate() {
        let faults = e.faults.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ");
        println!(
            "{k:>7}  {:>7.2}  {:<11}  {:>7.0}  {:>9.3}  {:>9.3}  {:>8.1}{}{}",
            e.seconds,
            e.end.map_or("-".into(), |e| format!("{e:?}")),
            e.reward,
            e.forward_speed,
            e.lateral_rms,
            e.energy,
            e.surface.map_or(String::new(), |s| format!("  {:>4.2} {:>7.0}", s.mu_dynamic, s.stiffness)),
            if drawn {
                format!("  {}", if faults.is_empty() { "none" } else { &faults })
            } else {
                String::new()
            }
        );
    }
    let s = r.summary;
    println!(
        "success {:.0} %, forward speed {:.3} m/s, lateral deviation {:.3} m RMS, energy {:.1} J, cost of transport {}",
        100.0 * s.success_rate,
        s.forward_speed,
        s.lateral_rms,
        s.energy,
        s.cost_of_transport.map_or("-".into(), |c| format!("{c:.3}"))
    );
    println!(
        "wrote eval.json, trajectories.csv, positions.svg, velocities.svg, paths.svg in {}",
        args.out.display()
    );
    if let Some(min) = args.min_success.filter(|&m| s.success_rate < m) {
        return Err(crate::error::Error::check(format!(
            "{}: success {:.0} % is below --min-success {min}",
            args.policy.display(),
            100.0 * s.success_rate
        )));
    }
    if let Some(min) = args.min_speed.filter(|&m| s.forward_speed < m || s.forward_speed.is_nan()) {
        return Err(crate::error::Error::check(format!(
            "{}: forward speed {:.3} m/s is below --min-speed {min}",
            args.policy.display(),
            s.forward_speed
        )));
    }
    Ok(())
}
