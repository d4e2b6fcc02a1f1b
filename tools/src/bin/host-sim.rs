//! `host-sim`: run the simulated snake headless under the built-in serpenoid gait.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use snake_record::RecordArgs;
use snake_sim::gait::{GaitDriver, Serpenoid};
use snake_sim::{GroundModel, RobotSpec, Sim, SurfaceChoice, report, run};

fn soak(spec: &RobotSpec, episodes: usize, seconds: f64) -> Result<(), Box<dyn std::error::Error>> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(format!("--episode-seconds {seconds}: must be positive").into());
    }
    let bar = ProgressBar::new(episodes as u64);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} episodes, {elapsed} elapsed, eta {eta}",
    )?);
    let wall = std::time::Instant::now();
    let report = snake_sim::soak::soak(spec, episodes, seconds, |done| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    println!(
        "soak: {} modules, {:?} ground, dt {} ms, {seconds} s episodes, {:.0} s wall",
        spec.modules,
        spec.ground,
        spec.dt * 1e3,
        wall.elapsed().as_secs_f64()
    );
    println!("{report}");
    if report.passed() { Ok(()) } else { Err("the soak found unphysical episodes".into()) }
}

/// Run the simulated snake robot under the built-in serpenoid gait and report how it crawled.
#[derive(Debug, Parser)]
#[command(name = "host-sim", version)]
struct Args {
    /// Robot spec (TOML); thesis defaults when omitted.
    #[arg(long)]
    spec: Option<PathBuf>,
    /// Override the number of modules.
    #[arg(long)]
    modules: Option<usize>,
    /// Override the ground model.
    #[arg(long, value_enum)]
    ground: Option<GroundModel>,
    /// Override the surface (thesis table 3.3).
    #[arg(long, value_parser = snake_sim::Surface::names())]
    surface: Option<String>,
    /// Override the physics step, s.
    #[arg(long)]
    dt: Option<f32>,
    /// Simulated seconds.
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Gait amplitude, deg.
    #[arg(long, default_value_t = Serpenoid::default().amplitude_deg)]
    amplitude: f32,
    /// Gait frequency, Hz.
    #[arg(long, default_value_t = Serpenoid::default().frequency_hz)]
    frequency: f32,
    /// Phase lag between joints, deg.
    #[arg(long, default_value_t = Serpenoid::default().phase_lag_deg)]
    phase_lag: f32,
    /// Offset (turning), deg.
    #[arg(long, default_value_t = 0.0)]
    offset: f32,
    /// Where the CSV and plots go.
    #[arg(long, default_value = "target/host-sim")]
    out: PathBuf,
    /// Instead of one run: this many random episodes (random gait and initial joint angles) of
    /// `--episode-seconds` each, checked for NaN, joint separation and tunnelling.
    #[arg(long)]
    soak: Option<usize>,
    /// Length of one soak episode, s.
    #[arg(long, default_value_t = 2.0)]
    episode_seconds: f64,
    #[command(flatten)]
    record: RecordArgs,
}

fn main() -> ExitCode {
    match run_main(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run_main(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let mut spec = match &args.spec {
        Some(path) => RobotSpec::load(path)?,
        None => RobotSpec::default(),
    };
    if let Some(n) = args.modules {
        spec.modules = n;
    }
    if let Some(g) = args.ground {
        spec.ground = g;
    }
    if let Some(s) = &args.surface {
        spec.surface = SurfaceChoice::Named(s.clone());
    }
    if let Some(dt) = args.dt {
        spec.dt = dt;
    }
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(format!("--seconds {}: must be positive", args.seconds).into());
    }
    let gait = Serpenoid {
        amplitude_deg: args.amplitude,
        frequency_hz: args.frequency,
        phase_lag_deg: args.phase_lag,
        offset_deg: args.offset,
    };
    if let Some(episodes) = args.soak {
        return soak(&spec, episodes, args.episode_seconds);
    }
    gait.validate(spec.joint_range_deg, spec.speed_limit_deg_s)?;
    let mut recorder = args.record.recorder(&spec, snake_brain::Path::Line)?;
    let mut sim = Sim::new(spec)?;
    let bar = ProgressBar::new(1000);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {percent:>3}% simulated, {elapsed} elapsed, eta {eta}",
    )?);
    let wall = std::time::Instant::now();
    let (summary, samples) =
        run::run_gait_watched(&mut sim, &GaitDriver::new(gait), args.seconds, 0.02, |sim, f| {
            bar.set_position((f * 1000.0) as u64);
            if let Some(r) = recorder.as_mut() {
                r.plant(sim);
            }
        });
    bar.finish_and_clear();
    let realtime = args.seconds / wall.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out)?;
    let csv = args.out.join("trajectories.csv");
    report::write_csv(&csv, &samples)?;
    report::write_plots(&args.out, &samples)?;
    println!(
        "{} modules, {:?} ground, {} steps of {} ms",
        sim.spec().modules,
        sim.spec().ground,
        sim.steps(),
        sim.dt() * 1e3
    );
    println!("{summary}");
    println!("realtime factor  {realtime:.1}x");
    println!("wrote {}, positions.svg, velocities.svg, paths.svg in {}", csv.display(), args.out.display());
    if let Some(r) = recorder.as_mut() {
        r.fact("gait", format!("serpenoid under host-sim's PD: {gait:?}"));
        r.summary(&summary);
        for path in args.record.write(r, &args.out)? {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}
