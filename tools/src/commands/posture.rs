//! `snake posture NAME`: a posture scenario (`firmware/ports/sil/postures/NAME.toml`, or a file)
//! run by the brain's planner in the loop, with the plots of thesis figs. 5.38-5.41.

use std::path::{Path, PathBuf};

use crate::error::Error;
use plotters::prelude::*;
use snake_record::{FirmwareWatch, Level, RecordArgs, Recorder};
use snake_sil::lockstep::body_geometry;
use snake_sil::posture::{
    PostureFigures, PostureFile, PostureSample, postures_dir, report, run_posture_watched,
};
use snake_sil::{Sil, SilConfig};

/// What the yaw axis does while the posture runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Yaw {
    /// Straight.
    None,
    /// The serpenoid: crawling with the posture (hybrid operation).
    Serpenoid,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The posture: a name from the postures directory or a path to a posture file.
    name: String,
    /// Simulated seconds.
    #[arg(long, default_value_t = 12.0)]
    seconds: f64,
    /// The yaw axis meanwhile: `none` (straight) or `serpenoid` (hybrid operation: crawling).
    #[arg(long, value_enum, default_value_t = Yaw::None)]
    yaw: Yaw,
    /// Where the plots go.
    #[arg(long, default_value = "target/snake-posture")]
    out: PathBuf,
    #[command(flatten)]
    record: RecordArgs,
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let file = PostureFile::find(&args.name)
        .map_err(|e| Error::input(format!("{e} (shipped: {})", postures_dir().display())))?;
    let mut cfg = file.sil_config();
    if args.yaw == Yaw::Serpenoid {
        cfg.gait = SilConfig::new(file.modules).gait;
    }
    let body = body_geometry(&cfg.spec);
    let moves = file.posture().map_err(|e| Error::input(e.to_string()))?;
    let s = body.stability(file.modules as u8, moves.moves());
    println!(
        "static stability: the centre of mass at least {:.3} m inside the wheels on the ground (step {}), falls {:.1} deg at most (limits {:.3} m, {:.1} deg)",
        s.margin,
        s.step,
        s.fall.to_degrees(),
        body.margin,
        body.max_fall.to_degrees()
    );
    let mut sil = Sil::new(cfg)?;
    let mut recorder =
        args.record.recorder(sil.sim().spec(), snake_brain::Path::Line).map_err(Error::input)?;
    let mut watch = FirmwareWatch::default();
    let samples = run_posture_watched(&mut sil, &file, args.seconds, 1, |sil| {
        if let Some(r) = recorder.as_mut() {
            watch.sample(r, sil);
        }
    })?;
    let planner = sil.brain().planner();
    if let Some(r) = recorder.as_mut() {
        record_moves(r, planner);
        r.fact("posture", format!("{}: {} -> {:?}", file.name, file.description, planner.status()));
        for path in args.record.write(r, &args.out)? {
            println!("  wrote {}", path.display());
        }
    }
    println!("{}: {} ({} modules) -> {:?}", file.name, file.description, file.modules, planner.status());
    let after = file.after_start(&samples);
    let f = PostureFigures::measure(&file, &after);
    println!("{}", report(planner, &f));
    let missed = f.violations(&file, sil.sim().spec());
    if missed.is_empty() {
        println!("  every angle reached within 1 deg, within the joint limits, the ground kept");
    }
    println!("  (lifted {:?}, in transit {:?})", file.lifted, file.transit);
    if let (Some(first), Some(last)) = (after.first(), after.last()) {
        let tail = |s: &PostureSample| s.modules.last().map_or(0.0, |m| m.position.x);
        println!("  tail module moved {:+.3} m along the body axis", tail(last) - tail(first));
    }
    std::fs::create_dir_all(&args.out).map_err(|e| crate::error::io(&args.out, e))?;
    let pitch = args.out.join(format!("{}-pitch.svg", file.name));
    let side = args.out.join(format!("{}-side.svg", file.name));
    // The figures above use every physics step; 10 ms is plenty for the plots.
    let thinned: Vec<_> = samples.iter().step_by(10).cloned().collect();
    plot_pitch(&pitch, &file, &thinned).map_err(|e| e.to_string())?;
    // Midway through the sequence: between the first setpoint and the last predicted settle.
    let log = planner.log();
    let first = log.first().and_then(|l| l.sent_at).map_or(file.start_s, f64::from);
    let last = log.iter().filter_map(|l| l.settle_at).fold(first as f32, f32::max);
    let end = samples.last().map_or(args.seconds, |s| s.time);
    plot_side(&side, &file, &thinned, [file.start_s, (first + f64::from(last)) / 2.0, end])
        .map_err(|e| e.to_string())?;
    println!("  plots: {} {}", pitch.display(), side.display());
    if missed.is_empty() {
        Ok(())
    } else {
        Err(Error::check(format!("{}: {}", file.name, missed.join("; "))))
    }
}

type Plot = Result<(), Box<dyn std::error::Error>>;

/// The planner's moves as events: each setpoint sent, its predicted settle and its settle.
fn record_moves(r: &mut Recorder, planner: &snake_brain::Planner) {
    for (k, (m, log)) in planner.posture().moves().iter().zip(planner.log()).enumerate() {
        let what =
            format!("move {} (module {} pitch to {:.1} deg)", k + 1, m.module.get(), m.target.to_degrees());
        let moments =
            [(log.sent_at, "sent"), (log.settle_at, "predicted to settle"), (log.settled_at, "settled")];
        for (at, how) in moments {
            if let Some(t) = at {
                r.event(f64::from(t), "planner", Level::Info, format!("{what}: {how}"));
            }
        }
    }
}

fn range(values: impl Iterator<Item = f32>, pad: f32) -> std::ops::Range<f32> {
    let (lo, hi) = values.fold((0.0f32, 0.0f32), |(lo, hi), v| (lo.min(v), hi.max(v)));
    (lo - pad)..(hi + pad)
}

/// Figs. 5.38/5.40: each moving pitch joint's angle and speed (thick) with the shaped command
/// (thin) and the target it was sent (thin, light).
fn plot_pitch(path: &Path, file: &PostureFile, samples: &[PostureSample]) -> Plot {
    let root = SVGBackend::new(path, (1000, 800)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 1));
    let end = samples.last().map_or(1.0, |s| s.time as f32);
    let joints: Vec<usize> = file.moves.iter().map(|m| usize::from(m.module) - 1).collect();
    type Pick = fn(&PostureSample, usize) -> [f32; 3];
    let position: Pick = |s, j| [s.angle[j], s.reference[j].0, s.command[j]];
    let speed: Pick = |s, j| [s.speed[j], s.reference[j].1, f32::NAN];
    for (area, (title, pick)) in
        panels.iter().zip([("pitch angle, deg", position), ("pitch speed, deg/s", speed)])
    {
        let values = samples.iter().flat_map(|s| joints.iter().flat_map(move |&j| pick(s, j)));
        let y = range(values.filter(|v| v.is_finite()).map(f32::to_degrees), 2.0);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{}: {title}", file.name), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0f32..end, y)?;
        chart.configure_mesh().x_desc("time, s").y_desc(title).draw()?;
        for (i, &j) in joints.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            for (k, width, alpha) in [(2usize, 1, 0.35), (1, 1, 1.0), (0, 2, 1.0)] {
                let points: Vec<_> = samples
                    .iter()
                    .map(|s| (s.time as f32, pick(s, j)[k].to_degrees()))
                    .filter(|(_, v)| v.is_finite())
                    .collect();
                let style = colour.mix(alpha).stroke_width(width);
                let series = chart.draw_series(LineSeries::new(points, style))?;
                if k == 0 {
                    series.label(format!("joint {}", j + 1)).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                }
            }
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    }
    root.present()?;
    Ok(())
}

/// Figs. 5.39/5.41: the body seen from the side at the three `times` (initial, intermediate,
/// final), with each module's path.
fn plot_side(path: &Path, file: &PostureFile, samples: &[PostureSample], times: [f64; 3]) -> Plot {
    let root = SVGBackend::new(path, (1000, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let xs = range(samples.iter().flat_map(|s| s.modules.iter().map(|m| m.position.x)), 0.1);
    let zs = 0.0f32
        ..(samples.iter().flat_map(|s| s.modules.iter().map(|m| m.position.z)).fold(0.3, f32::max) + 0.1);
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: side view (head at the right)", file.name), ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(xs, zs)?;
    chart.configure_mesh().x_desc("x, m").y_desc("height of the module centres, m").draw()?;
    let modules = samples.first().map_or(0, |s| s.modules.len());
    for m in 0..modules {
        let path: Vec<_> =
            samples.iter().filter_map(|s| s.modules.get(m)).map(|p| (p.position.x, p.position.z)).collect();
        chart.draw_series(LineSeries::new(path, BLACK.mix(0.3)))?;
    }
    for ((t, label), colour) in times.iter().zip(["initial", "intermediate", "final"]).zip([BLUE, GREEN, RED])
    {
        let Some(s) = samples.iter().find(|s| s.time >= *t).or(samples.last()) else { continue };
        let body: Vec<_> = s.modules.iter().map(|m| (m.position.x, m.position.z)).collect();
        chart
            .draw_series(LineSeries::new(body.clone(), colour.stroke_width(2)))?
            .label(format!("{label}, {:.1} s", s.time))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(body.iter().map(|p| Circle::new(*p, 4, colour.filled())))?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}
