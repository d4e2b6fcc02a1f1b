//! What a training run leaves behind: one JSON line per episode (each reward term on its own) and
//! the reward curve (thesis figs. 5.1, 5.2).

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use snake_env::Episode;

/// One line of `episodes.jsonl`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Record {
    /// Episodes finished before this one.
    pub episode: u64,
    /// Which environment ran it.
    pub env: usize,
    /// Transitions so far over all environments.
    pub total_steps: u64,
    /// The summary, reward terms included.
    #[serde(flatten)]
    pub summary: Episode,
}

/// Appends records to a JSON-lines file.
#[derive(Debug)]
pub struct EpisodeLog(BufWriter<File>);

impl EpisodeLog {
    /// Opens `path` for appending (a resumed run continues its log).
    pub fn open(path: &Path) -> Result<Self, String> {
        let file = File::options()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Self(BufWriter::new(file)))
    }

    /// Writes one record.
    pub fn write(&mut self, record: &Record) -> Result<(), String> {
        let line = serde_json::to_string(record).map_err(|e| e.to_string())?;
        writeln!(self.0, "{line}").and_then(|()| self.0.flush()).map_err(|e| e.to_string())
    }
}

/// Reads a JSON-lines log back; a line that does not parse is an error naming its number.
pub fn read(path: &Path) -> Result<Vec<Record>, String> {
    let file = File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    BufReader::new(file)
        .lines()
        .enumerate()
        .map(|(i, line)| {
            let line = line.map_err(|e| e.to_string())?;
            serde_json::from_str(&line).map_err(|e| format!("{}:{}: {e}", path.display(), i + 1))
        })
        .collect()
}

/// The mean of each window of `n` values ending at each index (fewer at the start).
pub fn moving_average(values: &[f64], n: usize) -> Vec<f64> {
    let n = n.max(1);
    let mut sum = 0.0;
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            sum += v;
            if i >= n {
                sum -= values[i - n];
            }
            sum / (i + 1).min(n) as f64
        })
        .collect()
}

/// Episode return against episode, each run's raw returns faint and their 20-episode moving average
/// bold, as the thesis's reward figures show them.
pub fn write_reward_curves(path: &Path, title: &str, runs: &[(&str, Vec<f64>)]) -> Result<(), String> {
    let runs: Vec<(&str, Vec<(f64, f64)>)> =
        runs.iter().map(|(l, r)| (*l, r.iter().enumerate().map(|(i, r)| (i as f64, *r)).collect())).collect();
    write_curves(path, title, ("episode", "episode reward"), &runs)
}

/// Any per-episode figure against any x (episode, wall-clock seconds), drawn as
/// [`write_reward_curves`] draws the reward; `axes` are the x and y descriptions.
pub fn write_curves(
    path: &Path,
    title: &str,
    axes: (&str, &str),
    runs: &[(&str, Vec<(f64, f64)>)],
) -> Result<(), String> {
    draw(path, title, axes, runs).map_err(|e| format!("{}: {e}", path.display()))
}

fn draw(
    path: &Path,
    title: &str,
    (x, y): (&str, &str),
    runs: &[(&str, Vec<(f64, f64)>)],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (1000, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let right = runs.iter().flat_map(|(_, r)| r.iter().map(|p| p.0)).fold(1.0, f64::max);
    let all = runs.iter().flat_map(|(_, r)| r.iter().map(|p| p.1));
    let (lo, hi) = all.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo < hi { (lo, hi) } else { (-1.0, 1.0) };
    let mut c = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..right, lo..hi)?;
    c.configure_mesh().x_desc(x).y_desc(y).draw()?;
    for (k, (label, points)) in runs.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        c.draw_series(LineSeries::new(points.iter().copied(), color.mix(0.25)))?;
        let returns: Vec<f64> = points.iter().map(|p| p.1).collect();
        let smooth = points.iter().zip(moving_average(&returns, 20)).map(|(p, r)| (p.0, r));
        c.draw_series(LineSeries::new(smooth, color.stroke_width(2)))?
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2)));
    }
    c.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_moving_average_starts_short_and_then_slides() {
        assert_eq!(moving_average(&[2.0, 4.0, 6.0, 8.0], 2), vec![2.0, 3.0, 5.0, 7.0]);
    }

    #[test]
    fn records_round_trip_through_the_log() {
        let dir = std::env::temp_dir().join(format!("snake-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("episodes.jsonl");
        let _ = std::fs::remove_file(&path);
        let mut log = EpisodeLog::open(&path).unwrap();
        let summary = Episode { steps: 3, reward: -1.5, ..Episode::default() };
        log.write(&Record { episode: 0, env: 1, total_steps: 3, summary: summary.clone() }).unwrap();
        drop(log);
        let back = read(&path).unwrap();
        assert_eq!(back.len(), 1);
        assert_eq!(back[0].summary, summary);
        std::fs::write(&path, "{not json}\n").unwrap();
        assert!(read(&path).unwrap_err().contains(":1:"));
    }
}
