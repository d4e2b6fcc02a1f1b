//! Posture scenarios: a posture file (TOML, `postures/*.toml`) names the pitch joints' moves, their
//! order and shaper limits, and the modules the posture lifts off the ground; [`run_posture`] runs
//! one in lockstep on the brain's planner and records what the pitch axis and the body did.
//!
//! ```toml
//! name = "l-shape-7"
//! modules = 7
//! start_s = 0.5          # when the brain starts the posture
//! release_s = 8          # optional: when it takes it back (straight, boot parameters)
//! speed_deg_s = 40       # shaper speed limit of every move
//! accel_deg_s2 = 120     # shaper acceleration of the first move ...
//! accel_ratio = 0.3333   # ... and each next move's, as a fraction of the one before
//! params = { governor_gain = 3.0 }      # written to every pitch joint first
//! yaw_params = { governor_gain = 3.0 }  # ... and every yaw joint
//! lifted = [1, 2]        # modules off the ground at the end
//! transit = []           # modules the sequence lifts on its way and sets down again
//! moves = [{ module = 1, angle_deg = 40 }, { module = 2, angle_deg = 40 }]
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use snake_brain::{Move, Planner, Posture, PostureError};
use snake_joint::PARAMS;
use snake_protocol::{Axis, ModuleId};
use snake_sim::{GroundModel, ModuleState, RobotSpec, Sim};

use crate::lockstep::{Sil, SilConfig, SilError};

/// One move of a posture file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveSpec {
    /// The module carrying the pitch joint (1..N-1).
    pub module: u8,
    /// Its target, deg (positive raises the modules in front of the joint).
    pub angle_deg: f32,
}

/// A posture scenario as written in its file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureFile {
    /// Its name (the file's stem by convention).
    pub name: String,
    /// What it shows.
    #[serde(default)]
    pub description: String,
    /// Modules of the robot it is made for.
    pub modules: usize,
    /// When the brain starts it, s from the run's start (the joints first settle at 0).
    #[serde(default = "default_start")]
    pub start_s: f64,
    /// When the brain takes the posture back (`Brain::release_posture`: the moves reversed to 0,
    /// then the joints' boot parameters), s from the run's start; none: the posture holds.
    #[serde(default)]
    pub release_s: Option<f64>,
    /// Shaper speed limit of every move, deg/s.
    pub speed_deg_s: f32,
    /// Shaper acceleration of the first move, deg/s².
    pub accel_deg_s2: f32,
    /// Each next move's acceleration as a fraction of the one before: 1/3 for the thesis L-shape
    /// (each joint moves more of the body), 1 for its arch.
    #[serde(default = "default_ratio")]
    pub accel_ratio: f32,
    /// Modules the posture holds off the ground at the end.
    #[serde(default)]
    pub lifted: Vec<usize>,
    /// Modules the sequence lifts on its way and sets down again; every module in neither list
    /// must touch the ground throughout.
    #[serde(default)]
    pub transit: Vec<usize>,
    /// Joint parameters (by name, as in `docs/joint.md`) written to every pitch joint first.
    #[serde(default)]
    pub params: BTreeMap<String, f32>,
    /// The same for every yaw joint (a standing robot's; a crawling one keeps its gait's tuning).
    #[serde(default)]
    pub yaw_params: BTreeMap<String, f32>,
    /// The moves, in order.
    pub moves: Vec<MoveSpec>,
}

fn default_start() -> f64 {
    0.5
}

fn default_ratio() -> f32 {
    1.0
}

/// Why a posture file could not be used.
#[derive(Debug)]
pub enum PostureFileError {
    /// It could not be read.
    Io(PathBuf, std::io::Error),
    /// It is not a valid posture file.
    Toml(PathBuf, toml::de::Error),
    /// Its moves do not make a posture.
    Posture(PostureError),
    /// A move names a module outside 1..N-1.
    NoSuchJoint(u8),
    /// The posture is made for another number of modules.
    Modules {
        /// The file's `modules`.
        posture: usize,
        /// The robot's.
        robot: usize,
    },
    /// No joint parameter has this name.
    UnknownParam(String),
    /// `release_s` is not after `start_s`.
    ReleaseBeforeStart {
        /// The file's `start_s`.
        start_s: f64,
        /// Its `release_s`.
        release_s: f64,
    },
}

impl std::fmt::Display for PostureFileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Io(p, e) => write!(f, "{}: {e}", p.display()),
            Self::Toml(p, e) => write!(f, "{}: {e}", p.display()),
            Self::Posture(PostureError::Unstable) => write!(
                f,
                "the robot would fall: at some step its centre of mass would rest too near the end of the wheels on the ground, or beyond it (`snake posture` prints the margin)"
            ),
            Self::Posture(e) => write!(f, "the moves do not make a posture: {e:?}"),
            Self::NoSuchJoint(m) => write!(f, "module {m} carries no joint on this robot"),
            Self::Modules { posture, robot } => {
                write!(f, "the posture is made for {posture} modules, the robot has {robot}")
            }
            Self::UnknownParam(name) => write!(f, "no joint parameter is called {name}"),
            Self::ReleaseBeforeStart { start_s, release_s } => {
                write!(f, "release_s ({release_s} s) must come after start_s ({start_s} s)")
            }
        }
    }
}

impl std::error::Error for PostureFileError {}

/// The directory of the shipped posture files.
pub fn postures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("postures")
}

impl PostureFile {
    /// Reads `name_or_path`: a file, or the name of one in [`postures_dir`].
    pub fn find(name_or_path: &str) -> Result<Self, PostureFileError> {
        let path = Path::new(name_or_path);
        if path.is_file() {
            return Self::load(path);
        }
        Self::load(&postures_dir().join(format!("{name_or_path}.toml")))
    }

    /// Reads and parses a posture file.
    pub fn load(path: &Path) -> Result<Self, PostureFileError> {
        let text = std::fs::read_to_string(path).map_err(|e| PostureFileError::Io(path.into(), e))?;
        toml::from_str(&text).map_err(|e| PostureFileError::Toml(path.into(), e))
    }

    /// The posture the brain runs, with each move's acceleration from the ratio rule.
    pub fn posture(&self) -> Result<Posture, PostureFileError> {
        if let Some(release_s) = self.release_s.filter(|r| r.is_nan() || *r <= self.start_s) {
            return Err(PostureFileError::ReleaseBeforeStart { start_s: self.start_s, release_s });
        }
        let mut posture = Posture::new();
        for (axis, params) in [(Axis::Pitch, &self.params), (Axis::Yaw, &self.yaw_params)] {
            if let Some(name) = params.keys().find(|n| !PARAMS.iter().any(|p| p.name == n.as_str())) {
                return Err(PostureFileError::UnknownParam(name.clone()));
            }
            // In the table's order, which puts each gain's minimum before its maximum: lowering a
            // range then never passes through minimum > maximum, which the joint refuses.
            for p in PARAMS {
                if let Some(value) = params.get(p.name) {
                    posture.set_param(axis, p.id, *value).map_err(PostureFileError::Posture)?;
                }
            }
        }
        let mut accel = self.accel_deg_s2.to_radians();
        for m in &self.moves {
            let module = ModuleId::new(m.module)
                .filter(|id| usize::from(id.get()) < self.modules)
                .ok_or(PostureFileError::NoSuchJoint(m.module))?;
            let speed = self.speed_deg_s.to_radians();
            posture
                .push(Move { module, target: m.angle_deg.to_radians(), speed, accel })
                .map_err(PostureFileError::Posture)?;
            accel *= self.accel_ratio;
        }
        Ok(posture)
    }

    /// [`Self::posture`] for a robot of `modules` modules, refused if the file is made for
    /// another: its joint numbers and lifted modules mean nothing on a longer or shorter body.
    pub fn posture_for(&self, modules: usize) -> Result<Posture, PostureFileError> {
        if self.modules != modules {
            return Err(PostureFileError::Modules { posture: self.modules, robot: modules });
        }
        self.posture()
    }

    /// Each pitch joint's final target, rad (0 for the joints the posture leaves straight).
    pub fn targets(&self) -> Vec<f32> {
        (1..self.modules)
            .map(|j| {
                self.moves
                    .iter()
                    .find(|m| usize::from(m.module) == j)
                    .map_or(0.0, |m| m.angle_deg.to_radians())
            })
            .collect()
    }

    /// The robot it is made for, standing still on the yaw axis (a gait of zero amplitude), on
    /// the wheeled ground model: the fast model's axle friction joints hold a lifted module badly
    /// (its pitch speed reads several rad/s while its angle hardly moves), see `docs/planner.md`.
    pub fn sil_config(&self) -> SilConfig {
        let mut cfg = SilConfig::new(self.modules);
        cfg.gait.amplitude_deg = 0.0;
        cfg.spec.ground = GroundModel::Wheels;
        cfg
    }
}

/// The pitch axis and the body at one physics step.
#[derive(Clone, Debug, PartialEq)]
pub struct PostureSample {
    /// Time, s.
    pub time: f64,
    /// True pitch angle of each joint, rad.
    pub angle: Vec<f32>,
    /// True yaw angle of each joint, rad.
    pub yaw: Vec<f32>,
    /// True pitch speed, rad/s.
    pub speed: Vec<f32>,
    /// Pitch torque applied, N m.
    pub torque: Vec<f32>,
    /// The target each joint was last commanded, rad (empty where the nodes are other processes:
    /// [`sim_sample`]).
    pub command: Vec<f32>,
    /// The joint's shaped reference position, rad, and speed, rad/s (empty like `command`).
    pub reference: Vec<(f32, f32)>,
    /// Every module, head first.
    pub modules: Vec<ModuleState>,
}

/// Runs `file`'s posture on `sil` for `seconds` from the run's start (the brain starts it at
/// `start_s`, and releases it at `release_s` if the file says so), sampling every `every` physics
/// steps.
pub fn run_posture(
    sil: &mut Sil,
    file: &PostureFile,
    seconds: f64,
    every: u64,
) -> Result<Vec<PostureSample>, SilError> {
    run_posture_watched(sil, file, seconds, every, |_| {})
}

/// [`run_posture`], calling `watch` with the run before the first step and after every step, as
/// [`Sil::run_watched`] does.
pub fn run_posture_watched(
    sil: &mut Sil,
    file: &PostureFile,
    seconds: f64,
    every: u64,
    mut watch: impl FnMut(&Sil),
) -> Result<Vec<PostureSample>, SilError> {
    let posture = file.posture().map_err(SilError::Posture)?;
    let dt = f64::from(sil.sim().dt());
    let start = (file.start_s / dt).round() as u64;
    let release = file.release_s.map(|s| (s / dt).round() as u64);
    let steps = (seconds / dt).round() as u64;
    let mut posture = Some(posture);
    let mut samples = Vec::new();
    watch(sil);
    for k in 0..steps {
        if k >= start
            && let Some(p) = posture.take()
        {
            sil.brain_mut().start_posture(p).map_err(|e| SilError::Posture(PostureFileError::Posture(e)))?;
        }
        if release == Some(k) {
            sil.brain_mut().release_posture().map_err(|e| SilError::Posture(PostureFileError::Posture(e)))?;
        }
        sil.step()?;
        watch(sil);
        if k % every.max(1) == 0 {
            samples.push(sample(sil));
        }
    }
    Ok(samples)
}

fn sample(sil: &Sil) -> PostureSample {
    let shapers: Vec<_> = sil.nodes().map(|n| *n.joint(Axis::Pitch).shaper()).collect();
    PostureSample {
        command: shapers.iter().map(|s| s.target()).collect(),
        reference: shapers
            .iter()
            .map(|s| {
                let r = s.reference();
                (r.position, r.speed)
            })
            .collect(),
        ..sim_sample(sil.sim())
    }
}

/// What the simulator alone shows of the pitch axis and the body: for a run whose joint nodes are
/// other processes (`SocketSil`), where their shapers are not visible, so `command` and
/// `reference` stay empty ([`PostureFigures`] and [`report_figures`] need neither).
pub fn sim_sample(sim: &Sim) -> PostureSample {
    let joints = sim.spec().joints();
    let states: Vec<_> = (0..joints).map(|j| sim.joint_state(j)).collect();
    let pitch = Axis::Pitch.index();
    PostureSample {
        time: sim.time(),
        angle: states.iter().map(|(a, _)| a[pitch]).collect(),
        yaw: states.iter().map(|(a, _)| a[Axis::Yaw.index()]).collect(),
        speed: states.iter().map(|(_, s)| s[pitch]).collect(),
        torque: sim.applied().iter().map(|t| t[pitch]).collect(),
        command: Vec::new(),
        reference: Vec::new(),
        modules: sim.modules(),
    }
}

/// Joint `j`'s largest rate of change of angle over 10 ms windows of `samples`, rad/s.
fn max_rate(samples: &[PostureSample], j: usize) -> f32 {
    let angle = |s: &PostureSample| s.angle.get(j).copied().unwrap_or(0.0);
    let mut best = 0.0f32;
    let mut start = 0;
    for s in samples {
        while samples.get(start).is_some_and(|a| s.time - a.time > 0.010 + 1e-9) {
            start += 1;
        }
        if let Some(a) = samples.get(start).filter(|a| s.time - a.time >= 0.010 - 1e-9) {
            best = best.max(((angle(s) - angle(a)) / (s.time - a.time) as f32).abs());
        }
    }
    best
}

/// What a posture run measured, per pitch joint (module 1's joint first) and for the body.
#[derive(Clone, Debug, PartialEq)]
pub struct PostureFigures {
    /// |final angle - target|, rad.
    pub final_error: Vec<f32>,
    /// Largest excursion past the target in the direction of the move, rad (0 for joints the
    /// posture leaves straight: see `drift`).
    pub overshoot: Vec<f32>,
    /// Largest |angle| of a joint the posture leaves straight, rad.
    pub drift: Vec<f32>,
    /// Largest |yaw angle|, rad (the yaw axis stands straight unless a gait runs).
    pub yaw: Vec<f32>,
    /// Largest |speed| the simulator reports (what the firmware reads), rad/s.
    pub max_speed: Vec<f32>,
    /// Largest |change of angle| over 10 ms, rad/s: the joint's true rate. The simulator's speed
    /// reads above it where rapier's solved velocities and positions disagree (docs/planner.md).
    pub max_rate: Vec<f32>,
    /// Largest |torque|, N m.
    pub max_torque: Vec<f32>,
    /// Modules in neither `lifted` nor `transit` that lost ground contact at some sample.
    pub lost_contact: Vec<usize>,
    /// Whether each module touched the ground in the last sample.
    pub final_contact: Vec<bool>,
}

impl PostureFile {
    /// The samples from the posture's start: before it the robot settles onto its wheels.
    pub fn after_start(&self, samples: &[PostureSample]) -> Vec<PostureSample> {
        samples.iter().filter(|s| s.time >= self.start_s).cloned().collect()
    }
}

impl PostureFigures {
    /// What a run of `file` must show, as sentences, empty when it holds: every commanded angle
    /// reached within 1 deg without overshooting it by 1 deg, the straight joints straight, no
    /// joint over the speed or torque limit of `spec`, the ground kept by every module neither
    /// lifted nor in transit, and the lifted ones off it at the end.
    pub fn violations(&self, file: &PostureFile, spec: &RobotSpec) -> Vec<String> {
        let one_deg = 1f32.to_radians();
        let deg = |v: f32| v.to_degrees();
        let mut out = Vec::new();
        for j in 0..self.final_error.len() {
            let joint = j + 1;
            if self.final_error[j] > one_deg {
                out.push(format!("joint {joint} ends {:.2} deg off its target", deg(self.final_error[j])));
            }
            if self.overshoot[j] >= one_deg {
                out.push(format!("joint {joint} overshoots by {:.2} deg", deg(self.overshoot[j])));
            }
            if self.drift[j] > one_deg {
                out.push(format!("straight joint {joint} moved {:.2} deg", deg(self.drift[j])));
            }
            // The yaw joints hold the body straight but give a little while it is lifted and come
            // back: at most 2.9 deg (arch-11), 0.8 deg at the end.
            if self.yaw[j] > 4.0 * one_deg {
                out.push(format!("yaw joint {joint} gave {:.2} deg", deg(self.yaw[j])));
            }
            // The angle's own rate: the speed the simulator reports runs above it in the arches
            // (docs/planner.md), up to 70 deg/s on arch-11 while no angle moves faster than 17.
            if self.max_rate[j] > spec.speed_limit() {
                out.push(format!("joint {joint} moved at {:.1} deg/s", deg(self.max_rate[j])));
            }
            if self.max_torque[j] > spec.torque_limit {
                out.push(format!("joint {joint} drew {:.2} N m", self.max_torque[j]));
            }
        }
        if !self.lost_contact.is_empty() {
            out.push(format!("modules {:?} lost the ground", self.lost_contact));
        }
        for &m in &file.lifted {
            if self.final_contact.get(m - 1).copied().unwrap_or(false) {
                out.push(format!("module {m} should be off the ground"));
            }
        }
        out
    }

    /// Measures `samples` of a run of `file`.
    pub fn measure(file: &PostureFile, samples: &[PostureSample]) -> Self {
        let targets = file.targets();
        let last = samples.last();
        let per_joint = |f: &dyn Fn(&PostureSample, usize) -> f32| -> Vec<f32> {
            (0..targets.len()).map(|j| samples.iter().map(|s| f(s, j)).fold(0.0, f32::max)).collect()
        };
        let at = |v: &[f32], j: usize| v.get(j).copied().unwrap_or(0.0);
        let overshoot = per_joint(&|s, j| {
            let t = at(&targets, j);
            if t != 0.0 { ((at(&s.angle, j) - t) * t.signum()).max(0.0) } else { 0.0 }
        });
        let drift = per_joint(&|s, j| if at(&targets, j) == 0.0 { at(&s.angle, j).abs() } else { 0.0 });
        let lost_contact = (1..=file.modules)
            .filter(|m| !file.lifted.contains(m) && !file.transit.contains(m))
            .filter(|m| samples.iter().any(|s| s.modules.get(m - 1).is_some_and(|st| !st.contact)))
            .collect();
        Self {
            final_error: (0..targets.len())
                .map(|j| last.map_or(f32::INFINITY, |s| (at(&s.angle, j) - at(&targets, j)).abs()))
                .collect(),
            overshoot,
            drift,
            yaw: per_joint(&|s, j| at(&s.yaw, j).abs()),
            max_speed: per_joint(&|s, j| at(&s.speed, j).abs()),
            max_rate: (0..targets.len()).map(|j| max_rate(samples, j)).collect(),
            max_torque: per_joint(&|s, j| at(&s.torque, j).abs()),
            lost_contact,
            final_contact: last.map(|s| s.modules.iter().map(|m| m.contact).collect()).unwrap_or_default(),
        }
    }
}

/// The planner's moves and the figures of a run, one line each, as `snake posture` and the tests
/// print them.
pub fn report(planner: &Planner, f: &PostureFigures) -> String {
    format!("{}{}", report_moves(planner), report_figures(f))
}

/// The planner's moves, one line each: when each was sent, predicted and measured to settle.
pub fn report_moves(planner: &Planner) -> String {
    let time = |v: Option<f32>| v.map_or("-".to_string(), |v| format!("{v:.2} s"));
    let mut out = String::new();
    for (m, log) in planner.posture().moves().iter().zip(planner.log()) {
        out += &format!(
            "  joint {:>2} to {:>6.1} deg at {:>5.1} deg/s², sent {}, predicted within 1 deg {}, measured {}\n",
            m.module.get(),
            m.target.to_degrees(),
            m.accel.to_degrees(),
            time(log.sent_at),
            time(log.settle_at),
            time(log.settled_at),
        );
    }
    out
}

/// The figures of a run, one line each (what the simulator measured: the planner's log, in the
/// brain, may be another process's).
pub fn report_figures(f: &PostureFigures) -> String {
    let deg = |v: &[f32]| v.iter().map(|x| format!("{:.2}", x.to_degrees())).collect::<Vec<_>>().join(" ");
    let mut out = String::new();
    let torque = f.max_torque.iter().map(|t| format!("{t:.2}")).collect::<Vec<_>>().join(" ");
    out += &format!("  final error, deg:    {}\n", deg(&f.final_error));
    out += &format!("  overshoot, deg:      {}\n", deg(&f.overshoot));
    out += &format!("  straight joints' drift, deg: {}\n", deg(&f.drift));
    out += &format!("  largest yaw, deg:    {}\n", deg(&f.yaw));
    out += &format!("  peak speed, deg/s:   {} (as the simulator reports it)\n", deg(&f.max_speed));
    out += &format!("  peak rate, deg/s:    {} (the angle's change over 10 ms)\n", deg(&f.max_rate));
    out += &format!("  peak torque, N m:    {torque}\n");
    out += &format!("  lost ground contact: {:?}", f.lost_contact);
    out
}
