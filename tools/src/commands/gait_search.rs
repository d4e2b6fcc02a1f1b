//! `snake gait-search`: the best serpenoid gait under the joint limits, by a grid search in the RL
//! environment (the same robot, limiter, episode length and accounting as a trained policy), to
//! compare the learned gait with (thesis experiment 5 in docs/EXPERIMENTS.md).

use std::path::PathBuf;

use serde::Serialize;
use snake_env::{Episode, SnakeEnv};
use snake_sim::gait::{GaitDriver, Serpenoid};

use crate::train::Task;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    task: Task,
    /// Amplitudes to try, deg.
    #[arg(long, value_delimiter = ',', default_value = "10,15,20,25,30,35,40")]
    amplitudes: Vec<f32>,
    /// Frequencies to try, Hz.
    #[arg(long, value_delimiter = ',', default_value = "0.2,0.3,0.4,0.5,0.6,0.8,1.0")]
    frequencies: Vec<f32>,
    /// Phase lags between joints to try, deg.
    #[arg(long, value_delimiter = ',', default_value = "30,45,60,75,90,120")]
    lags: Vec<f32>,
    /// Where `gait-search.json` goes.
    #[arg(long, default_value = "target/gait-search")]
    out: PathBuf,
}

/// One gait's episode.
#[derive(Debug, Clone, Serialize)]
pub struct Trial {
    pub gait: Serpenoid,
    pub episode: Episode,
}

fn trial(env: &mut SnakeEnv, gait: Serpenoid) -> Result<Trial, String> {
    env.reset(0).map_err(|e| e.to_string())?;
    let pd = GaitDriver::new(gait).pd;
    loop {
        let step = env.step_with(|j, angle, speed, t| {
            let (target, target_speed) = gait.reference(j, t as f32);
            pd.torque(target, target_speed, angle, speed)
        });
        if step.end.is_some() {
            return Ok(Trial { gait, episode: env.episode().clone() });
        }
    }
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let mut task = args.task.clone();
    task.randomise = 0.0;
    let config = task.config()?;
    let (range, speed) = (config.robot.joint_range_deg, config.robot.speed_limit_deg_s);
    let mut gaits = Vec::new();
    for &amplitude_deg in &args.amplitudes {
        for &frequency_hz in &args.frequencies {
            for &phase_lag_deg in &args.lags {
                let g = Serpenoid { amplitude_deg, frequency_hz, phase_lag_deg, offset_deg: 0.0 };
                if g.validate(range, speed).is_ok() {
                    gaits.push(g);
                }
            }
        }
    }
    if gaits.is_empty() {
        return Err("no gait of the grid keeps within the joint range and speed limit".into());
    }
    let bar = indicatif::ProgressBar::new(gaits.len() as u64);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(gaits.len());
    let chunks: Vec<&[Serpenoid]> = gaits.chunks(gaits.len().div_ceil(threads)).collect();
    let results: Vec<Result<Vec<Trial>, String>> = std::thread::scope(|s| {
        let handles: Vec<_> = chunks
            .iter()
            .map(|chunk| {
                let (config, bar) = (config.clone(), bar.clone());
                s.spawn(move || {
                    let mut env = SnakeEnv::new(config).map_err(|e| e.to_string())?;
                    chunk.iter().map(|g| trial(&mut env, *g).inspect(|_| bar.inc(1))).collect()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err("a search thread panicked".into())))
            .collect()
    });
    bar.finish_and_clear();
    let mut trials: Vec<Trial> =
        results.into_iter().collect::<Result<Vec<_>, _>>()?.into_iter().flatten().collect();
    trials.sort_by(|a, b| b.episode.forward_speed.total_cmp(&a.episode.forward_speed));
    println!("amplitude  frequency  lag    speed m/s  cost of transport  end");
    for t in trials.iter().take(10) {
        print_trial(t);
    }
    let full: Vec<&Trial> =
        trials.iter().filter(|t| !t.episode.end.is_some_and(|e| e.is_failure())).collect();
    let fastest = full.first().ok_or("no gait of the grid lasted the whole episode")?;
    let thriftiest = full
        .iter()
        .filter(|t| t.episode.cost_of_transport.is_some())
        .min_by(|a, b| {
            a.episode
                .cost_of_transport
                .partial_cmp(&b.episode.cost_of_transport)
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .ok_or("no gait of the grid made progress")?;
    println!("{} gaits within the limits, {} lasted the whole episode", trials.len(), full.len());
    print!("fastest:   ");
    print_trial(fastest);
    print!("thriftiest: ");
    print_trial(thriftiest);
    std::fs::create_dir_all(&args.out).map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(&trials).map_err(|e| e.to_string())?;
    std::fs::write(args.out.join("gait-search.json"), json).map_err(|e| e.to_string())?;
    println!("wrote {}", args.out.join("gait-search.json").display());
    Ok(())
}

fn print_trial(t: &Trial) {
    let e = &t.episode;
    println!(
        "{:>6.0} deg  {:>6.2} Hz  {:>3.0} deg  {:>9.3}  {:>17}  {}",
        t.gait.amplitude_deg,
        t.gait.frequency_hz,
        t.gait.phase_lag_deg,
        e.forward_speed,
        e.cost_of_transport.map_or("-".into(), |c| format!("{c:.3}")),
        e.end.map_or("-".into(), |e| format!("{e:?}"))
    );
}
