//! The robot spec: everything that defines a simulated robot, read from TOML, with the thesis's
//! values as defaults (tables 3.1-3.3).

use serde::{Deserialize, Serialize};
use snake_protocol::Axis;
use snake_protocol::limits::THESIS;

use crate::surface::Surface;

/// Which ground contact model the simulator uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum GroundModel {
    /// Explicit anisotropic friction forces at each wheel's contact point; no rapier contacts. Fast,
    /// for bulk runs and training.
    Fast,
    /// Wheels as rigid bodies on free axles, touching the ground through rapier contacts. The
    /// reference the fast model is checked against.
    Wheels,
}

/// A surface by name (`training`, `unseen-1`, `unseen-2`, `unseen-3`) or by its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SurfaceChoice {
    /// One of [`Surface::NAMED`].
    Named(String),
    /// User-defined parameters.
    Custom(Surface),
}

/// A fault of the plant, on the joint carried by `module` (modules 1..N-1 carry the joints
/// between module i and i+1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FaultSpec {
    /// The joint is locked at `angle_deg`, free only within ±`tolerance_deg` (thesis 5.1.5).
    Stuck {
        /// Module carrying the joint.
        module: usize,
        /// Which joint of the module.
        axis: Axis,
        /// Where it is stuck, deg.
        angle_deg: f32,
        /// How far it can still move either way, deg.
        tolerance_deg: f32,
    },
    /// The motor gives no torque and draws no current; the joint moves freely.
    Unpowered {
        /// Module carrying the joint.
        module: usize,
        /// Which joint.
        axis: Axis,
    },
    /// The motor gives only `scale` of the commanded torque.
    Weak {
        /// Module carrying the joint.
        module: usize,
        /// Which joint.
        axis: Axis,
        /// Torque factor, 0..=1.
        scale: f32,
    },
    /// Gaussian noise on the encoder angle.
    EncoderNoise {
        /// Module carrying the joint.
        module: usize,
        /// Which joint.
        axis: Axis,
        /// Standard deviation, deg.
        std_deg: f32,
    },
    /// The encoder reading is invalid with this probability each step.
    EncoderDropout {
        /// Module carrying the joint.
        module: usize,
        /// Which joint.
        axis: Axis,
        /// Probability per step, 0..=1.
        probability: f32,
    },
}

/// Short, for tables: `3 yaw stuck +6.8°`, `5 yaw unpowered`.
impl std::fmt::Display for FaultSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (module, axis) = self.joint();
        let axis = match axis {
            Axis::Yaw => "yaw",
            Axis::Pitch => "pitch",
        };
        write!(f, "{module} {axis} ")?;
        match *self {
            FaultSpec::Stuck { angle_deg, .. } => write!(f, "stuck {angle_deg:+.1}°"),
            FaultSpec::Unpowered { .. } => write!(f, "unpowered"),
            FaultSpec::Weak { scale, .. } => write!(f, "weak ×{scale:.2}"),
            FaultSpec::EncoderNoise { .. } => write!(f, "encoder noise"),
            FaultSpec::EncoderDropout { .. } => write!(f, "encoder dropout"),
        }
    }
}

impl FaultSpec {
    /// The joint the fault acts on.
    pub fn joint(&self) -> (usize, Axis) {
        match *self {
            FaultSpec::Stuck { module, axis, .. }
            | FaultSpec::Unpowered { module, axis }
            | FaultSpec::Weak { module, axis, .. }
            | FaultSpec::EncoderNoise { module, axis, .. }
            | FaultSpec::EncoderDropout { module, axis, .. } => (module, axis),
        }
    }
}

/// Encoder model shared by every joint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSpec {
    /// Angle quantisation, deg (0: none). Default: a 14-bit magnetic encoder.
    pub angle_resolution_deg: f32,
    /// Gaussian noise on every angle, deg.
    pub angle_noise_deg: f32,
    /// Gaussian noise on every speed, deg/s.
    pub speed_noise_deg_s: f32,
    /// Motor torque constant, N m/A: the current the sensor frame reports is torque / this.
    pub torque_constant: f32,
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self {
            angle_resolution_deg: 360.0 / 16384.0,
            angle_noise_deg: 0.0,
            speed_noise_deg_s: 0.0,
            torque_constant: 0.5,
        }
    }
}

/// Everything that defines a simulated robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// Number of modules, at least 4 (the controllability condition of thesis chapter 2).
    pub modules: usize,
    /// Mass of one module with its wheels, kg (table 3.1).
    pub module_mass: f32,
    /// Module diameter, m (table 3.1).
    pub diameter: f32,
    /// Distance between consecutive joints, m. The thesis gives none; 0.19 m makes a module about 1.5
    /// diameters long, as the robots it takes its proportions from.
    pub link_length: f32,
    /// Joint range, ± deg (table 3.1).
    pub joint_range_deg: f32,
    /// Viscous damping of every joint, N m s/rad (table 3.2).
    pub joint_damping: f32,
    /// The motor's rotor inertia reflected through its gearbox onto each joint axis, kg m² (MuJoCo's
    /// `armature`). The thesis gives none; MuJoCo Menagerie's system-identified `dynamixel_2r` (MX-64
    /// and MX-106 servos, the class of the thesis's 6.5 N m joint) has 0.005. Without it a joint is
    /// a torque source on two 0.7 kg links, which full torque takes from rest to twice the speed
    /// limit within one millisecond, an acceleration no geared joint has (docs/sim.md, Armature).
    pub armature: f32,
    /// Largest motor torque, N m (table 3.1).
    pub torque_limit: f32,
    /// Joint speed limit, deg/s (table 3.1); the built-in gait respects it.
    pub speed_limit_deg_s: f32,
    /// Wheel radius, m.
    pub wheel_radius: f32,
    /// Mass of one wheel, kg (part of `module_mass`).
    pub wheel_mass: f32,
    /// Distance between a module's front and rear axles, m.
    pub axle_spacing: f32,
    /// Distance between the left and right wheels of an axle, m.
    pub wheel_track: f32,
    /// Fast model: friction coefficient along the module axis (the wheels' rolling resistance).
    pub rolling_resistance: f32,
    /// Ground contact model.
    pub ground: GroundModel,
    /// Ground surface.
    pub surface: SurfaceChoice,
    /// Physics step, s.
    pub dt: f32,
    /// Seed of every random choice (sensor noise, dropout).
    pub seed: u64,
    /// Encoder model.
    pub sensors: SensorSpec,
    /// Plant faults.
    pub faults: Vec<FaultSpec>,
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self {
            modules: 9,
            module_mass: 0.7,
            diameter: 0.13,
            link_length: 0.19,
            joint_range_deg: THESIS.range_deg,
            joint_damping: 1.1,
            armature: 0.005,
            torque_limit: THESIS.torque,
            speed_limit_deg_s: THESIS.speed_deg_s,
            wheel_radius: 0.025,
            wheel_mass: 0.02,
            axle_spacing: 0.1,
            wheel_track: 0.09,
            rolling_resistance: 0.01,
            ground: GroundModel::Fast,
            surface: SurfaceChoice::Named("training".into()),
            dt: 0.001,
            seed: 0,
            sensors: SensorSpec::default(),
            faults: Vec::new(),
        }
    }
}

/// Why a spec cannot be built.
#[derive(Debug)]
pub enum SpecError {
    /// The file could not be read.
    Io(std::path::PathBuf, std::io::Error),
    /// The TOML does not parse into a spec.
    Parse(toml::de::Error),
    /// Values out of range; the message names each, with its allowed range.
    Invalid(String),
    /// One of the above, in this file.
    File(std::path::PathBuf, Box<SpecError>),
}

impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SpecError::Io(path, e) => write!(f, "cannot read {}: {e}", path.display()),
            SpecError::Parse(e) => write!(f, "bad robot spec: {e}"),
            SpecError::Invalid(why) => write!(f, "invalid robot spec: {why}"),
            SpecError::File(path, e) => write!(f, "{}: {e}", path.display()),
        }
    }
}

impl std::error::Error for SpecError {}

impl RobotSpec {
    /// Reads and validates a spec file.
    pub fn load(path: &std::path::Path) -> Result<Self, SpecError> {
        let text = std::fs::read_to_string(path).map_err(|e| SpecError::Io(path.to_owned(), e))?;
        Self::from_toml(&text).map_err(|e| SpecError::File(path.to_owned(), Box::new(e)))
    }

    /// Parses and validates a spec.
    pub fn from_toml(text: &str) -> Result<Self, SpecError> {
        let spec: RobotSpec = toml::from_str(text).map_err(SpecError::Parse)?;
        spec.validate()?;
        Ok(spec)
    }

    /// The surface this spec names.
    pub fn surface(&self) -> Result<Surface, SpecError> {
        let s = match &self.surface {
            SurfaceChoice::Named(name) => Surface::named(name).ok_or_else(|| {
                let known: Vec<_> = Surface::NAMED.iter().map(|(n, _)| *n).collect();
                SpecError::Invalid(format!("unknown surface {name:?}; known: {}", known.join(", ")))
            })?,
            SurfaceChoice::Custom(s) => *s,
        };
        s.validate().map_err(SpecError::Invalid)?;
        Ok(s)
    }

    /// Joint range, rad.
    pub fn range(&self) -> f32 {
        self.joint_range_deg.to_radians()
    }

    /// Joint speed limit, rad/s.
    pub fn speed_limit(&self) -> f32 {
        self.speed_limit_deg_s.to_radians()
    }

    /// Number of joint pairs (modules 1..N-1 carry one each).
    pub fn joints(&self) -> usize {
        self.modules - 1
    }

    /// Checks every value; the error lists every bad one, each with its field and allowed range.
    pub fn validate(&self) -> Result<(), SpecError> {
        let mut problems = Vec::new();
        let mut bad = |why: String| problems.push(why);
        if !(4..=63).contains(&self.modules) {
            bad(format!("modules = {}: need 4..=63 (fewer than 4 cannot crawl, chapter 2)", self.modules));
        }
        let positive = [
            ("module_mass", self.module_mass),
            ("diameter", self.diameter),
            ("link_length", self.link_length),
            ("joint_range_deg", self.joint_range_deg),
            ("torque_limit", self.torque_limit),
            ("speed_limit_deg_s", self.speed_limit_deg_s),
            ("wheel_radius", self.wheel_radius),
            ("wheel_mass", self.wheel_mass),
            ("axle_spacing", self.axle_spacing),
            ("wheel_track", self.wheel_track),
            ("dt", self.dt),
            ("sensors.torque_constant", self.sensors.torque_constant),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                bad(format!("{name} = {v}: must be a positive number"));
            }
        }
        let non_negative = [
            ("joint_damping", self.joint_damping),
            ("armature", self.armature),
            ("rolling_resistance", self.rolling_resistance),
            ("sensors.angle_resolution_deg", self.sensors.angle_resolution_deg),
            ("sensors.angle_noise_deg", self.sensors.angle_noise_deg),
            ("sensors.speed_noise_deg_s", self.sensors.speed_noise_deg_s),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                bad(format!("{name} = {v}: must be zero or positive"));
            }
        }
        if self.dt > 0.01 {
            bad(format!("dt = {} s: at most 0.01 s", self.dt));
        }
        if 4.0 * self.wheel_mass >= self.module_mass {
            bad(format!(
                "wheel_mass = {}: the four wheels must weigh less than module_mass = {} (below {})",
                self.wheel_mass,
                self.module_mass,
                self.module_mass / 4.0
            ));
        }
        if self.axle_spacing >= self.link_length {
            bad(format!(
                "axle_spacing = {}: the wheels sit under the module, below link_length = {}",
                self.axle_spacing, self.link_length
            ));
        }
        if self.wheel_track >= self.diameter {
            bad(format!(
                "wheel_track = {}: the wheels sit under the module, below diameter = {}",
                self.wheel_track, self.diameter
            ));
        }
        match self.surface() {
            Err(SpecError::Invalid(why)) => bad(format!("surface: {why}")),
            Err(e) => bad(format!("surface: {e}")),
            Ok(_) => {}
        }
        for (i, f) in self.faults.iter().enumerate() {
            let (module, _) = f.joint();
            if !(1..self.modules).contains(&module) {
                bad(format!(
                    "faults[{i}].module = {module}: joints are carried by modules 1..={}",
                    self.joints()
                ));
            }
            match *f {
                FaultSpec::Stuck { angle_deg, tolerance_deg, .. }
                    if !(tolerance_deg > 0.0 && angle_deg.abs() + tolerance_deg <= self.joint_range_deg) =>
                {
                    bad(format!(
                        "faults[{i}]: stuck at {angle_deg} ± {tolerance_deg} deg: need tolerance_deg > 0 and the angle within joint_range_deg = ±{}",
                        self.joint_range_deg
                    ));
                }
                FaultSpec::Weak { scale, .. } if !(0.0..=1.0).contains(&scale) => {
                    bad(format!("faults[{i}].scale = {scale}: need 0..=1"));
                }
                FaultSpec::EncoderNoise { std_deg, .. } if !(std_deg.is_finite() && std_deg >= 0.0) => {
                    bad(format!("faults[{i}].std_deg = {std_deg}: need 0 or more"));
                }
                FaultSpec::EncoderDropout { probability, .. } if !(0.0..=1.0).contains(&probability) => {
                    bad(format!("faults[{i}].probability = {probability}: need 0..=1"));
                }
                _ => {}
            }
        }
        match problems.as_slice() {
            [] => Ok(()),
            [one] => Err(SpecError::Invalid(one.clone())),
            many => Err(SpecError::Invalid(format!("{} problems:\n  - {}", many.len(), many.join("\n  - ")))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_spec_names_every_problem_and_its_file() {
        let text = "modules = 2\nwheel_mass = 0.3\ndt = 0.02\nsurface = \"ice\"\n[[faults]]\nkind = \"unpowered\"\nmodule = 9\naxis = \"yaw\"\n";
        let Err(SpecError::Invalid(why)) = RobotSpec::from_toml(text) else { panic!("accepted") };
        for field in [
            "5 problems",
            "modules = 2: need 4..=63",
            "wheel_mass = 0.3",
            "dt = 0.02 s: at most 0.01",
            "surface: unknown surface \"ice\"",
            "faults[0].module = 9",
        ] {
            assert!(why.contains(field), "{field} not in {why}");
        }
        let path = std::env::temp_dir().join(format!("snake-bad-spec-{}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let e = RobotSpec::load(&path).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(e.starts_with(&format!("{}: invalid robot spec: 5 problems", path.display())), "{e}");
    }

    #[test]
    fn defaults_are_the_thesis_robot() {
        let spec = RobotSpec::from_toml("").unwrap();
        assert_eq!(spec, RobotSpec::default());
        assert_eq!(spec.surface().unwrap(), Surface::TRAINING);
    }

    #[test]
    fn the_defective_robot_parses() {
        let spec = RobotSpec::from_toml(
            r#"
            modules = 11
            surface = "unseen-2"
            [[faults]]
            kind = "stuck"
            module = 3
            axis = "yaw"
            angle_deg = 0.0
            tolerance_deg = 0.05
            [[faults]]
            kind = "unpowered"
            module = 5
            axis = "yaw"
            "#,
        )
        .unwrap();
        assert_eq!(spec.faults.len(), 2);
        assert_eq!(spec.surface().unwrap(), Surface::UNSEEN_2);
    }

    #[test]
    fn bad_specs_say_why() {
        for (toml, needle) in [
            ("modules = 3", "modules = 3"),
            ("dt = -1.0", "dt = -1"),
            ("surface = \"ice\"", "unknown surface"),
            ("[[faults]]\nkind = \"unpowered\"\nmodule = 9\naxis = \"yaw\"", "faults[0].module = 9"),
            ("colour = 1", "unknown field"),
            ("surface = { stiffness = 1.0, damping = 1.0, mu_static = 0.5, mu_dynamic = 0.9 }", "mu_static"),
        ] {
            let err = RobotSpec::from_toml(toml).unwrap_err().to_string();
            assert!(err.contains(needle), "{toml:?} gave {err:?}");
        }
    }
}
