//! The recording as a Rerun file: the robot in 3D under `world/`, the joints' series under
//! `joints/<module>/<axis>/`, the bus under `bus/`, events where they happen, on the `sim_time`
//! timeline. Every time-varying entity goes out as whole columns (`send_columns`).

use rerun::{
    Cylinders3D, LineStrips3D, Quaternion, RecordingStream, Scalars, TextDocument, TextLog, TextLogLevel,
    TimeColumn, Transform3D, ViewCoordinates,
};
use snake_protocol::Axis;
use snake_sim::wheel_contacts;

use super::{AxisSample, Level, Recorder, joint_path};

/// The timeline every entity is on.
pub const TIMELINE: &str = "sim_time";

type Result<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

/// Writes `recorder` to `path`.
pub fn write(recorder: &Recorder, path: &std::path::Path) -> Result {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let rec = rerun::RecordingStreamBuilder::new("snake").save(path)?;
    facts(&rec, recorder)?;
    robot(&rec, recorder)?;
    joints(&rec, recorder)?;
    for (name, s) in &recorder.series {
        let time = TimeColumn::new_duration_secs(TIMELINE, s.times.iter().copied());
        rec.send_columns(
            name.as_str(),
            [time],
            Scalars::new(s.values.iter().copied()).columns_of_unit_batches()?,
        )?;
    }
    for e in &recorder.events {
        rec.set_duration_secs(TIMELINE, e.time);
        let level = match e.level {
            Level::Info => TextLogLevel::INFO,
            Level::Debug => TextLogLevel::DEBUG,
            Level::Warn => TextLogLevel::WARN,
        };
        rec.log(format!("{}/events", e.path), &TextLog::new(e.text.as_str()).with_level(level))?;
    }
    rec.flush_blocking()?;
    Ok(())
}

fn facts(rec: &RecordingStream, r: &Recorder) -> Result {
    let spec = &r.spec;
    let mut text = format!(
        "# The run\n\n| | |\n|---|---|\n| modules | {} |\n| surface | {:?} |\n| ground model | {:?} |\n| seed | {} |\n| physics step | {} ms |\n",
        spec.modules,
        spec.surface,
        spec.ground,
        spec.seed,
        spec.dt * 1e3
    );
    for (name, value) in &r.facts {
        text.push_str(&format!("| {name} | {value} |\n"));
    }
    rec.log_static("run", &TextDocument::from_markdown(text))?;
    Ok(())
}

/// The modules and their wheels as cylinders, moved by one transform per module and sample, and
/// the commanded course on the ground.
fn robot(rec: &RecordingStream, r: &Recorder) -> Result {
    rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    let spec = &r.spec;
    let along_x = Quaternion::from_xyzw(rotation_from_z_to(Axis::Yaw));
    let along_y = Quaternion::from_xyzw(rotation_from_z_to(Axis::Pitch));
    let times = || TimeColumn::new_duration_secs(TIMELINE, r.frames.iter().map(|f| f.time));
    for m in 0..spec.modules {
        let path = format!("world/robot/{}", m + 1);
        let colour = if m == 0 { [200, 60, 40] } else { [70, 110, 170] };
        rec.log_static(
            format!("{path}/body"),
            &Cylinders3D::from_lengths_and_radii([spec.link_length * 0.9], [spec.diameter / 2.0])
                .with_quaternions([along_x])
                .with_colors([colour]),
        )?;
        let wheels = wheel_contacts(spec).map(|c| [c.x, c.y, c.z + spec.wheel_radius]);
        rec.log_static(
            format!("{path}/wheels"),
            &Cylinders3D::from_lengths_and_radii([0.01; 4], [spec.wheel_radius; 4])
                .with_centers(wheels)
                .with_quaternions([along_y; 4])
                .with_colors([[40, 40, 40]; 4]),
        )?;
        let poses = r.frames.iter().filter_map(|f| f.modules.get(m));
        let transforms = Transform3D::update_fields()
            .with_many_translation(poses.clone().map(|s| s.position.to_array()))
            .with_many_quaternion(poses.map(|s| Quaternion::from_xyzw(s.rotation.to_array())));
        rec.send_columns(path.as_str(), [times()], transforms.columns_of_unit_batches()?)?;
    }
    let course = r.course_points().into_iter().map(|(x, y)| [x, y, 0.0]);
    rec.log_static("world/course", &LineStrips3D::new([course]).with_colors([[90, 160, 90]]))?;
    Ok(())
}

/// The quaternion `[x, y, z, w]` that turns a cylinder's own axis (z) onto `axis`'s: x for the
/// module's body (its yaw joints turn it about z, it points along x), y for a wheel's axle.
fn rotation_from_z_to(axis: Axis) -> [f32; 4] {
    let h = core::f32::consts::FRAC_1_SQRT_2;
    match axis {
        Axis::Yaw => [0.0, h, 0.0, h],
        Axis::Pitch => [-h, 0.0, 0.0, h],
    }
}

/// Each joint axis's angle, speed and torque, one column each.
fn joints(rec: &RecordingStream, r: &Recorder) -> Result {
    let joints = r.frames.first().map_or(0, |f| f.joints.len());
    type Pick = fn(&AxisSample) -> f32;
    let pick: [(&str, Pick); 3] = [("angle", |s| s.angle), ("speed", |s| s.speed), ("torque", |s| s.torque)];
    for j in 0..joints {
        for (a, axis) in [Axis::Yaw, Axis::Pitch].into_iter().enumerate() {
            let path = joint_path(j, axis);
            for (name, value) in pick {
                let samples: Vec<(f64, f64)> = r
                    .frames
                    .iter()
                    .filter_map(|f| Some((f.time, f64::from(value(f.joints.get(j)?.get(a)?)))))
                    .collect();
                let time = TimeColumn::new_duration_secs(TIMELINE, samples.iter().map(|s| s.0));
                let values = Scalars::new(samples.iter().map(|s| s.1));
                rec.send_columns(format!("{path}/{name}"), [time], values.columns_of_unit_batches()?)?;
            }
        }
    }
    Ok(())
}
