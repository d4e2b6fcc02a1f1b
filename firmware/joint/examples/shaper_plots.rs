//! Writes the command shaper's cases and the gain schedule as SVG plots, like thesis figs.
//! 5.35-5.37: `cargo run -p snake-joint --example shaper_plots -- [OUT_DIR]` (default
//! `target/plots`).
// Host-only tool: the firmware's no-panic lints guard data from the bus, not this.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use snake_joint::{GainSchedule, Shaper, ShaperLimits};

const DT: f32 = 0.005;
const DEG: f32 = std::f32::consts::PI / 180.0;
const LIMITS: ShaperLimits = ShaperLimits { speed: 65.0 * DEG, accel: 4.0 };

/// One curve: a name and (time, value) points.
type Series = (String, Vec<(f32, f32)>);

/// Samples a shaper for `seconds`, retargeting at the given times.
fn run(seconds: f32, commands: &[(f32, f32)]) -> (Series, Series, Series) {
    let mut shaper = Shaper::at_rest(0.0);
    let (mut pos, mut spd, mut cmd) = (vec![], vec![], vec![]);
    let mut target = 0.0;
    for i in 0..=(seconds / DT) as usize {
        let t = i as f32 * DT;
        for &(at, to) in commands {
            if (t - at).abs() < DT / 2.0 {
                shaper.retarget(to * DEG, LIMITS);
                target = to;
            }
        }
        let r = if i == 0 { shaper.reference() } else { shaper.step(DT) };
        pos.push((t, r.position / DEG));
        spd.push((t, r.speed / DEG));
        cmd.push((t, target));
    }
    (("shaped position".into(), pos), ("shaped speed".into(), spd), ("step command".into(), cmd))
}

fn chart(
    path: &Path,
    title: &str,
    axes: (&str, &str),
    series: &[Series],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (800, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let (x_max, y_min, y_max) = series
        .iter()
        .flat_map(|s| &s.1)
        .fold((0.0f32, 0.0f32, 0.0f32), |(x, lo, hi), p| (x.max(p.0), lo.min(p.1), hi.max(p.1)));
    let pad = 0.05 * (y_max - y_min).max(1.0);
    let mut c = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..x_max, (y_min - pad)..(y_max + pad))?;
    c.configure_mesh().x_desc(axes.0).y_desc(axes.1).draw()?;
    for (i, (name, points)) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        c.draw_series(LineSeries::new(points.iter().copied(), color.stroke_width(2)))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    c.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).map_or_else(|| PathBuf::from("target/plots"), PathBuf::from);
    std::fs::create_dir_all(&out)?;
    // Fig. 5.35: from rest, targets that do not reach the speed limit.
    let mut pos = vec![];
    let mut spd = vec![];
    for to in [5.0, 10.0, 20.0] {
        let (p, s, _) = run(1.2, &[(0.0, to)]);
        pos.push((format!("{to} deg"), p.1));
        spd.push((format!("{to} deg"), s.1));
    }
    chart(
        &out.join("shaper_from_rest_position.svg"),
        "Shaped position from rest (fig. 5.35)",
        ("time (s)", "deg"),
        &pos,
    )?;
    chart(
        &out.join("shaper_from_rest_speed.svg"),
        "Shaped speed from rest (fig. 5.35)",
        ("time (s)", "deg/s"),
        &spd,
    )?;
    // Fig. 5.36: retargeted before the first move finished, after it finished, and at the limit.
    let cases = [
        ("before_finished", "new command before the previous one finished", vec![(0.0, 20.0), (0.3, -10.0)]),
        ("after_finished", "new command after the previous one finished", vec![(0.0, 15.0), (1.2, 35.0)]),
        ("speed_limit", "long move reaching the speed limit", vec![(0.0, -40.0), (1.5, 40.0)]),
    ];
    for (file, title, commands) in cases {
        let (p, s, c) = run(3.5, &commands);
        chart(
            &out.join(format!("shaper_{file}_position.svg")),
            &format!("Position: {title}"),
            ("time (s)", "deg"),
            &[c, p],
        )?;
        chart(
            &out.join(format!("shaper_{file}_speed.svg")),
            &format!("Speed: {title}"),
            ("time (s)", "deg/s"),
            &[s],
        )?;
    }
    // Fig. 5.37: eq. 5.1 for a few K and c.
    let curves: Vec<Series> = [(2.0, 2.0), (5.0, 2.0), (5.0, 4.0), (20.0, 3.0)]
        .iter()
        .map(|&(k, c)| {
            let s = GainSchedule { min: 2.0, max: 10.0, k, c };
            (
                format!("K = {k}, c = {c}"),
                (0..=100).map(|i| (i as f32 * 0.01, s.gain(i as f32 * 0.01))).collect(),
            )
        })
        .collect();
    chart(
        &out.join("gain_schedule.svg"),
        "Gain schedule, eq. 5.1 (Gmin 2, Gmax 10)",
        ("|error|", "gain"),
        &curves,
    )?;
    println!("plots written to {}", out.display());
    Ok(())
}
