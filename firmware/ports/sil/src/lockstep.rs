//! Lockstep on the in-process buses: host-sim owns time. Each physics step it sends every joint
//! node its sensor frame with the step's sequence number; a node runs one control tick per sensor
//! frame and answers with its actuator frame; the simulator steps once every node has answered or
//! the deadline passed, applying zero torque for a node that did not (and counting it).

use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

use snake_brain::{BodyGeometry, Brain, BrainConfig, Steering};
use snake_joint::{JointConfig, Node, NodeConfig};
use snake_policy::{BlobError, PolicyKey};
use snake_protocol::auth::RobotSecret;
use snake_protocol::plant::{JointSensor, PlantMessage, SensorFrame};
use snake_protocol::units::{Fixed16, Fixed32, Roll};
use snake_protocol::{BodyState, Function, ID_MAX, Message, ModuleId, NODE_MAX};
use snake_sim::gait::Serpenoid;
use snake_sim::run::{Sample, Summary, sample, summarise};
use snake_sim::{GroundModel, JointReading, RobotSpec, Sim, SpecError};

use crate::bus::{BusError, CanBus};
use crate::frame::BusFrame;
use crate::hub::{Clock, Hub, HubPort, HubStats, LinkFaults};
use crate::runner::{BrainRunner, JointRunner};

/// A node that floods the robot bus with a high-priority identifier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Babbler {
    /// The identifier it sends.
    pub id: u16,
    /// From when, s.
    pub from_s: f64,
    /// Until when, s.
    pub until_s: f64,
}

/// A joint node that stops, and maybe comes back as a fresh boot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crash {
    /// The module.
    pub module: u8,
    /// When it stops, s.
    pub at_s: f64,
    /// When it boots again, s.
    pub restart_s: Option<f64>,
}

/// A push that knocks the robot over (`Sim::roll_over`): the disturbance the brain's axis-role
/// swap answers. Only the wheeled ground model has shells to lie on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnockOver {
    /// When, s.
    pub at_s: f64,
    /// By how much it rolls, deg (+90: onto its right side).
    pub roll_deg: f32,
}

/// Everything a software-in-the-loop run needs.
#[derive(Clone, Debug, PartialEq)]
pub struct SilConfig {
    /// The simulated robot.
    pub spec: RobotSpec,
    /// The brain's gait.
    pub gait: Serpenoid,
    /// Brain and robot-bus state rate, Hz.
    pub control_hz: u32,
    /// Robot-bus bit rate, bit/s.
    pub robot_bitrate: u32,
    /// Plant-link bit rate, bit/s.
    pub plant_bitrate: u32,
    /// Faults of the robot bus.
    pub robot_faults: LinkFaults,
    /// A babbling node, if any.
    pub babbler: Option<Babbler>,
    /// Nodes that crash.
    pub crashes: Vec<Crash>,
    /// A push that knocks the robot over, if any.
    pub knock_over: Option<KnockOver>,
    /// The joints' firmware parameters.
    pub joint: JointConfig,
    /// Keep every robot-bus frame for logs.
    pub record: bool,
    /// Keep every plant-link frame for logs.
    pub record_plant: bool,
    /// A policy blob the brain runs instead of the serpenoid (`None`: the serpenoid), signed by
    /// `policy_key`.
    pub policy: Option<Vec<u8>>,
    /// The key the brain trusts to sign policies (the development key by default).
    pub policy_key: PolicyKey,
    /// The robot's configuration secret: the brain holds it, each node its module's share
    /// (`snake_protocol::auth`; the development secret by default).
    pub robot_secret: RobotSecret,
    /// How the brain steers the serpenoid onto the line (`None`: it does not).
    pub steering: Option<Steering>,
    /// The brain finds its chain on the bus at boot (`snake_brain::BrainConfig::discover`) instead
    /// of taking the spec's module count.
    pub discover: bool,
}

impl SilConfig {
    /// The thesis robot with `modules` modules, the serpenoid gait at 0.25 Hz (peak joint speed
    /// 47 deg/s, below the 65 deg/s limit with room for the loops), on clean 1 Mbit/s buses.
    pub fn new(modules: usize) -> Self {
        Self {
            spec: RobotSpec { modules, ..RobotSpec::default() },
            gait: Serpenoid { frequency_hz: 0.25, ..Serpenoid::default() },
            control_hz: 100,
            robot_bitrate: 1_000_000,
            plant_bitrate: 8_000_000,
            robot_faults: LinkFaults::default(),
            babbler: None,
            crashes: Vec::new(),
            knock_over: None,
            joint: JointConfig::robot(),
            record: false,
            record_plant: false,
            policy: None,
            policy_key: PolicyKey::DEVELOPMENT,
            robot_secret: RobotSecret::DEVELOPMENT,
            steering: Some(Steering::default()),
            discover: false,
        }
    }

    /// The same robot with the brain running `blob` at the RL environment's 50 Hz control rate
    /// (the rate the policy was trained at), the joints' watchdog at three of those periods.
    pub fn with_policy(modules: usize, blob: Vec<u8>) -> Self {
        let mut cfg = Self::new(modules);
        cfg.control_hz = snake_policy::CONTROL_HZ;
        cfg.joint.watchdog_s = 3.0 / cfg.control_hz as f32;
        cfg.policy = Some(blob);
        cfg
    }
}

/// What a run measured beyond the simulator's summary.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SilStats {
    /// Node-steps in which a live node's actuator frame missed the deadline.
    pub late: u64,
    /// Node-steps of a crashed node, zero torque applied (on SocketCAN: of a node taken for gone,
    /// until it is heard again).
    pub dead: u64,
    /// Control periods the brain did not answer before the deadline (SocketCAN runs: the
    /// simulator waits for each period's Sync; in process the brain is called).
    pub brain_late: u64,
    /// Largest joint angle reached, rad.
    pub max_angle: f32,
    /// Largest joint speed reached, rad/s.
    pub max_speed: f32,
    /// Largest torque applied, N m.
    pub max_torque: f32,
}

impl SilStats {
    /// Takes the joints' state in `sim` and the `torques` about to be applied into the maxima.
    pub(crate) fn observe(&mut self, sim: &Sim, torques: &[[f32; 2]]) {
        for (j, t) in torques.iter().enumerate() {
            let (angles, speeds) = sim.joint_state(j);
            self.max_angle = self.max_angle.max(angles[0].abs()).max(angles[1].abs());
            self.max_speed = self.max_speed.max(speeds[0].abs()).max(speeds[1].abs());
            self.max_torque = self.max_torque.max(t[0].abs()).max(t[1].abs());
        }
    }
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct SilReport {
    /// The simulator's summary.
    pub summary: Summary,
    /// Lockstep and safety figures.
    pub stats: SilStats,
    /// The robot bus.
    pub robot: HubStats,
    /// Robot-bus load, 0 to 1.
    pub robot_load: f64,
    /// The plant link.
    pub plant: HubStats,
    /// Samples every 20 ms for plots.
    pub samples: Vec<Sample>,
}

struct Slot {
    runner: JointRunner<HubPort, HubPort>,
    alive: bool,
}

/// A run in progress.
pub struct Sil {
    cfg: SilConfig,
    sim: Sim,
    clock: Clock,
    robot: Rc<RefCell<Hub>>,
    plant: Rc<RefCell<Hub>>,
    joints: Vec<Slot>,
    brain: BrainRunner<HubPort>,
    estimator: HubPort,
    sim_plant: HubPort,
    babbler: HubPort,
    stats: SilStats,
    start: rapier3d::math::Vector,
}

impl std::fmt::Debug for Sil {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sil").field("modules", &self.cfg.spec.modules).finish_non_exhaustive()
    }
}

/// Why a run could not be set up or continue.
#[derive(Debug)]
pub enum SilError {
    /// The robot spec or gait is invalid.
    Spec(SpecError),
    /// A bus failed.
    Bus(BusError),
    /// The brain refused the policy blob.
    Policy(BlobError),
    /// A posture could not be run.
    Posture(crate::posture::PostureFileError),
}

impl std::fmt::Display for SilError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SilError::Spec(e) => e.fmt(f),
            SilError::Bus(e) => e.fmt(f),
            SilError::Policy(e @ (BlobError::Unsigned | BlobError::WrongKey | BlobError::BadSignature)) => {
                write!(
                    f,
                    "the brain refused the policy blob: {e:?} (it runs blobs signed with the key it trusts: \
                 `snake sign`, docs/security.md)"
                )
            }
            SilError::Policy(e) => write!(f, "the brain refused the policy blob: {e:?}"),
            SilError::Posture(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for SilError {}

impl From<BusError> for SilError {
    fn from(e: BusError) -> Self {
        SilError::Bus(e)
    }
}

/// Module `module`'s node, booted for the `boot`th time in the run (its session challenges are
/// then unlike any earlier boot's).
fn node(module: u8, cfg: &SilConfig, boot: u64) -> Option<Node> {
    let id = ModuleId::new(module)?;
    let secret = cfg.robot_secret.module(id);
    let boot_salt = cfg.spec.seed ^ u64::from(module) << 48 ^ boot;
    Some(Node::new(NodeConfig { id, dt: cfg.spec.dt, heartbeat_s: 0.1, secret, boot_salt }, cfg.joint))
}

impl Sil {
    /// Builds the robot, the buses, the nodes and the brain.
    pub fn new(cfg: SilConfig) -> Result<Self, SilError> {
        cfg.gait
            .validate(cfg.spec.joint_range_deg, cfg.spec.speed_limit_deg_s)
            .map_err(|e| SilError::Spec(SpecError::Invalid(e.to_string())))?;
        if cfg.knock_over.is_some() && cfg.spec.ground != GroundModel::Wheels {
            let why = "knocking the robot over needs the wheeled ground model (its modules' shells)";
            return Err(SilError::Spec(SpecError::Invalid(why.into())));
        }
        let sim = Sim::new(cfg.spec.clone()).map_err(SilError::Spec)?;
        let clock = Clock::default();
        let robot =
            Rc::new(RefCell::new(Hub::new("vcan0", cfg.robot_bitrate, cfg.robot_faults, cfg.spec.seed)));
        let plant = Rc::new(RefCell::new(Hub::new("vcan1", cfg.plant_bitrate, LinkFaults::default(), 0)));
        if cfg.record {
            robot.borrow_mut().record();
        }
        if cfg.record_plant {
            plant.borrow_mut().record();
        }
        // The plant link is wiring inside each module: a node's controller accepts only its own
        // sensor frames, the simulator only actuator frames.
        let plant_port = |id: u16, mask: u16| {
            let mut port = HubPort::attach(&plant, &clock);
            port.set_filter(id, mask);
            port
        };
        let sensor = (Function::PlantSensor as u16) << 6;
        let joints = (1..cfg.spec.modules as u8)
            .filter_map(|m| {
                let plant = plant_port(sensor | u16::from(m), ID_MAX);
                let runner = JointRunner::new(node(m, &cfg, 0)?, HubPort::attach(&robot, &clock), plant);
                Some(Slot { runner, alive: true })
            })
            .collect();
        let brain = Brain::new(BrainConfig {
            modules: cfg.spec.modules as u8,
            discover: cfg.discover,
            gait: cfg.gait,
            lost_after: 5,
            steering: cfg.steering,
            policy_key: cfg.policy_key,
            robot_secret: cfg.robot_secret,
            body: body_geometry(&cfg.spec),
        });
        let mut brain = BrainRunner::new(brain, HubPort::attach(&robot, &clock));
        if let Some(blob) = &cfg.policy {
            brain.load_policy(blob).map_err(SilError::Policy)?;
        }
        let estimator = HubPort::attach(&robot, &clock);
        let babbler = HubPort::attach(&robot, &clock);
        let sim_plant = plant_port((Function::PlantActuator as u16) << 6, ID_MAX & !u16::from(NODE_MAX));
        let start = sim.centre_of_mass();
        Ok(Self {
            cfg,
            sim,
            clock,
            robot,
            plant,
            joints,
            brain,
            estimator,
            sim_plant,
            babbler,
            stats: SilStats::default(),
            start,
        })
    }

    /// The simulator.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulator, to act on the robot from outside (knock it over, say).
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The joint nodes, module 1 first.
    pub fn nodes(&self) -> impl Iterator<Item = &Node> {
        self.joints.iter().map(|s| &s.runner.node)
    }

    /// The configuration it runs.
    pub fn config(&self) -> &SilConfig {
        &self.cfg
    }

    /// Whether the brain runs a policy.
    pub fn has_policy(&self) -> bool {
        self.brain.has_policy()
    }

    /// The brain.
    pub fn brain(&self) -> &Brain {
        &self.brain.brain
    }

    /// The brain, to start a posture on it.
    pub fn brain_mut(&mut self) -> &mut Brain {
        &mut self.brain.brain
    }

    /// The robot bus.
    pub fn robot_bus(&self) -> std::cell::Ref<'_, Hub> {
        self.robot.borrow()
    }

    /// The plant link.
    pub fn plant_link(&self) -> std::cell::Ref<'_, Hub> {
        self.plant.borrow()
    }

    /// Lockstep and safety figures so far.
    pub fn stats(&self) -> SilStats {
        self.stats
    }

    fn steps_per_period(&self) -> u64 {
        ((1.0 / (f64::from(self.cfg.control_hz.max(1)) * f64::from(self.sim.dt()))).round() as u64).max(1)
    }

    /// One physics step in lockstep.
    pub fn step(&mut self) -> Result<(), SilError> {
        let k = self.sim.steps();
        let dt = f64::from(self.sim.dt());
        let t = self.sim.time();
        let window = Duration::from_secs_f64(0.9 * dt);
        self.clock.set(t, t + window.as_secs_f64());
        self.crashes(t);
        if let Some(push) = self.cfg.knock_over.filter(|p| t <= p.at_s && p.at_s < t + dt) {
            self.sim.roll_over(push.roll_deg.to_radians()).map_err(SilError::Spec)?;
        }
        if k.is_multiple_of(self.steps_per_period()) {
            self.publish_body_states()?;
            self.brain.period(t as f32)?;
        }
        self.babble(t, dt)?;
        self.send_sensors(k)?;
        // Nodes answer within the step; what is still in flight at the deadline arrives later.
        loop {
            let mut handled = 0;
            for slot in self.joints.iter_mut().filter(|s| s.alive) {
                handled += slot.runner.pump(window)?;
            }
            handled += self.brain.pump(window)?;
            if handled == 0 {
                break;
            }
        }
        let torques = self.collect_actuators(k, window)?;
        self.stats.observe(&self.sim, &torques);
        self.sim.step(&torques);
        Ok(())
    }

    fn crashes(&mut self, t: f64) {
        let dt = f64::from(self.sim.dt());
        for c in &self.cfg.crashes {
            let Some(slot) = self.joints.get_mut(usize::from(c.module).saturating_sub(1)) else { continue };
            if slot.alive && (t - c.at_s).abs() < dt / 2.0 {
                slot.alive = false;
            }
            if let Some(r) = c.restart_s
                && !slot.alive
                && (t - r).abs() < dt / 2.0
                && let Some(fresh) = node(c.module, &self.cfg, (r * 1e6) as u64)
            {
                let (robot, plant) = slot.runner.ports_mut();
                robot.flush();
                plant.flush();
                slot.runner.node = fresh;
                slot.alive = true;
            }
        }
    }

    /// Puts `frame` on the robot bus now, as another device on it would (a laptop, an attacker):
    /// the nodes and the brain receive it in the next steps.
    pub fn inject(&mut self, frame: &snake_protocol::ClassicFrame) -> Result<(), SilError> {
        self.babbler.send(&BusFrame::Classic(*frame))?;
        // The injecting device reads nothing.
        self.babbler.flush_inbox();
        Ok(())
    }

    fn publish_body_states(&mut self) -> Result<(), SilError> {
        Ok(publish_body_states(&self.sim, &mut self.estimator)?)
    }

    fn babble(&mut self, t: f64, dt: f64) -> Result<(), SilError> {
        let Some(b) = self.cfg.babbler else { return Ok(()) };
        if t < b.from_s {
            return Ok(());
        }
        if t >= b.until_s {
            // It stopped: what it had queued goes with it.
            self.babbler.flush();
            return Ok(());
        }
        let Ok(id) = snake_protocol::CanId::from_raw(b.id) else { return Ok(()) };
        let frame = BusFrame::Classic(
            snake_protocol::ClassicFrame::new(id, &[0xFF; 8]).map_err(|_| BusError::BadFrame)?,
        );
        // More frames than the step can carry: the babbler always has one waiting.
        let n = (dt * f64::from(self.cfg.robot_bitrate) / f64::from(frame.bits())).ceil() as usize + 1;
        for _ in 0..n {
            self.babbler.send(&frame)?;
        }
        // Nobody reads the babbler's port.
        self.babbler.flush_inbox();
        Ok(())
    }

    fn send_sensors(&mut self, k: u64) -> Result<(), SilError> {
        Ok(send_sensors(&mut self.sim, k, &mut self.sim_plant)?)
    }

    fn collect_actuators(&mut self, k: u64, window: Duration) -> Result<Vec<[f32; 2]>, SilError> {
        let awaited = vec![true; self.sim.spec().joints()];
        let torques = collect_actuators(&awaited, k, &mut self.sim_plant, || window)?.torques;
        for (slot, t) in self.joints.iter().zip(&torques) {
            match (slot.alive, t) {
                (false, _) => self.stats.dead += 1,
                (true, None) => self.stats.late += 1,
                (true, Some(_)) => {}
            }
        }
        Ok(torques.into_iter().map(|t| t.unwrap_or([0.0; 2])).collect())
    }

    /// Runs for `seconds`, sampling every 20 ms and calling `progress` with the fraction done.
    pub fn run(&mut self, seconds: f64, mut progress: impl FnMut(f64)) -> Result<SilReport, SilError> {
        self.run_watched(seconds, |_, done| progress(done))
    }

    /// [`Sil::run`], calling `watch` with the run and the fraction done before the first step
    /// and after every step: what a recording of the run reads.
    pub fn run_watched(
        &mut self,
        seconds: f64,
        mut watch: impl FnMut(&Sil, f64),
    ) -> Result<SilReport, SilError> {
        let dt = f64::from(self.sim.dt());
        let steps = (seconds / dt).round() as u64;
        let every = ((0.02 / dt).round() as u64).max(1);
        let mut samples = vec![self.sample()];
        watch(self, 0.0);
        for i in 1..=steps {
            self.step()?;
            if i % every == 0 {
                samples.push(self.sample());
            }
            watch(self, i as f64 / steps as f64);
        }
        let robot = self.robot.borrow().stats();
        let elapsed = self.sim.time().max(1e-9);
        Ok(SilReport {
            summary: summarise(&self.sim, self.start),
            stats: self.stats,
            robot,
            robot_load: robot.busy_s / elapsed,
            plant: self.plant.borrow().stats(),
            samples,
        })
    }

    fn sample(&self) -> Sample {
        sample(&self.sim)
    }
}

/// The brain's picture of the robot `spec` builds, for its posture stability check.
pub fn body_geometry(spec: &RobotSpec) -> BodyGeometry {
    BodyGeometry {
        link_length: spec.link_length,
        axle_spacing: spec.axle_spacing,
        axle_depth: spec.diameter / 2.0,
        wheel_radius: spec.wheel_radius,
        module_mass: spec.module_mass,
        wheel_mass: spec.wheel_mass,
        ..BodyGeometry::default()
    }
}

/// Sends the estimator's body state of every module (the robot's motion-capture feed) on `bus`.
pub fn publish_body_states(sim: &Sim, bus: &mut impl CanBus) -> Result<(), BusError> {
    for (i, m) in sim.modules().iter().enumerate() {
        let Some(module) = ModuleId::at_index(i) else { continue };
        let msg = Message::BodyState(BodyState {
            module,
            lateral: Fixed16::saturating_from_si(m.position.y).value,
            vx: Fixed16::saturating_from_si(m.velocity.x).value,
            vy: Fixed16::saturating_from_si(m.velocity.y).value,
            contact: m.contact,
            roll: Roll::from_si(m.roll),
        });
        bus.send(&BusFrame::Classic(msg.encode()))?;
    }
    Ok(())
}

/// Sends every joint module its sensor frame for step `k` on the plant link `bus`.
pub fn send_sensors(sim: &mut Sim, k: u64, bus: &mut impl CanBus) -> Result<(), BusError> {
    for j in 0..sim.spec().joints() {
        let Some(module) = ModuleId::at_index(j) else { continue };
        let joints = sim.read_joint(j).map(|r| r.map(encode_reading));
        let msg = PlantMessage::Sensor(SensorFrame { module, seq: k as u32, joints });
        bus.send(&BusFrame::Fd(msg.encode()))?;
    }
    Ok(())
}

/// What the actuator frames of one step said.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Answers {
    /// Per joint module: the torques of its frame answering the step, if one came.
    pub torques: Vec<Option<[f32; 2]>>,
    /// Per joint module: whether any frame of its came in, for this step or an earlier one (a
    /// node that is there, if late).
    pub heard: Vec<bool>,
}

/// The actuator frames answering step `k`, read from `bus` until every module that `awaited`
/// marks answered or a read waiting `remaining()` got nothing, then whatever else has come in
/// already.
pub fn collect_actuators(
    awaited: &[bool],
    k: u64,
    bus: &mut impl CanBus,
    mut remaining: impl FnMut() -> Duration,
) -> Result<Answers, BusError> {
    let mut answers = Answers { torques: vec![None; awaited.len()], heard: vec![false; awaited.len()] };
    let mut missing = awaited.iter().filter(|a| **a).count();
    loop {
        let wait = if missing > 0 { remaining() } else { Duration::ZERO };
        let Some(frame) = bus.recv(wait)? else { break };
        let Ok(PlantMessage::Actuator(a)) = PlantMessage::decode(frame.id().raw(), frame.data()) else {
            continue;
        };
        let j = a.module.index();
        if let Some(heard) = answers.heard.get_mut(j) {
            *heard = true;
        }
        if a.seq == k as u32
            && let Some(slot) = answers.torques.get_mut(j)
            && slot.is_none()
        {
            *slot = Some(a.torques.map(|t| t.to_si()));
            if awaited.get(j) == Some(&true) {
                missing -= 1;
            }
        }
    }
    Ok(answers)
}

fn encode_reading(r: JointReading) -> JointSensor {
    // Angles within ±2147 rad, speeds and currents far inside the 32-bit fields.
    JointSensor {
        angle: Fixed32::saturating_from_si(r.angle).value,
        speed: Fixed32::saturating_from_si(r.speed).value,
        current: Fixed32::saturating_from_si(r.current).value,
    }
}

#[cfg(test)]
mod tests {
    use snake_protocol::plant::ActuatorFrame;

    use super::*;

    #[test]
    fn a_step_waits_for_the_awaited_nodes_only_and_hears_a_late_one() {
        let hub = Rc::new(RefCell::new(Hub::new("vcan1", 8_000_000, LinkFaults::default(), 0)));
        let clock = Clock::default();
        clock.set(0.0, 1.0);
        let mut sim = HubPort::attach(&hub, &clock);
        let mut node = HubPort::attach(&hub, &clock);
        let answer = |module: u8, seq: u32| {
            let torque = Fixed32::saturating_from_si(0.5).value;
            let module = ModuleId::new(module).unwrap();
            BusFrame::Fd(PlantMessage::Actuator(ActuatorFrame { module, seq, torques: [torque; 2] }).encode())
        };
        // Module 2, taken for gone, answers step 4 late; then module 1 answers step 5; module 3 is
        // silent.
        node.send(&answer(2, 4)).unwrap();
        clock.set(0.001, 1.0);
        node.send(&answer(1, 5)).unwrap();
        let got = collect_actuators(&[true, false, false], 5, &mut sim, || Duration::from_millis(1)).unwrap();
        assert_eq!(got.torques, [Some([0.5; 2]), None, None]);
        assert_eq!(got.heard, [true, true, false], "module 2 is there, if late");
        // Awaited and silent: the step waits out the window and has no answer from it.
        node.send(&answer(1, 6)).unwrap();
        let got = collect_actuators(&[true, true, true], 6, &mut sim, || Duration::from_millis(1)).unwrap();
        assert_eq!(got.torques, [Some([0.5; 2]), None, None]);
        assert_eq!(got.heard, [true, false, false]);
    }
}
