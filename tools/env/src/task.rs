//! The task as its users name it, in the words of `snake train`'s flags and of the Python
//! environment's keyword arguments: one parser, so the CLI and the binding cannot drift apart.

use std::path::Path;

use serde::{Deserialize, Serialize};
use snake_policy::Layout;
use snake_policy::residual::Base;
use snake_protocol::Axis;
use snake_sim::{FaultSpec, RobotSpec, Surface, SurfaceChoice};

use crate::{Course, EnvConfig, EnvError, RandomFaults, RandomSurface, SnakeEnv};

/// Robot, faults, surface, initial states and path, each as text or a number a user types. With the
/// `clap` feature they are also command-line flags, the doc comments their help.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, default)]
pub struct Task {
    /// Modules in the robot.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 9,
        value_parser = clap::value_parser!(u8).range(i64::from(*MODULES.start())..=i64::from(*MODULES.end()))))]
    pub modules: u8,
    /// Plant faults: `none`, `thesis` (section 5.1.5: module 3 stuck at 0 ± 0.05 deg, module 5
    /// unpowered, module 7 stuck at 6.8 ± 0.02 deg; needs 8 or more modules), `random` or
    /// `random:K` (each episode draws 0 to K yaw joints, 3 by default, each stuck at an angle within
    /// ±30 deg or unpowered, half and half), `lost` or `lost:K` (0 to K lost nodes, 1 by default:
    /// modules whose joints are unpowered and never read, observed as 0 as the brain does a passive
    /// link), or a robot spec TOML whose `faults` are taken.
    #[cfg_attr(feature = "clap", arg(long, default_value = "none"))]
    pub faults: String,
    /// Surface: `training`, `unseen-1`, `unseen-2`, `unseen-3` (thesis tables 3.3 and 5.1), or
    /// `random` (each episode draws one: friction log-uniform in 0.5 to 6, stiffness 2e3 to 4e4 N/m,
    /// damping 40 to 64 N s/m) or `random:LO-HI` (the friction within LO to HI).
    #[cfg_attr(feature = "clap", arg(long, default_value = "training"))]
    pub surface: String,
    /// Probability of a randomised initial state (±15 deg, ±60 deg/s on the yaw joints).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 0.5))]
    pub randomise: f32,
    /// Commanded path: `straight`, or an arc's radius in metres (`arc:2.5`, `arc:-2.5` turns right).
    #[cfg_attr(feature = "clap", arg(long, default_value = "straight"))]
    pub course: String,
    /// Episode time limit, simulated seconds.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 20.0))]
    pub episode_seconds: f32,
    /// Physics step, milliseconds (default 1; `snake train`'s preset may choose another); the
    /// control period (20 ms) must be a whole number of them.
    #[cfg_attr(feature = "clap", arg(long))]
    pub physics_ms: Option<f32>,
    /// A residual actor: its torques are added to those of a serpenoid steered onto the line
    /// (`snake_policy::residual`, 30 deg at the clock's 0.5 Hz). `snake eval` and `snake run` take
    /// it from the policy.
    #[cfg_attr(feature = "clap", arg(long))]
    pub residual: bool,
}

impl Default for Task {
    fn default() -> Self {
        Self {
            modules: 9,
            faults: "none".into(),
            surface: "training".into(),
            randomise: 0.5,
            course: "straight".into(),
            episode_seconds: 20.0,
            physics_ms: None,
            residual: false,
        }
    }
}

/// Fewest and most modules a task takes: the joint firmware's module ids and the policy layout.
pub const MODULES: std::ops::RangeInclusive<u8> = 4..=16;

/// The names of the surfaces a task takes.
pub fn surfaces() -> Vec<&'static str> {
    Surface::NAMED.iter().map(|(n, _)| *n).collect()
}

/// The thesis's defective robot (section 5.1.5), on the yaw joints of modules 3, 5 and 7.
pub fn thesis_faults() -> Vec<FaultSpec> {
    vec![
        FaultSpec::Stuck { module: 3, axis: Axis::Yaw, angle_deg: 0.0, tolerance_deg: 0.05 },
        FaultSpec::Unpowered { module: 5, axis: Axis::Yaw },
        FaultSpec::Stuck { module: 7, axis: Axis::Yaw, angle_deg: 6.8, tolerance_deg: 0.02 },
    ]
}

/// The draw of `random`, `random:K` or `lost:K` (K the most faulty joints in an episode); `None`
/// for any other `faults`.
fn random_faults(arg: &str) -> Result<Option<RandomFaults>, String> {
    let (kind, k) = arg.split_once(':').map_or((arg, None), |(kind, k)| (kind, Some(k)));
    let (lost_share, default) = match kind {
        "random" => (0.0, RandomFaults::default().max_faults),
        "lost" => (1.0, 1),
        _ => return Ok(None),
    };
    let max_faults = match k {
        None => default,
        Some(k) => k.parse().map_err(|_| format!("faults {arg}: K in `{kind}:K` is a count of joints"))?,
    };
    Ok(Some(RandomFaults { max_faults, lost_share, ..RandomFaults::default() }))
}

impl Task {
    /// The residual base the environment adds the actions to, with `residual`.
    pub fn base(&self) -> Option<Base> {
        self.residual.then_some(Base::SERPENOID)
    }

    /// The environment configuration, validated by building one environment: a fault on a module
    /// the robot does not have, an unknown surface or course, or numbers out of range are refused
    /// here with what was wrong.
    pub fn config(&self) -> Result<EnvConfig, EnvError> {
        if !MODULES.contains(&self.modules) {
            return Err(EnvError(format!(
                "{} modules: a robot has {} to {}",
                self.modules,
                MODULES.start(),
                MODULES.end()
            )));
        }
        let random_surface = RandomSurface::parse(&self.surface).map_err(EnvError)?;
        if random_surface.is_none() && Surface::named(&self.surface).is_none() {
            return Err(EnvError(format!(
                "surface {:?}: one of {}, or random or random:LO-HI (a friction range)",
                self.surface,
                surfaces().join(", ")
            )));
        }
        let physics_ms = self.physics_ms.unwrap_or(1.0);
        if !(physics_ms.is_finite() && physics_ms > 0.0) {
            return Err(EnvError(format!("physics step {physics_ms} ms: a positive number of ms")));
        }
        let mut robot =
            RobotSpec { modules: usize::from(self.modules), dt: physics_ms * 1e-3, ..RobotSpec::default() };
        if random_surface.is_none() {
            robot.surface = SurfaceChoice::Named(self.surface.clone());
        }
        let random_faults = random_faults(&self.faults).map_err(EnvError)?;
        robot.faults = match self.faults.as_str() {
            "none" => Vec::new(),
            "thesis" => thesis_faults(),
            _ if random_faults.is_some() => Vec::new(),
            path => {
                RobotSpec::load(Path::new(path)).map_err(|e| EnvError(format!("faults {path}: {e}")))?.faults
            }
        };
        // One syntax for the courses of `snake train` and the paths of `snake run`.
        let course =
            match self.course.parse().map_err(|e| EnvError(format!("course {}: {e}", self.course)))? {
                snake_brain::Path::Line => Course::Straight { heading_deg: 0.0 },
                snake_brain::Path::Arc { radius } => Course::Arc { radius_m: radius },
            };
        if !self.episode_seconds.is_finite() {
            return Err(EnvError(format!("episode of {} s", self.episode_seconds)));
        }
        let config = EnvConfig {
            robot,
            random_faults,
            random_surface,
            randomise: self.randomise,
            course,
            max_seconds: self.episode_seconds,
            residual: self.base(),
            ..EnvConfig::default()
        };
        SnakeEnv::new(config.clone())?;
        Ok(config)
    }

    /// The observation and action sizes of this task's robot.
    pub fn layout(&self) -> Result<Layout, EnvError> {
        Layout::new(self.modules).map_err(|_| EnvError(format!("{} modules: out of range", self.modules)))
    }

    /// This task on robots of each of `lengths` modules (a modular policy's mix), in that order.
    pub fn mix(&self, lengths: &[u8]) -> Vec<Task> {
        lengths.iter().map(|&modules| Task { modules, ..self.clone() }).collect()
    }

    /// `count` environments of this task.
    pub fn envs(&self, count: usize) -> Result<Vec<SnakeEnv>, EnvError> {
        let config = self.config()?;
        (0..count).map(|_| SnakeEnv::new(config.clone())).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_faults_take_a_count_or_the_default_and_leave_paths_alone() {
        assert_eq!(random_faults("random").unwrap().map(|f| f.max_faults), Some(3));
        assert_eq!(random_faults("random:5").unwrap().map(|f| f.max_faults), Some(5));
        assert!(random_faults("random:many").unwrap_err().contains("random:many"));
        assert!(random_faults("lost:").unwrap_err().contains("lost:K"));
        assert_eq!(random_faults("thesis").unwrap(), None);
        assert_eq!(random_faults("faults/random.toml").unwrap(), None);
        let lost = random_faults("lost:2").unwrap().unwrap();
        assert_eq!((lost.max_faults, lost.lost_share), (2, 1.0));
        assert_eq!(random_faults("lost").unwrap().map(|f| f.max_faults), Some(1));
        assert_eq!(random_faults("random").unwrap().map(|f| f.lost_share), Some(0.0));
    }

    #[test]
    fn what_a_user_can_get_wrong_is_refused_with_what_was_wrong() {
        let refused = |task: Task| task.config().unwrap_err().0;
        assert!(refused(Task { modules: 3, ..Task::default() }).contains("3 modules"));
        assert!(refused(Task { surface: "ice".into(), ..Task::default() }).contains("\"ice\""));
        assert!(refused(Task { course: "zigzag".into(), ..Task::default() }).contains("zigzag"));
        assert!(refused(Task { randomise: 1.5, ..Task::default() }).contains("probability"));
        assert!(refused(Task { physics_ms: Some(f32::NAN), ..Task::default() }).contains("physics step"));
        // The thesis's faults reach module 7: a 6-module robot has joints on modules 1..=5.
        assert!(refused(Task { modules: 6, faults: "thesis".into(), ..Task::default() }).contains("module"));
        assert!(refused(Task { faults: "no/such/spec.toml".into(), ..Task::default() }).contains("no/such"));
    }

    #[test]
    fn the_defaults_are_the_thesis_task() {
        let config = Task::default().config().unwrap();
        assert_eq!(config.robot.modules, 9);
        assert_eq!(config.randomise, 0.5);
        assert!(config.robot.faults.is_empty() && config.random_faults.is_none());
        assert_eq!(
            Task { faults: "thesis".into(), ..Task::default() }.config().unwrap().robot.faults,
            thesis_faults()
        );
    }
}
