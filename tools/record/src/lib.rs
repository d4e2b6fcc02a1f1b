//! What a run looks like, kept as it runs and written when it ends: the modules' poses, the joints'
//! series and the moments things happen (faults latching, limiters engaging, the brain's lie, the
//! planner's moves). `rrd.rs` writes it as a Rerun recording, `animate.rs` as top and side GIFs of
//! the same frames.
//!
//! Nothing is sent while the run runs: each call appends to plain vectors, and the writers send
//! whole columns at the end, so a recorded run costs little more than an unrecorded one.
#![warn(missing_docs)]

mod animate;
mod firmware;
#[cfg(feature = "rerun")]
mod rrd;

use std::path::PathBuf;

use snake_brain::Path;
use snake_sim::{ModuleState, RobotSpec, Sim};

pub use firmware::FirmwareWatch;

/// The recording flags every command that runs the robot takes.
#[derive(Debug, Default, clap::Args)]
pub struct RecordArgs {
    /// Write a Rerun recording of the run to this file (`rerun FILE.rrd` opens it; the viewer:
    /// `pip install rerun-sdk==0.36.3`).
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
    /// Write `top.gif` and `side.gif` of the body into the output directory.
    #[arg(long)]
    pub animate: bool,
}

impl RecordArgs {
    /// A recorder for `spec`'s robot following `course`, or `None` when no flag asks for one;
    /// refused (before anything runs) where this build cannot write what is asked.
    pub fn recorder(&self, spec: &RobotSpec, course: Path) -> Result<Option<Recorder>, String> {
        if let Some(path) = self.rerun.as_ref().filter(|_| cfg!(not(feature = "rerun"))) {
            return Err(format!(
                "--rerun {}: built without Rerun (`--no-default-features`); build with the default features",
                path.display()
            ));
        }
        Ok((self.rerun.is_some() || self.animate).then(|| Recorder::new(spec, course)))
    }

    /// Writes what `recorder` kept: the recording and the animations the flags asked for, the
    /// GIFs into `out`. Returns the files written.
    pub fn write(&self, recorder: &Recorder, out: &std::path::Path) -> Result<Vec<PathBuf>, String> {
        let mut written = Vec::new();
        #[cfg(feature = "rerun")]
        if let Some(path) = &self.rerun {
            rrd::write(recorder, path).map_err(|e| format!("writing {}: {e}", path.display()))?;
            written.push(path.clone());
        }
        if self.animate {
            std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
            for view in animate::View::ALL {
                let path = out.join(view.file());
                animate::write(recorder, view, &path)
                    .map_err(|e| format!("writing {}: {e}", path.display()))?;
                written.push(path);
            }
        }
        Ok(written)
    }
}

/// How bad an event is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// Something the run did: a move, a lie.
    Info,
    /// A limiter engaged.
    Debug,
    /// A fault latched.
    Warn,
}

/// Something that happened at one moment.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Event {
    /// Sim time, s.
    pub time: f64,
    /// Entity path it belongs to (`joints/3/yaw`, `brain`, `planner`).
    pub path: String,
    /// How bad.
    pub level: Level,
    /// What happened.
    pub text: String,
}

/// One joint axis at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct AxisSample {
    /// True angle, rad.
    pub angle: f32,
    /// True rate, rad/s.
    pub speed: f32,
    /// Torque applied, N m.
    pub torque: f32,
}

/// One sample of the plant.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Frame {
    /// Sim time, s.
    pub time: f64,
    /// Every module, head first, in the commanded frame.
    pub modules: Vec<ModuleState>,
    /// Every joint's `[yaw, pitch]`.
    pub joints: Vec<[AxisSample; 2]>,
}

impl Frame {
    /// The centre of mass in the ground plane, m (the modules weigh the same).
    pub(crate) fn centre(&self) -> (f32, f32) {
        let n = self.modules.len().max(1) as f32;
        self.modules.iter().fold((0.0, 0.0), |(x, y), m| (x + m.position.x / n, y + m.position.y / n))
    }
}

/// A scalar series of its own times: a command sent only in some modes, the bus load.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Series {
    /// Sim times, s.
    pub times: Vec<f64>,
    /// Values.
    pub values: Vec<f64>,
}

/// The run as the recorder kept it.
#[derive(Debug)]
pub struct Recorder {
    spec: RobotSpec,
    course: Path,
    frames: Vec<Frame>,
    series: std::collections::BTreeMap<String, Series>,
    events: Vec<Event>,
    facts: Vec<(String, String)>,
}

impl Recorder {
    /// An empty recording of `spec`'s robot following `course`.
    pub fn new(spec: &RobotSpec, course: Path) -> Self {
        Self {
            spec: spec.clone(),
            course,
            frames: Vec::new(),
            series: Default::default(),
            events: Vec::new(),
            facts: Vec::new(),
        }
    }

    /// Keeps the plant as it is now.
    pub fn plant(&mut self, sim: &Sim) {
        let joints = (0..sim.spec().joints())
            .map(|j| {
                let (angles, speeds) = sim.joint_state(j);
                let torques = sim.applied().get(j).copied().unwrap_or_default();
                [0, 1].map(|a| AxisSample { angle: angles[a], speed: speeds[a], torque: torques[a] })
            })
            .collect();
        self.frames.push(Frame { time: sim.time(), modules: sim.modules(), joints });
    }

    /// Appends `value` at `time` to the series at `path`.
    pub fn scalar(&mut self, path: &str, time: f64, value: f64) {
        let s = self.series.entry(path.to_owned()).or_default();
        s.times.push(time);
        s.values.push(value);
    }

    /// Records an event.
    pub fn event(&mut self, time: f64, path: impl Into<String>, level: Level, text: impl Into<String>) {
        self.events.push(Event { time, path: path.into(), level, text: text.into() });
    }

    /// A run-level fact (N, the surface, a summary figure), shown once.
    pub fn fact(&mut self, name: &str, value: impl std::fmt::Display) {
        self.facts.push((name.to_owned(), value.to_string()));
    }

    /// The run's summary figures, as facts.
    pub fn summary(&mut self, s: &snake_sim::run::Summary) {
        self.fact("simulated", format!("{:.2} s", s.seconds));
        self.fact("distance", format!("{:.3} m", s.distance));
        self.fact("mean speed", format!("{:.3} m/s", s.mean_speed));
        self.fact("lateral drift", format!("{:.3} m", s.lateral_drift));
        self.fact("energy", format!("{:.1} J", s.energy));
        self.fact("cost of transport", format!("{:.3}", s.cost_of_transport));
    }

    /// Where the centre of mass started, m (the course starts there).
    fn start(&self) -> (f32, f32) {
        self.frames.first().map_or((0.0, 0.0), Frame::centre)
    }

    /// Points along the commanded course, from 1 m behind the start to 1 m past the farthest a
    /// module went along it.
    fn course_points(&self) -> Vec<(f32, f32)> {
        let (x0, y0) = self.start();
        let reach =
            self.frames.iter().flat_map(|f| f.modules.iter().map(|m| m.position.x - x0)).fold(1.0, f32::max);
        let length = reach + 2.0;
        (0..=COURSE_POINTS)
            .map(|k| {
                let s = -1.0 + length * k as f32 / COURSE_POINTS as f32;
                let (x, y) = match self.course {
                    Path::Line => (s, 0.0),
                    // The circle through the start tangent to +x, centre (0, radius): s m along it.
                    Path::Arc { radius } => {
                        (radius * (s / radius).sin(), radius * (1.0 - (s / radius).cos()))
                    }
                };
                (x0 + x, y0 + y)
            })
            .collect()
    }
}

/// How many segments draw the course.
const COURSE_POINTS: usize = 400;

/// The entity path of joint `j`'s `axis` (the module that carries it, 1-based).
fn joint_path(j: usize, axis: snake_protocol::Axis) -> String {
    let axis = match axis {
        snake_protocol::Axis::Yaw => "yaw",
        snake_protocol::Axis::Pitch => "pitch",
    };
    format!("joints/{}/{axis}", j + 1)
}

#[cfg(test)]
mod tests;
