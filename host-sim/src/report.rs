//! Run outputs: module trajectories as CSV and plots like thesis figs. 5.3 and 5.4.

use std::path::Path;

use plotters::prelude::*;

use crate::run::Sample;

/// Writes one row per module per sample: time, module, position, velocity, contact.
pub fn write_csv(path: &Path, samples: &[Sample]) -> Result<(), Box<dyn std::error::Error>> {
    let mut w = csv::Writer::from_path(path)?;
    w.write_record(["time_s", "module", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "contact"])?;
    for s in samples {
        for (i, m) in s.modules.iter().enumerate() {
            let (p, v) = (m.position, m.velocity);
            w.write_record([
                format!("{:.4}", s.time),
                (i + 1).to_string(),
                format!("{:.5}", p.x),
                format!("{:.5}", p.y),
                format!("{:.5}", p.z),
                format!("{:.5}", v.x),
                format!("{:.5}", v.y),
                format!("{:.5}", v.z),
                u8::from(m.contact).to_string(),
            ])?;
        }
    }
    w.flush()?;
    Ok(())
}

/// One panel: `value(sample, module)` over time for every module.
fn panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    samples: &[Sample],
    title: &str,
    y_label: &str,
    value: impl Fn(&Sample, usize) -> f32,
) -> Result<(), Box<dyn std::error::Error>> {
    let modules = samples.first().map_or(0, |s| s.modules.len());
    let t_max = samples.last().map_or(1.0, |s| s.time as f32).max(1e-3);
    let (lo, hi) = samples
        .iter()
        .flat_map(|s| (0..modules).map(|i| value(s, i)))
        .fold((f32::MAX, f32::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let pad = 0.05 * (hi - lo).max(1e-3);
    let mut c = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_max, (lo - pad)..(hi + pad))?;
    c.configure_mesh().x_desc("time (s)").y_desc(y_label).draw()?;
    for i in 0..modules {
        let color = Palette99::pick(i).to_rgba();
        c.draw_series(LineSeries::new(
            samples.iter().map(|s| (s.time as f32, value(s, i))),
            color.stroke_width(1),
        ))?
        .label(format!("module {}", i + 1))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    c.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    Ok(())
}

/// Module positions (fig. 5.3) and velocities (fig. 5.4), x and y in the commanded frame, and the
/// paths seen from above.
pub fn write_plots(dir: &Path, samples: &[Sample]) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir)?;
    type Pick = fn(&crate::sim::ModuleState) -> rapier3d::math::Vector;
    let figures: [(&str, &str, &str, Pick); 2] = [
        ("positions.svg", "positions", "m", |m| m.position),
        ("velocities.svg", "velocities", "m/s", |m| m.velocity),
    ];
    for (file, what, unit, pick) in figures {
        let path = dir.join(file);
        let root = SVGBackend::new(&path, (1000, 700)).into_drawing_area();
        root.fill(&WHITE)?;
        let halves = root.split_evenly((2, 1));
        for (area, (side, axis)) in halves.iter().zip([("along", 'x'), ("across", 'y')]) {
            let title = format!("Module {what} {side} the commanded direction");
            let label = format!("{axis} ({unit})");
            panel(area, samples, &title, &label, |s, i| {
                let v = pick(&s.modules[i]);
                if axis == 'x' { v.x } else { v.y }
            })?;
        }
        root.present()?;
    }
    write_paths(&dir.join("paths.svg"), samples)
}

fn write_paths(path: &Path, samples: &[Sample]) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (1000, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let points = samples.iter().flat_map(|s| s.modules.iter().map(|m| (m.position.x, m.position.y)));
    let (x0, x1, y0, y1) = points.fold((f32::MAX, f32::MIN, f32::MAX, f32::MIN), |(a, b, c, d), (x, y)| {
        (a.min(x), b.max(x), c.min(y), d.max(y))
    });
    let span = (x1 - x0).max(y1 - y0).max(0.1) / 2.0;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let mut c = ChartBuilder::on(&root)
        .caption("Module paths seen from above", ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d((cx - span)..(cx + span), (cy - span / 2.0)..(cy + span / 2.0))?;
    c.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw()?;
    let modules = samples.first().map_or(0, |s| s.modules.len());
    for i in 0..modules {
        let color = Palette99::pick(i).to_rgba();
        c.draw_series(LineSeries::new(
            samples.iter().map(|s| (s.modules[i].position.x, s.modules[i].position.y)),
            color,
        ))?;
    }
    root.present()?;
    Ok(())
}
