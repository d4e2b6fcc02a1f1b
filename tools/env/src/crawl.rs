//! The crawling task: the robot in the simulator, driven by N-1 yaw torques at the control rate,
//! observed and rewarded as thesis sections 4.5-4.7 say.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::math::Vector;
use serde::{Deserialize, Serialize};
use snake_brain::{Steerer, Steering};
use snake_joint::{JointConfig, Limits};
use snake_policy::modular::{CLOCK_TICKS, Context, Flagged};
use snake_policy::residual::Base;
use snake_policy::{Layout, Signal};

use snake_sim::gait::Pd;
use snake_sim::{FaultSpec, RobotSpec, Sim, Surface, SurfaceChoice};

use crate::course::Course;
use crate::faults::RandomFaults;
use crate::reward::{CrossingCounter, StepInputs, Terms, Weights};
use crate::surfaces::RandomSurface;

/// How an episode is set up and when it ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// The robot: modules, surface, faults, physics step.
    pub robot: RobotSpec,
    /// Yaw-joint faults drawn anew for each episode, besides the robot's own.
    pub random_faults: Option<RandomFaults>,
    /// A surface drawn anew for each episode, in place of the robot's own.
    pub random_surface: Option<RandomSurface>,
    /// Policy rate, Hz: one action per period. The thesis gives no sample time; 50 Hz is DESIGN
    /// section 3's choice for the policy and the robot-bus state.
    pub control_hz: f32,
    /// Step limit as simulated time, s (`T_f`); reaching it truncates the episode.
    pub max_seconds: f32,
    /// Probability of a randomised initial state (thesis 5.1: 0.5).
    pub randomise: f32,
    /// Randomised yaw angles are uniform in ± this, deg.
    pub random_angle_deg: f32,
    /// Randomised yaw speeds are uniform in ± this, deg/s.
    pub random_speed_deg_s: f32,
    /// The commanded path.
    pub course: Course,
    /// Reward weights (table 4.4).
    pub weights: Weights,
    /// The joint firmware's torque limiter in Torque mode (`JointConfig::robot()`'s): the policy
    /// trains against the clamp, speed governor and soft range limit it will run behind.
    #[serde(skip, default = "robot_limits")]
    pub limits: Limits,
    /// The pitch joints hold 0 with this PD (N m/rad, N m s/rad), as the planner's Position mode would.
    pub pitch_hold: Pd,
    /// A residual actor's base: the action's torques are added to this serpenoid's, steered onto
    /// the line as the brain steers it (`snake_policy::residual`).
    pub residual: Option<Base>,
    /// Termination: the central module this far off the line, m (section 4.7).
    pub max_lateral_m: f32,
    /// Termination: fewer than this fraction of the modules touching the ground.
    pub min_contact_fraction: f32,
    /// Termination: the central module slower than this along the line ...
    pub min_speed_m_s: f32,
    /// ... for this long, s.
    pub slow_seconds: f32,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            robot: RobotSpec::default(),
            random_faults: None,
            random_surface: None,
            control_hz: snake_policy::CONTROL_HZ as f32,
            max_seconds: 20.0,
            randomise: 0.5,
            random_angle_deg: 15.0,
            random_speed_deg_s: 60.0,
            course: Course::default(),
            weights: Weights::default(),
            limits: robot_limits(),
            pitch_hold: Pd::GAIT,
            residual: None,
            max_lateral_m: 1.5,
            min_contact_fraction: 4.0 / 9.0,
            min_speed_m_s: 0.15,
            slow_seconds: 2.5,
        }
    }
}

fn robot_limits() -> Limits {
    JointConfig::robot().limits()
}

/// Why an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum End {
    /// The central module strayed too far from the line.
    Lateral,
    /// Too few modules touch the ground.
    LostContact,
    /// The central module was too slow for too long.
    TooSlow,
    /// The physics produced a non-finite state (never expected; ends the episode safely).
    NonFinite,
    /// The step limit (a truncation, not a failure).
    TimeLimit,
}

impl End {
    /// Whether the episode failed (every end but the time limit).
    pub fn is_failure(self) -> bool {
        self != End::TimeLimit
    }
}

/// One step's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvStep {
    /// The next observation, normalised (6N-3 values in [-1, 1]).
    pub observation: Vec<f32>,
    /// The reward, eq. 4.24.
    pub reward: f32,
    /// Its terms.
    pub terms: Terms,
    /// Why the episode ended, if it did.
    pub end: Option<End>,
}

/// An episode's summary.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Control steps taken.
    pub steps: u32,
    /// Simulated time, s.
    pub seconds: f64,
    /// Sum of rewards.
    pub reward: f64,
    /// Each term summed.
    pub terms: Terms,
    /// Distance along the commanded path (the mean module speed along it, integrated), m.
    pub distance: f64,
    /// `distance / seconds`, m/s.
    pub forward_speed: f64,
    /// RMS distance of the central module from the line, m.
    pub lateral_rms: f64,
    /// Motor energy `∫ Σ |τ ω| dt`, J.
    pub energy: f64,
    /// Energy over weight times distance; `None` without forward progress.
    pub cost_of_transport: Option<f64>,
    /// Whether the initial state was randomised.
    pub randomised: bool,
    /// The faults drawn for this episode (`EnvConfig::random_faults`), besides the robot's own.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultSpec>,
    /// The surface drawn for this episode (`EnvConfig::random_surface`), if one was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface: Option<Surface>,
    /// Why it ended.
    pub end: Option<End>,
}

/// Why an environment cannot be built.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvError(pub String);

impl std::fmt::Display for EnvError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "environment: {}", self.0)
    }
}

impl std::error::Error for EnvError {}

/// For callers whose errors are messages (the CLI's).
impl From<EnvError> for String {
    fn from(e: EnvError) -> Self {
        e.0
    }
}

/// The crawling environment.
#[derive(Debug)]
pub struct SnakeEnv {
    config: EnvConfig,
    layout: Layout,
    sim: Sim,
    start: Vector,
    substeps: u32,
    /// Observed yaw angle and speed per joint (held through an encoder dropout).
    sensed: Vec<(f32, f32)>,
    /// Per joint: a lost node's (`faults::lost_node`), observed as 0.
    lost: Vec<bool>,
    /// The yaw joints stuck or unpowered this episode: those the brain stops driving.
    flagged: Flagged,
    /// The clock's tick at the episode's start (from its seed: the brain's clock starts anywhere).
    clock_start: u32,
    /// True yaw angles at the previous step and the mean yaw speeds over it, for A_p.
    angles: Vec<f32>,
    speeds: Vec<f32>,
    torques: Vec<f32>,
    /// The residual base's steering.
    steerer: Steerer,
    crossings: CrossingCounter,
    slow_for: f32,
    lateral2: f64,
    episode: Episode,
}

impl SnakeEnv {
    /// An environment for `config`, reset with seed 0.
    pub fn new(config: EnvConfig) -> Result<Self, EnvError> {
        let layout =
            u8::try_from(config.robot.modules).ok().and_then(|n| Layout::new(n).ok()).ok_or_else(|| {
                EnvError(format!("{} modules: the policy layout takes 2..=16", config.robot.modules))
            })?;
        config.course.validate().map_err(EnvError)?;
        let period = 1.0 / config.control_hz;
        let substeps = (period / config.robot.dt).round();
        if !(config.control_hz > 0.0 && substeps >= 1.0 && (substeps * config.robot.dt - period).abs() < 1e-6)
        {
            return Err(EnvError(format!(
                "the control period 1/{} s must be a whole number of physics steps of {} s",
                config.control_hz, config.robot.dt
            )));
        }
        if !(config.max_seconds > 0.0 && (0.0..=1.0).contains(&config.randomise)) {
            return Err(EnvError("max_seconds must be positive and randomise a probability".into()));
        }
        if let Some(faults) = &config.random_faults {
            faults.validate().map_err(EnvError)?;
        }
        if let Some(surface) = &config.random_surface {
            surface.validate().map_err(EnvError)?;
        }
        let sim = Sim::new(config.robot.clone()).map_err(|e| EnvError(e.to_string()))?;
        let joints = layout.action_len();
        let mut env = Self {
            layout,
            start: sim.commanded_frame().origin,
            sim,
            substeps: substeps as u32,
            sensed: vec![(0.0, 0.0); joints],
            lost: vec![false; joints],
            flagged: Flagged::NONE,
            clock_start: 0,
            angles: vec![0.0; joints],
            speeds: vec![0.0; joints],
            torques: vec![0.0; joints],
            steerer: Steerer::default(),
            crossings: CrossingCounter::default(),
            slow_for: 0.0,
            lateral2: 0.0,
            episode: Episode::default(),
            config,
        };
        env.reset(0).map_err(|e| EnvError(e.to_string()))?;
        Ok(env)
    }

    /// The observation layout.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// What a modular observation reads besides this one's: the yaw joints the brain would no
    /// longer drive this episode (each stuck or unpowered one, flagged from the start; the firmware
    /// flags it within 300 ms, docs/faults.md) and the clock's tick, one per control period from a
    /// start the episode's seed draws.
    pub fn context(&self) -> Context {
        Context { flagged: self.flagged, tick: self.clock_start.wrapping_add(self.episode.steps) }
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The simulator, for plots and checks.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The control period `T_s`, s.
    pub fn period(&self) -> f32 {
        self.substeps as f32 * self.config.robot.dt
    }

    /// The summary of the episode so far.
    pub fn episode(&self) -> &Episode {
        &self.episode
    }

    /// Starts an episode: its random faults and surface drawn, if the configuration has them; then with
    /// probability `randomise` the yaw joints start at random angles and speeds (a stuck joint stays
    /// at its stuck angle; an unpowered one is randomised too).
    pub fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let joints = self.layout.action_len();
        let mut spec = self.config.robot.clone();
        // Drawn first, and only when asked for: a robot without them keeps its episodes.
        let drawn = self.config.random_faults.map(|f| f.draw(&mut rng, joints)).unwrap_or_default();
        spec.faults.extend(drawn.iter().cloned());
        let surface = self.config.random_surface.map(|s| s.draw(&mut rng));
        if let Some(surface) = surface {
            spec.surface = SurfaceChoice::Custom(surface);
        }
        let randomised = rng.random::<f32>() < self.config.randomise;
        let stuck: Vec<bool> = (1..=joints)
            .map(|m| spec.faults.iter().any(|f| matches!(f, FaultSpec::Stuck { module, axis, .. } if *module == m && axis.index() == 0)))
            .collect();
        self.lost = (1..=joints).map(|m| crate::faults::is_lost(&spec.faults, m)).collect();
        self.flagged = crate::faults::flagged(&spec.faults, joints);
        // From the seed, not the generator, so that every other draw stays as it was.
        self.clock_start = (seed % u64::from(CLOCK_TICKS)) as u32;
        let mut angles = vec![[0.0f32; 2]; joints];
        let mut speeds = vec![0.0f32; joints];
        if randomised {
            let (a, s) =
                (self.config.random_angle_deg.to_radians(), self.config.random_speed_deg_s.to_radians());
            for ((angle, speed), stuck) in angles.iter_mut().zip(&mut speeds).zip(&stuck) {
                let (da, ds) = (rng.random_range(-1.0..=1.0f32) * a, rng.random_range(-1.0..=1.0f32) * s);
                if !stuck {
                    angle[0] = da;
                    *speed = ds;
                }
            }
        }
        spec.seed = rng.random();
        self.sim = Sim::with_joint_angles(spec, &angles).map_err(|e| EnvError(e.to_string()))?;
        self.sim.set_yaw_speeds(&speeds);
        self.start = self.sim.commanded_frame().origin;
        self.update_frame();
        self.sensed = (0..joints).map(|j| (angles[j][0], speeds[j])).collect();
        self.angles = angles.iter().map(|a| a[0]).collect();
        self.speeds = speeds;
        self.torques = vec![0.0; joints];
        self.steerer = Steerer::default();
        let lateral: Vec<f32> = self.sim.modules().iter().map(|m| m.position.y).collect();
        self.crossings = CrossingCounter::default();
        self.crossings.update(lateral.into_iter());
        self.slow_for = 0.0;
        self.lateral2 = 0.0;
        self.episode = Episode { randomised, faults: drawn, surface, ..Episode::default() };
        Ok(self.observe())
    }

    /// Applies `action` (N-1 values in [-1, 1], scaled to the torque limit) for one control period.
    /// A non-finite action counts as 0; the length is the caller's contract (extra values are
    /// ignored, missing ones are 0).
    /// With a residual base, the action's torques are added to the base's.
    pub fn step(&mut self, action: &[f32]) -> EnvStep {
        let base = self.base_torques();
        let yaw: Vec<f32> = (0..self.layout.action_len())
            .map(|j| {
                let u = action
                    .get(j)
                    .copied()
                    .filter(|a| a.is_finite())
                    .map_or(0.0, snake_policy::action::torque_si);
                u + base.get(j).copied().unwrap_or(0.0)
            })
            .collect();
        self.step_with(|j, _, _, _| yaw.get(j).copied().unwrap_or(0.0))
    }

    /// One control period with the yaw torques (N m) that `yaw(joint, angle, speed, t)` commands
    /// at every physics step, behind the same limiter as the policy's: for controllers faster than
    /// the policy, such as a serpenoid gait tracked by a 1 kHz PD.
    pub fn step_with(&mut self, mut yaw: impl FnMut(usize, f32, f32, f64) -> f32) -> EnvStep {
        let joints = self.layout.action_len();
        let hold = self.config.pitch_hold;
        let energy0 = self.sim.energy();
        let t0 = self.episode.seconds;
        // A module touches the ground in a period if it does in any of its physics steps: on a stiff
        // ground a wheel skips for a millisecond or two as the body swings, which is not the loss of
        // contact (a body lifted, or rolled over) that ends an episode.
        let mut touched = vec![false; self.sim.contacts().len()];
        for k in 0..self.substeps {
            let t = t0 + f64::from(k) * f64::from(self.config.robot.dt);
            let torques: Vec<[f32; 2]> = (0..joints)
                .map(|j| {
                    let (angle, speed) = self.sim.joint_state(j);
                    let u = yaw(j, angle[0], speed[0], t);
                    if let Some(last) = self.torques.get_mut(j) {
                        *last = u;
                    }
                    let u = self.config.limits.apply(u, angle[0], speed[0]).torque;
                    [u, hold.torque(0.0, 0.0, angle[1], speed[1])]
                })
                .collect();
            self.sim.step(&torques);
            touched.iter_mut().zip(self.sim.contacts()).for_each(|(t, c)| *t |= c);
        }
        self.update_frame();
        let ts = self.period();
        let modules = self.sim.modules();
        let n = modules.len();
        let positions: Vec<(f32, f32)> = modules.iter().map(|m| (m.position.x, m.position.y)).collect();
        let vx: Vec<f32> = modules.iter().map(|m| m.velocity.x).collect();
        // The joint speed as an encoder sampled at T_s sees it: the mean over the period. The
        // instantaneous speed of the physics carries the stick-slip of the wheels, a jitter of
        // several rad/s from one millisecond to the next that would swamp A_p.
        let angles: Vec<f32> = (0..joints).map(|j| self.sim.joint_state(j).0[0]).collect();
        let speeds: Vec<f32> = angles.iter().zip(&self.angles).map(|(a, a0)| (a - a0) / ts).collect();
        self.angles = angles;
        let accelerations: Vec<f32> = speeds.iter().zip(&self.speeds).map(|(v, v0)| (v - v0) / ts).collect();
        self.speeds = speeds;
        let crossings = self.crossings.update(positions.iter().map(|p| p.1));
        let terms = self.config.weights.terms(&StepInputs {
            positions: &positions,
            vx: &vx,
            torques: &self.torques,
            accelerations: &accelerations,
            crossings,
            diameter: self.config.robot.diameter,
            duration_fraction: ts / self.config.max_seconds,
        });
        let centre = modules.get(n / 2).copied();
        let (centre_y, centre_vx) = centre.map_or((0.0, 0.0), |m| (m.position.y, m.velocity.x));
        self.slow_for = if centre_vx.abs() < self.config.min_speed_m_s { self.slow_for + ts } else { 0.0 };
        let touching = touched.iter().filter(|t| **t).count();
        let e = &mut self.episode;
        e.steps += 1;
        e.seconds = f64::from(e.steps) * f64::from(ts);
        e.reward += terms.total();
        e.terms.add(&terms);
        e.distance += vx.iter().map(|v| f64::from(*v)).sum::<f64>() / n.max(1) as f64 * f64::from(ts);
        e.energy += self.sim.energy() - energy0;
        self.lateral2 += f64::from(centre_y * centre_y);
        let end = if !self.sim.is_finite() {
            Some(End::NonFinite)
        } else if centre_y.abs() > self.config.max_lateral_m {
            Some(End::Lateral)
        } else if (touching as f32) < self.config.min_contact_fraction * n as f32 {
            Some(End::LostContact)
        } else if self.slow_for >= self.config.slow_seconds - 0.5 * ts {
            Some(End::TooSlow)
        } else if e.seconds >= f64::from(self.config.max_seconds) - 0.5 * f64::from(ts) {
            Some(End::TimeLimit)
        } else {
            None
        };
        self.summarise(end);
        let observation = if end == Some(End::NonFinite) {
            vec![0.0; self.layout.observation_len()]
        } else {
            self.observe()
        };
        EnvStep { observation, reward: terms.total() as f32, terms, end }
    }

    /// The residual base's torques for this period, from what the brain would read: the joints'
    /// last readings and the modules' mean lateral position and velocity (the body states the
    /// brain's steerer takes). None without a base.
    fn base_torques(&mut self) -> Vec<f32> {
        let Some(base) = self.config.residual else { return Vec::new() };
        let modules = self.sim.modules();
        let n = modules.len().max(1) as f32;
        let mean = |f: fn(&snake_sim::ModuleState) -> f32| modules.iter().map(f).sum::<f32>() / n;
        let (lateral, velocity) = (mean(|m| m.position.y), [mean(|m| m.velocity.x), mean(|m| m.velocity.y)]);
        let t = self.episode.seconds as f32;
        let offset = self.steerer.update(&Steering::default(), t, lateral, velocity);
        let context = self.context();
        self.sensed
            .iter()
            .enumerate()
            .map(|(j, &(angle, speed))| base.torque(j, context, offset, angle, speed))
            .collect()
    }

    fn summarise(&mut self, end: Option<End>) {
        let weight = f64::from(self.config.robot.module_mass) * self.config.robot.modules as f64 * 9.81;
        let e = &mut self.episode;
        e.forward_speed = if e.seconds > 0.0 { e.distance / e.seconds } else { 0.0 };
        e.lateral_rms = (self.lateral2 / f64::from(e.steps.max(1))).sqrt();
        e.cost_of_transport = (e.distance > 0.0).then(|| e.energy / (weight * e.distance));
        e.end = end;
    }

    fn update_frame(&mut self) {
        let modules = self.sim.modules();
        let frame = self.sim.commanded_frame();
        let Some(centre) = modules.get(modules.len() / 2) else { return };
        // Back to world coordinates: the module states are in the current commanded frame.
        let world = frame.origin + rapier3d::math::Rotation::from_rotation_z(frame.heading) * centre.position;
        self.sim.set_commanded_frame(self.config.course.frame(self.start, world));
    }

    fn observe(&mut self) -> Vec<f32> {
        let joints = self.layout.action_len();
        for j in 0..joints {
            if let (Some(Some(r)), Some(s)) = (self.sim.read_joint(j).first(), self.sensed.get_mut(j)) {
                *s = (r.angle, r.speed);
            }
        }
        let modules = self.sim.modules();
        let m = |i: usize| modules.get(i).copied();
        self.layout
            .observe_si(|signal, i| match signal {
                // What the brain feeds the policy for a passive link (docs/reconfiguration.md).
                Signal::JointAngle | Signal::JointSpeed | Signal::PreviousTorque
                    if self.lost.get(i) == Some(&true) =>
                {
                    0.0
                }
                Signal::VelocityX => m(i).map_or(0.0, |m| m.velocity.x),
                Signal::VelocityY => m(i).map_or(0.0, |m| m.velocity.y),
                Signal::LateralPosition => m(i).map_or(0.0, |m| m.position.y),
                Signal::JointAngle => self.sensed.get(i).map_or(0.0, |s| s.0),
                Signal::JointSpeed => self.sensed.get(i).map_or(0.0, |s| s.1),
                Signal::PreviousTorque => self.torques.get(i).copied().unwrap_or(0.0),
            })
            .into_iter()
            .collect()
    }
}
