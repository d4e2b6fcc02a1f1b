//! `snake pareto`: learned gaits against the serpenoids of a gait search, on speed and cost of
//! transport (issue 15, point 4): both Pareto fronts in one plot, and where the thesis's reward
//! puts its optimum among the serpenoids.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use serde::Deserialize;
use snake_env::Episode;
use snake_sim::gait::Serpenoid;

use super::eval::Summary;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Learned gaits as LABEL=DIR, DIR holding a `snake eval` report (`eval.json`).
    #[arg(required = true)]
    evals: Vec<String>,
    /// The serpenoids: a `snake gait-search` result.
    #[arg(long, default_value = "experiments/gait-search-n9/gait-search.json")]
    gaits: PathBuf,
    /// The SVG to write.
    #[arg(long, default_value = "target/pareto.svg")]
    out: PathBuf,
}

/// One gait on the plane: mean speed, m/s, and mean cost of transport, with the reward per
/// episode the thesis's weights gave it.
#[derive(Clone, Debug, PartialEq)]
struct Point {
    label: String,
    speed: f64,
    cost: f64,
    reward: f64,
}

#[derive(Deserialize)]
struct Trial {
    gait: Serpenoid,
    episode: Episode,
}

#[derive(Deserialize)]
struct Evaluated {
    episodes: Vec<Episode>,
}

/// The gaits no other is faster and cheaper than, slowest first.
fn front(points: &[Point]) -> Vec<Point> {
    let mut front: Vec<Point> = points
        .iter()
        .filter(|p| !points.iter().any(|q| q.speed >= p.speed && q.cost <= p.cost && q != *p))
        .cloned()
        .collect();
    front.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    front
}

/// The least cost of transport of any of `points` at `speed` or faster: what the serpenoid
/// charges to go at least that fast. `None` where none is that fast.
fn cost_at(points: &[Point], speed: f64) -> Option<f64> {
    points.iter().filter(|p| p.speed >= speed).map(|p| p.cost).min_by(f64::total_cmp)
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The serpenoids that lasted their episode and moved forward.
fn serpenoids(path: &Path) -> Result<Vec<Point>, String> {
    let trials: Vec<Trial> = read_json(path)?;
    let points: Vec<Point> = trials
        .iter()
        .filter(|t| !t.episode.end.is_some_and(|e| e.is_failure()))
        .filter_map(|t| {
            let g = &t.gait;
            Some(Point {
                label: format!("{} deg, {} Hz, lag {} deg", g.amplitude_deg, g.frequency_hz, g.phase_lag_deg),
                speed: t.episode.forward_speed,
                cost: t.episode.cost_of_transport?,
                reward: t.episode.reward,
            })
        })
        .collect();
    if points.is_empty() {
        return Err(format!("{}: no serpenoid lasted its episode and moved forward", path.display()));
    }
    Ok(points)
}

fn learned(arg: &str) -> Result<Point, String> {
    let (label, dir) = arg.split_once('=').ok_or_else(|| format!("{arg:?}: expected LABEL=DIR"))?;
    let path = PathBuf::from(dir).join("eval.json");
    let report: Evaluated = read_json(&path)?;
    let e = &report.episodes;
    // The means `snake eval` reports.
    let summary = Summary::of(e);
    let cost =
        summary.cost_of_transport.ok_or_else(|| format!("{}: no episode moved forward", path.display()))?;
    Ok(Point {
        label: label.to_string(),
        speed: summary.forward_speed,
        cost,
        reward: e.iter().map(|e| e.reward).sum::<f64>() / e.len() as f64,
    })
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let gaits = serpenoids(&args.gaits)?;
    let policies = args.evals.iter().map(|a| learned(a)).collect::<Result<Vec<_>, _>>()?;
    let serpenoid_front = front(&gaits);
    let learned_front = front(&policies);
    println!(
        "serpenoid front ({} of {} gaits that lasted their episode):",
        serpenoid_front.len(),
        gaits.len()
    );
    for p in &serpenoid_front {
        println!(
            "  {:>6.3} m/s  cost of transport {:.3}  reward {:>8.0}  {}",
            p.speed, p.cost, p.reward, p.label
        );
    }
    println!("learned gaits, against the cheapest serpenoid at least as fast:");
    for p in &policies {
        let verdict = match cost_at(&gaits, p.speed) {
            Some(c) if p.cost <= c => format!("no dearer than the serpenoid's {c:.3}"),
            Some(c) => format!("{:.2} times the serpenoid's {c:.3}", p.cost / c),
            None => "faster than every serpenoid".into(),
        };
        let front = if learned_front.contains(p) { ", on the learned front" } else { "" };
        println!(
            "  {:>6.3} m/s  cost of transport {:.3}  reward {:>8.0}  {}: {verdict}{front}",
            p.speed, p.cost, p.reward, p.label
        );
    }
    let best = gaits.iter().max_by(|a, b| a.reward.total_cmp(&b.reward)).ok_or("no serpenoid")?;
    println!(
        "the reward's best serpenoid: {} at {:.3} m/s, cost of transport {:.3}, reward {:.0}",
        best.label, best.speed, best.cost, best.reward
    );
    draw(&args.out, &gaits, &serpenoid_front, &policies, &learned_front, best)
        .map_err(|e| format!("{}: {e}", args.out.display()))?;
    println!("wrote {}", args.out.display());
    Ok(())
}

fn draw(
    path: &Path,
    gaits: &[Point],
    serpenoid_front: &[Point],
    policies: &[Point],
    learned_front: &[Point],
    best: &Point,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let all = || gaits.iter().chain(policies);
    let right = all().map(|p| p.speed).fold(0.0, f64::max) * 1.1;
    let top = all().map(|p| p.cost).fold(0.0, f64::max) * 1.1;
    let mut c = ChartBuilder::on(&root)
        .caption("Speed against cost of transport: serpenoids and learned gaits", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..right.max(0.1), 0f64..top.max(0.1))?;
    c.configure_mesh().x_desc("forward speed, m/s").y_desc("cost of transport").draw()?;
    let grey = RGBColor(150, 150, 150);
    c.draw_series(gaits.iter().map(|p| Circle::new((p.speed, p.cost), 3, grey.filled())))?
        .label("serpenoid (grid search)")
        .legend(move |(x, y)| Circle::new((x + 8, y), 3, grey.filled()));
    c.draw_series(LineSeries::new(serpenoid_front.iter().map(|p| (p.speed, p.cost)), BLACK.stroke_width(2)))?
        .label("serpenoid front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2)));
    let red = RGBColor(200, 30, 30);
    c.draw_series(LineSeries::new(learned_front.iter().map(|p| (p.speed, p.cost)), red.stroke_width(2)))?
        .label("learned front")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], red.stroke_width(2)));
    for p in policies {
        c.draw_series([Circle::new((p.speed, p.cost), 5, red.filled())])?;
        c.draw_series([Text::new(p.label.clone(), (p.speed, p.cost), ("sans-serif", 13))])?;
    }
    let blue = RGBColor(30, 80, 200);
    c.draw_series([TriangleMarker::new((best.speed, best.cost), 8, blue.filled())])?
        .label("the reward's best serpenoid")
        .legend(move |(x, y)| TriangleMarker::new((x + 8, y), 6, blue.filled()));
    c.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(speed: f64, cost: f64) -> Point {
        Point { label: format!("{speed}/{cost}"), speed, cost, reward: 0.0 }
    }

    #[test]
    fn the_front_keeps_what_nothing_beats_on_both_and_the_cost_at_a_speed_is_its_cheapest() {
        let points = [point(0.3, 0.1), point(0.5, 0.3), point(0.6, 0.2), point(1.0, 0.4), point(0.9, 0.5)];
        assert_eq!(front(&points), [point(0.3, 0.1), point(0.6, 0.2), point(1.0, 0.4)]);
        assert_eq!(cost_at(&points, 0.55), Some(0.2));
        assert_eq!(cost_at(&points, 0.95), Some(0.4));
        assert_eq!(cost_at(&points, 1.5), None);
    }
}
