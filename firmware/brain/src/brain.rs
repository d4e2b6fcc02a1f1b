//! The brain's state machine.

use heapless::Vec;
use snake_policy::{BlobError, Policy, PolicyKey};
use snake_protocol::auth::RobotSecret;
use snake_protocol::gait::Serpenoid;
use snake_protocol::{
    AxisMask, ClassicFrame, Command, Destination, Fault, FaultSet, Heartbeat, Message, Mode, ModuleId,
    NodeState, Source, Sync, TxQueue,
};

use crate::MAX_JOINTS;
use crate::body::BodyGeometry;
use crate::chain::{ChainReport, Forming};
use crate::loader::Loader;
use crate::messages::{position, to_all, to_module};
use crate::planner::Planner;
use crate::policy_gait::{Fallback, POLICY_BLOB_BYTES, PolicyGait};
use crate::posture::{Posture, PostureError};
use crate::roles::{Lie, mean_roll};
use crate::sessions::{SessionCounts, Sessions, gated};
use crate::steering::{Steerer, Steering};
use crate::view::{BodyView, Heard, JointView, Readings};

/// Control periods between the brain's heartbeats (10 Hz at a 100 Hz control rate).
const HEARTBEAT_PERIODS: u32 = 10;
/// Frames the brain can hold for sending: a full period of setpoints and more.
const TX_QUEUE: usize = 80;
/// After the axes swap roles, the serpenoid grows from the new gait axis's angles to its full
/// amplitude over this long, s: one period of the thesis gaits, so no setpoint steps.
pub const RAMP_S: f32 = 1.0;
/// When the serpenoid starts, it grows from the joints' angles over this long, s. Started at full
/// amplitude, every joint's shaper ran at its speed limit at once, and the joints of an 8 or
/// 11-module robot on wheels, at their torque limit against each other and the wheels' grip,
/// jammed: 1.6 m in 20 s instead of 4.5 (docs/sil.md).
pub const START_RAMP_S: f32 = 1.0;
/// How long after the serpenoid's start ramp the joints it stalled are taken back, s
/// ([`Observed::stall_clears`]): long enough for the body to be moving.
pub const STALL_SETTLE_S: f32 = 0.5;
/// After the axes swap roles, the brain re-arms the joints the fall whipped past their over-speed
/// bound this long later, s, once the body lies still. Knocked onto its side at 10 s, a 7-module
/// robot's yaw joints latched over-speed 80 ms into the fall at up to 169 deg/s, and held nothing
/// straight from then on (docs/planner.md).
pub const FALL_SETTLE_S: f32 = 0.5;

/// How the brain runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrainConfig {
    /// Modules in the robot; modules 1..N-1 carry joints. With `discover`, the chain is what the brain
    /// finds on the bus instead, and this is the N the loader checks a policy blob for until then
    /// (a shared policy loads for any).
    pub modules: u8,
    /// Find the chain on the bus at boot and grow it when a module beyond it speaks (`chain.rs`),
    /// instead of driving modules 1..N-1 as configured.
    pub discover: bool,
    /// The gait.
    pub gait: Serpenoid,
    /// Periods of silence (no joint state) after which a node counts as lost.
    pub lost_after: u32,
    /// Line-of-sight steering of the serpenoid onto the commanded line (None: the offset stays the
    /// gait's own).
    pub steering: Option<Steering>,
    /// The key whose signature a policy blob must carry (`snake_policy::signed`), from flash or
    /// over the bus.
    pub policy_key: PolicyKey,
    /// The robot's configuration secret: the brain opens the joint nodes' configuration sessions
    /// with it (`snake_protocol::auth`).
    pub robot_secret: RobotSecret,
    /// The body's geometry and masses: the planner refuses a posture it would fall from.
    pub body: BodyGeometry,
}

/// What the brain has seen go wrong.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Observed {
    /// Frames that did not decode.
    pub undecodable: u32,
    /// Fault frames received.
    pub fault_reports: u32,
    /// Times a node fell silent for `lost_after` periods.
    pub lost: u32,
    /// Frames dropped because the transmit queue was full.
    pub tx_dropped: u32,
    /// Policy blobs refused by [`Brain::load_policy`] or [`Brain::load_received`].
    pub policy_refused: u32,
    /// Why the last refused blob was refused.
    pub last_refusal: Option<snake_policy::BlobError>,
    /// Policy transfers the brain ended with an error acknowledgement (CRC, length, sequence, size).
    pub transfers_failed: u32,
    /// Periods that ran the serpenoid although a policy was given.
    pub fallbacks: u32,
    /// Why the last of those periods did.
    pub last_fallback: Option<Fallback>,
    /// Times the axes swapped roles (the robot rolled onto another face).
    pub swaps: u32,
    /// Joints whose over-speed, latched in a fall, the brain cleared once the body lay still.
    pub fall_clears: u32,
    /// Joints that latched Stuck alone as the serpenoid's start formed the wave, which the brain
    /// cleared once, [`STALL_SETTLE_S`] after the ramp. A straight body on a grippy ground stalls its
    /// middle joints at their torque limit as the wave forms (docs/faults.md), which the joint
    /// cannot tell from a lock; a stall goes once the body moves, a stuck joint latches again.
    pub stall_clears: u32,
    /// The configuration sessions the brain opened (and had refused).
    pub sessions: SessionCounts,
    /// The chain it drives: found at boot, re-formed, passive links and rejoins.
    pub chain: ChainReport,
}

/// The brain node. `BLOB` is the largest policy blob it takes over the bus (0 on a brain that only
/// loads one from flash: every transfer is then refused as too large).
#[derive(Debug)]
pub struct Brain<const BLOB: usize = POLICY_BLOB_BYTES> {
    config: BrainConfig,
    joints: Vec<JointView, MAX_JOINTS>,
    bodies: Vec<BodyView, { MAX_JOINTS + 1 }>,
    period: u32,
    observed: Observed,
    tx: TxQueue<TX_QUEUE>,
    /// The learned gait source's memory.
    policy: PolicyGait,
    /// Where its policy comes from.
    loader: Loader<BLOB>,
    /// The posture axis's planner.
    planner: Planner,
    /// Which face is down, so which axis takes the gait.
    lie: Lie,
    /// When the serpenoid started or the axes last swapped roles, s, over how long it ramps, s,
    /// and the gait axis's angles then (in the gait's sense), which it ramps from.
    ramp: Option<(f32, f32, Vec<f32, MAX_JOINTS>)>,
    /// The serpenoid's steering.
    steerer: Steerer,
    /// When the joints a fall whipped are re-armed, s ([`FALL_SETTLE_S`] after a swap).
    rearm_at: Option<f32>,
    /// Where the taking back of the joints the start stalled stands.
    stall_rearm: StallRearm,
    /// The joint nodes' configuration sessions, and the frames that wait for them.
    sessions: Sessions,
    /// The last period's time, s: the clock of the sessions between periods.
    now_s: f32,
    /// Whether the brain still listens for its chain.
    forming: Forming,
}

impl Brain {
    /// A brain for `config` that takes policy blobs of up to [`POLICY_BLOB_BYTES`] over the bus; the
    /// robot's joint modules are 1..modules-1 (clamped to [`MAX_JOINTS`]).
    pub fn new(config: BrainConfig) -> Self {
        Self::with_inbox(config)
    }
}

impl<const BLOB: usize> Brain<BLOB> {
    /// [`Brain::new`] with a bus inbox of `BLOB` bytes.
    pub fn with_inbox(config: BrainConfig) -> Self {
        // A discovering brain starts with no joints: each one it hears joins the chain.
        let n =
            if config.discover { 0 } else { usize::from(config.modules.saturating_sub(1)).min(MAX_JOINTS) };
        // Both capacities hold their n (joints) and n + 1 (modules).
        let joints = core::iter::repeat_n(JointView::UNHEARD, n).collect();
        let bodies = core::iter::repeat_n(BodyView::UNHEARD, n + 1).collect();
        Self {
            config,
            joints,
            bodies,
            period: 0,
            observed: Observed::default(),
            tx: TxQueue::new(),
            policy: PolicyGait::new(),
            loader: Loader::new(config.policy_key, config.modules),
            planner: Planner::new(),
            lie: Lie::Upright,
            ramp: None,
            steerer: Steerer::default(),
            rearm_at: None,
            stall_rearm: StallRearm::Waiting,
            sessions: Sessions::new(config.robot_secret, n),
            now_s: 0.0,
            forming: if config.discover { Forming::Listening(None) } else { Forming::Formed },
        }
    }

    /// How it runs.
    pub fn config(&self) -> &BrainConfig {
        &self.config
    }

    /// The torques the policy commanded last period, in the upright robot's sense.
    #[cfg(test)]
    pub(crate) fn previous_torques(&self) -> &[snake_protocol::units::Torque] {
        self.policy.sent()
    }

    /// What the brain knows of each joint module, module 1 first.
    pub fn joints(&self) -> &[JointView] {
        &self.joints
    }

    /// What went wrong so far.
    pub fn observed(&self) -> Observed {
        let loader = &self.loader;
        Observed {
            sessions: self.sessions.counts,
            tx_dropped: self.tx.dropped(),
            policy_refused: loader.refused,
            last_refusal: loader.last_refusal,
            transfers_failed: loader.transfers_failed,
            chain: self.chain_report(),
            ..self.observed
        }
    }

    /// The chain as it stands.
    fn chain_report(&self) -> ChainReport {
        let lost_after = self.config.lost_after;
        let passive = (self.joints.iter().enumerate())
            .filter(|(_, v)| v.passive(lost_after))
            .fold(0u64, |mask, (j, _)| mask | 1u64.checked_shl(j as u32).unwrap_or(0));
        let modules = match self.forming {
            Forming::Listening(_) => 0,
            Forming::Formed => self.module_count(),
        };
        ChainReport { modules, passive, ..self.observed.chain }
    }

    /// Modules in the chain, the head's included.
    fn module_count(&self) -> u8 {
        self.readings().modules()
    }

    /// A frame from module `m`'s node: a discovering brain grows its chain to reach it, and a
    /// passive link whose node speaks again rejoins.
    fn hear(&mut self, m: ModuleId) {
        if self.config.discover && m.index() >= self.joints.len() {
            self.grow_to(m);
        }
        let lost_after = self.config.lost_after;
        let Some(v) = self.view(m) else { return };
        let rejoined = v.passive(lost_after) && v.heard.iter().any(|h| *h != Heard::default());
        v.silent = 0;
        if rejoined {
            self.observed.chain.rejoins = self.observed.chain.rejoins.saturating_add(1);
        }
    }

    /// Grows the chain to end at module `m`: the modules between that have not spoken are passive
    /// links until they do. After boot it is a re-forming, and the gait starts over from the
    /// angles the joints have.
    fn grow_to(&mut self, m: ModuleId) {
        let n = (m.index() + 1).min(MAX_JOINTS);
        // The silence counters of the new joints start where a lost node's would be.
        let unheard = JointView { silent: self.config.lost_after, ..JointView::UNHEARD };
        while self.joints.len() < n && self.joints.push(unheard).is_ok() {}
        while self.bodies.len() < n + 1 && self.bodies.push(BodyView::UNHEARD).is_ok() {}
        self.sessions.grow(n);
        self.loader.set_modules(self.module_count());
        if self.forming == Forming::Formed {
            self.observed.chain.reforms = self.observed.chain.reforms.saturating_add(1);
            self.policy.stand_down();
            self.ramp = None;
        }
    }

    /// Handles one robot-bus frame.
    pub fn on_frame(&mut self, frame: &ClassicFrame) {
        let Ok(msg) = Message::decode(frame.id().raw(), frame.data()) else {
            self.observed.undecodable = self.observed.undecodable.saturating_add(1);
            return;
        };
        match msg {
            Message::JointState(s) => {
                self.hear(s.source);
                let period = self.period;
                if let Some(v) = self.view(s.source) {
                    let a = s.axis.index();
                    let slots =
                        (v.angle.get_mut(a), v.speed.get_mut(a), v.heard.get_mut(a), v.faults.get_mut(a));
                    if let (Some(angle), Some(speed), Some(heard), Some(faults)) = slots {
                        (*angle, *speed, *heard, *faults) = (s.angle, s.speed, Heard::at(period), s.faults);
                    }
                }
            }
            Message::Fault(f) => {
                self.hear(f.source);
                self.observed.fault_reports = self.observed.fault_reports.saturating_add(1);
                if let Some(slot) = self.view(f.source).and_then(|v| v.faults.get_mut(f.axis.index())) {
                    *slot = f.faults;
                }
            }
            Message::Heartbeat(h) => {
                if let Source::Module(m) = h.source {
                    self.hear(m);
                    if let Some(v) = self.view(m) {
                        v.state = Some(h.state);
                        v.modes = h.modes;
                    }
                }
            }
            Message::BodyState(b) => {
                let period = self.period;
                if let Some(v) = self.bodies.get_mut(b.module.index()) {
                    v.update(&b, period);
                }
            }
            Message::ParamResponse(r) => self.planner.on_param_response(&r),
            Message::Auth(a) => {
                let Self { sessions, tx, now_s, .. } = self;
                sessions.on_auth(&a, *now_s, &mut |msg| tx.push(&msg));
            }
            Message::TransferControl(c) if c.dest() == Destination::All => {
                let Self { loader, sessions, tx, now_s, .. } = self;
                loader.on_control(&c, &mut |msg| route(sessions, tx, *now_s, msg));
            }
            Message::TransferData(d) if d.dest == Destination::All => {
                let Self { loader, sessions, tx, now_s, .. } = self;
                loader.on_data(&d, &mut |msg| route(sessions, tx, *now_s, msg));
            }
            _ => {}
        }
    }

    fn view(&mut self, module: ModuleId) -> Option<&mut JointView> {
        self.joints.get_mut(module.index())
    }

    /// Starts a control period at `t` seconds: queues the Sync and the serpenoid's setpoints. The
    /// first period first clears faults everywhere, tells the nodes their gait axis and puts every
    /// joint of the posture axis (pitch, upright) in Position mode at 0.
    pub fn on_period(&mut self, t: f32) {
        self.on_period_with(t, None);
    }

    /// [`Brain::on_period`] with the gait axis driven by `policy` when one is given and its inputs
    /// are fresh ([`Brain::observation`]): the policy's torques go out as Torque commands. Otherwise,
    /// the period runs the serpenoid, the safe gait source, and a given policy's period is counted
    /// as a fallback.
    pub fn on_period_with(&mut self, t: f32, policy: Option<&Policy<'_>>) {
        self.now_s = t;
        if let Forming::Listening(since) = self.forming {
            if self.forming.listening(t) {
                // The Sync has the nodes report their states; the gait waits for the chain.
                self.send(Message::Sync(Sync { counter: 0 }));
                if since.is_none() {
                    self.heartbeat();
                }
                return;
            }
            self.forming = Forming::Formed;
            self.observed.chain.found_at_boot = self.module_count();
        }
        let rolled = self.update_lie(t);
        if self.period == 0 {
            self.send(to_all(Command::ClearFaults(AxisMask::BOTH)));
            // Always: the nodes may have kept another gait axis from before the brain's restart.
            self.send_gait_axis();
            self.hold_straight();
        } else if rolled {
            self.send_gait_axis();
            self.hold_straight();
            self.rearm_at = Some(t + FALL_SETTLE_S);
            // What a fall latched is the fall's to clear.
            self.stall_rearm = StallRearm::Done;
        } else if self.rearm_at.is_some_and(|at| t >= at) {
            self.rearm_at = None;
            self.rearm_after_fall();
        } else if matches!(self.stall_rearm, StallRearm::At(at) if t >= at) {
            self.stall_rearm = StallRearm::Done;
            // The gait's axis: the start's wave is all it moves.
            let gait = match self.lie.gait_axis() {
                snake_protocol::Axis::Yaw => AxisMask::YAW,
                snake_protocol::Axis::Pitch => AxisMask::PITCH,
            };
            let cleared = self.rearm(gait, only_stuck);
            self.observed.stall_clears = self.observed.stall_clears.saturating_add(cleared);
        }
        self.send(Message::Sync(Sync { counter: self.period as u8 }));
        if self.period.is_multiple_of(HEARTBEAT_PERIODS) {
            self.heartbeat();
        }
        // A residual policy's base steers as the serpenoid does.
        let offset = if policy.and_then(Policy::base).is_some() { self.steer(t) } else { 0.0 };
        // Field by field, so the policy gait can be borrowed beside them.
        let readings = Readings {
            joints: &self.joints,
            bodies: &self.bodies,
            period: self.period,
            lie: self.lie,
            lost_after: self.config.lost_after,
        };
        match policy.map(|p| self.policy.torques(p, &readings, offset)) {
            Some(Ok(torques)) => {
                // Only the serpenoid's start stalls a straight body: a policy first, no re-arm.
                if self.stall_rearm == StallRearm::Waiting {
                    self.stall_rearm = StallRearm::Done;
                }
                let Self { policy, sessions, tx, .. } = self;
                policy.send(&torques, &readings, rolled, &mut |msg| route(sessions, tx, t, msg));
            }
            Some(Err(why)) => {
                self.observed.fallbacks = self.observed.fallbacks.saturating_add(1);
                self.observed.last_fallback = Some(why);
                self.send_serpenoid(t);
            }
            None => self.send_serpenoid(t),
        }
        let lost_after = self.config.lost_after;
        let mut lost = 0;
        for v in &mut self.joints {
            v.silent = v.silent.saturating_add(1);
            if v.silent == lost_after {
                lost += 1;
            }
        }
        self.observed.lost = self.observed.lost.saturating_add(lost);
        let Self { planner, joints, tx, sessions, .. } = self;
        planner.on_period(t, joints, &mut |msg| route(sessions, tx, t, msg));
        sessions.on_period(t, &mut |msg| tx.push(&msg));
        self.period = self.period.wrapping_add(1);
    }

    /// Starts the serpenoid's ramp at `t`, over `over` s, from the gait axis's angles now.
    fn start_ramp(&mut self, t: f32, over: f32) {
        let (axis, sign) = (self.lie.gait_axis(), self.lie.sign());
        self.ramp = Some((t, over, self.joints.iter().map(|v| sign * v.angle_of(axis)).collect()));
    }

    fn send_serpenoid(&mut self, t: f32) {
        let (axis, sign) = (self.lie.gait_axis(), self.lie.sign());
        if self.ramp.is_none() {
            self.start_ramp(t, START_RAMP_S);
            if self.stall_rearm == StallRearm::Waiting {
                self.stall_rearm = StallRearm::At(t + START_RAMP_S + STALL_SETTLE_S);
            }
        }
        let steer = self.steer(t);
        let steering = self.config.steering.unwrap_or_default();
        let ramp = self.ramp.as_ref().map(|(at, over, from)| ((t - at) / over, from));
        let targets: Vec<f32, MAX_JOINTS> = (0..self.joints.len())
            .map(|j| {
                let gait = steering.angle(&self.config.gait, j, t, steer);
                match ramp {
                    Some((w, from)) if w < 1.0 => {
                        let from = from.get(j).copied().unwrap_or(0.0);
                        from + w.max(0.0) * (gait - from)
                    }
                    _ => gait,
                }
            })
            .collect();
        for (j, (m, target)) in self.modules().zip(targets).enumerate() {
            if self.commandable(j, axis) {
                self.send(position(m, axis, sign * target, 0.0));
            }
        }
        self.policy.stand_down();
    }

    /// The steering's joint offset for this period, from the mean of the fresh body states (the
    /// centre of mass: the modules weigh the same); without fresh ones the offset holds. A gait
    /// that does not undulate does not steer: its offset would only bend the standing body.
    fn steer(&mut self, t: f32) -> f32 {
        let Some(steering) = self.config.steering.filter(|_| self.config.gait.undulates()) else {
            return 0.0;
        };
        let period = self.period;
        let (mut n, mut sum) = (0u16, [0.0f32; 3]);
        for b in self.bodies.iter().filter(|b| b.heard.fresh(period)) {
            n += 1;
            sum[0] += b.lateral.to_si();
            sum[1] += b.vx.to_si();
            sum[2] += b.vy.to_si();
        }
        if n == 0 {
            return self.steerer.offset();
        }
        let n = f32::from(n);
        self.steerer.update(&steering, t, sum[0] / n, [sum[1] / n, sum[2] / n])
    }

    /// Follows the robot's roll (the mean of this period's body states): returns whether the lie
    /// changed, and then drops the posture (the joints reload their boot parameters on the axes
    /// it tuned) and starts the serpenoid's ramp from the new gait axis's angles. In the first
    /// period it is how the robot was found, not a swap.
    fn update_lie(&mut self, t: f32) -> bool {
        let period = self.period;
        let rolls = self.bodies.iter().filter(|b| b.heard.fresh(period)).map(|b| b.roll.to_si());
        let Some(roll) = mean_roll(rolls) else { return false };
        let lie = self.lie.after(roll);
        if lie == self.lie {
            return false;
        }
        self.lie = lie;
        if period == 0 {
            self.planner.on_boot_lie(lie);
        } else {
            self.observed.swaps = self.observed.swaps.saturating_add(1);
            if let Some(axes) = self.planner.on_roll() {
                self.send(to_all(Command::LoadDefaults(axes)));
            }
        }
        self.start_ramp(t, RAMP_S);
        // The policy's switch setpoints go to the new gait axis; its previous torques were the
        // old axis's.
        self.policy.stand_down();
        true
    }

    /// Clears the over-speed of every joint that latched it and nothing else, and takes those
    /// joints back into the gait and the straight hold. Over-speed in a fall is the world's doing; a
    /// joint that latched anything more (stuck, unpowered) stays off.
    fn rearm_after_fall(&mut self) {
        let cleared = self.rearm(AxisMask::BOTH, only_overspeed);
        if cleared > 0 {
            self.observed.fall_clears = self.observed.fall_clears.saturating_add(cleared);
            self.hold_straight();
            // Re-enables the gait axis in Torque mode with the policy's switch setpoints.
            self.policy.reenable();
        }
    }

    /// Clears the faults of every joint axis in `axes` whose latched set is `latched`'s, on the
    /// nodes and in its view; returns how many.
    fn rearm(&mut self, axes: AxisMask, latched: fn(FaultSet) -> bool) -> u32 {
        let mut cleared = 0;
        for (j, m) in self.modules().enumerate() {
            let Some(view) = self.joints.get_mut(j) else { continue };
            let mut taken = [false; 2];
            for ((f, taken), axis) in view.faults.iter_mut().zip(&mut taken).zip(snake_protocol::Axis::ALL) {
                if axes.contains(*axis) && latched(*f) {
                    // The node's next state confirms it; until then the joint takes commands again.
                    *f = FaultSet::EMPTY;
                    *taken = true;
                    cleared += 1;
                }
            }
            if let Some(axes) = AxisMask::of(taken[0], taken[1]) {
                self.send(to_module(m, Command::ClearFaults(axes)));
            }
        }
        cleared
    }

    fn send_gait_axis(&mut self) {
        self.send(to_all(Command::SetGaitAxis(self.lie.gait_axis())));
    }

    /// Puts every joint of the posture axis in Position mode at 0: each joint plans its shaped
    /// move from where it is, so leaving Torque mode or a posture does not jump.
    fn hold_straight(&mut self) {
        let axis = self.lie.gait_axis().other();
        for (j, m) in self.modules().enumerate() {
            if self.commandable(j, axis) {
                self.send(position(m, axis, 0.0, 0.0));
            }
        }
    }

    /// Whether joint `j`'s `axis` takes commands ([`JointView::commandable`]).
    fn commandable(&self, j: usize, axis: snake_protocol::Axis) -> bool {
        self.readings().commandable(j, axis)
    }

    /// Which face of the robot is down.
    pub fn lie(&self) -> Lie {
        self.lie
    }

    fn modules(&self) -> impl Iterator<Item = ModuleId> + use<BLOB> {
        (1..=self.joints.len() as u8).filter_map(ModuleId::new)
    }

    /// Queues the brain's heartbeat: Boot until its first control period, Operational after.
    pub fn heartbeat(&mut self) {
        let state = if self.period == 0 { NodeState::Boot } else { NodeState::Operational };
        let saturate = |n: u32| u16::try_from(n).unwrap_or(u16::MAX);
        self.send(Message::Heartbeat(Heartbeat {
            source: Source::Brain,
            state,
            modes: [Mode::Off; 2],
            uptime_s: 0,
            // A refused policy blob or transfer is a refused frame sequence: the sender sees it here.
            rejected: saturate(
                self.observed
                    .undecodable
                    .saturating_add(self.loader.refused)
                    .saturating_add(self.loader.transfers_failed),
            ),
            bus_errors: saturate(self.tx.dropped()),
        }));
    }

    /// The next frame to send.
    #[must_use]
    pub fn poll_transmit(&mut self) -> Option<ClassicFrame> {
        self.tx.pop()
    }

    fn send(&mut self, msg: Message) {
        let now_s = self.now_s;
        route(&mut self.sessions, &mut self.tx, now_s, msg);
    }

    /// Runs `posture` on the posture axis (pitch, upright) from the next period on (the planner's
    /// Status says how it goes), replacing the one running; the gait axis keeps its gait source.
    pub fn start_posture(&mut self, posture: Posture) -> Result<(), PostureError> {
        if !posture.fits(self.module_count()) {
            return Err(PostureError::NoSuchJoint);
        }
        let body = &self.config.body;
        if !body.stability(self.module_count(), posture.moves()).holds(body) {
            return Err(PostureError::Unstable);
        }
        self.planner.start(posture, self.joints.len(), self.lie);
        Ok(())
    }

    /// Takes the running (or reached) posture back to straight and the joints back to their boot
    /// parameters: the tuning a posture wrote stays otherwise, and a crawl after it would run on it.
    pub fn release_posture(&mut self) -> Result<(), PostureError> {
        if self.planner.release(self.joints.len()) { Ok(()) } else { Err(PostureError::NothingToRelease) }
    }

    /// The posture axis's planner.
    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// The policy's observation this period, from the robot-bus integers
    /// (`snake_policy::Layout::observe`), or why there is none.
    pub fn observation(&self) -> Result<snake_policy::Observation, Fallback> {
        self.policy.observation(&self.readings())
    }

    fn readings(&self) -> Readings<'_> {
        Readings {
            joints: &self.joints,
            bodies: &self.bodies,
            period: self.period,
            lie: self.lie,
            lost_after: self.config.lost_after,
        }
    }

    /// Checks `blob` (in flash, or anywhere the caller has it): its signature by the brain's
    /// `policy_key` first, then its format and module count; then unpacks it into `store`
    /// (`snake_policy::MAX_WEIGHTS` entries always do). A refusal is counted, and leaves `store`
    /// untouched when the signature is what fails.
    pub fn load_policy<'w>(&mut self, blob: &[u8], store: &'w mut [i16]) -> Result<Policy<'w>, BlobError> {
        self.loader.load(blob, store)
    }

    /// Whether a policy blob arrived complete over the bus and waits for [`Brain::load_received`].
    pub fn policy_received(&self) -> bool {
        self.loader.received()
    }

    /// Loads the blob that arrived over the bus, as [`Brain::load_policy`] does; `None` when none
    /// waits. Each arrival is loaded once.
    pub fn load_received<'w>(&mut self, store: &'w mut [i16]) -> Option<Result<Policy<'w>, BlobError>> {
        self.loader.load_received(store)
    }

    /// Checks the signature of the blob that arrived over the bus, without loading it, so that a
    /// caller with a single weight store gives up its running policy only for a blob its key
    /// signed (then [`Brain::load_received`]); `None` when none waits. A refused blob is counted,
    /// as [`Brain::load_received`] counts one, and dropped.
    pub fn check_received(&mut self) -> Option<Result<(), BlobError>> {
        self.loader.check_received()
    }
}

/// Queues `msg`, through its modules' configuration sessions if a node takes it only inside one.
fn route(sessions: &mut Sessions, tx: &mut TxQueue<TX_QUEUE>, now_s: f32, msg: Message) {
    if gated(&msg) {
        sessions.submit(msg, now_s, &mut |m| tx.push(&m));
    } else {
        tx.push(&msg);
    }
}

/// Whether over-speed is the one fault latched: what a fall leaves on a joint it whipped.
fn only_overspeed(f: FaultSet) -> bool {
    !f.is_empty() && f.iter().all(|f| f == Fault::OverSpeed)
}

/// Whether stuck is the one fault latched: what a stall leaves.
fn only_stuck(f: FaultSet) -> bool {
    !f.is_empty() && f.iter().all(|f| f == Fault::Stuck)
}

/// Where taking back the joints the serpenoid's start stalled stands: once per boot.
#[derive(Clone, Copy, Debug, PartialEq)]
enum StallRearm {
    /// The serpenoid has not started.
    Waiting,
    /// It started; at this time, s.
    At(f32),
    /// Done, or never to be.
    Done,
}

#[cfg(test)]
mod tests {
    use snake_protocol::{Axis, NodeCommand};

    use super::*;
    use crate::tests::drain;

    fn brain() -> Brain {
        Brain::new(crate::tests::config(5))
    }

    #[test]
    fn each_period_is_a_sync_then_the_yaw_setpoints() {
        let mut b = brain();
        b.on_period(0.0);
        let first = drain(&mut b);
        assert!(matches!(first[0], Message::NodeCommand(_)));
        assert!(matches!(
            first[1],
            Message::NodeCommand(NodeCommand { command: Command::SetGaitAxis(Axis::Yaw), .. })
        ));
        assert!(matches!(
            first[7],
            Message::Heartbeat(Heartbeat { source: Source::Brain, state: NodeState::Boot, .. })
        ));
        assert_eq!(first.len(), 2 + 4 + 1 + 1 + 4);
        b.on_period(0.25);
        let msgs = drain(&mut b);
        assert_eq!(msgs.len(), 1 + 4, "no heartbeat until the tenth period");
        assert!(matches!(msgs[0], Message::Sync(Sync { counter: 1 })));
        // The gait grows from the joints' angles (straight) over START_RAMP_S, then runs at full
        // amplitude.
        let check = |msgs: &[Message], t: f32, weight: f32| {
            for (j, m) in msgs.iter().enumerate() {
                let Message::Setpoint(s) = m else { panic!("{m:?}") };
                assert_eq!((s.axis, s.mode), (Axis::Yaw, Mode::Position));
                let expected = weight * 0.5 * (2.0f32 * t - j as f32).sin();
                assert!((s.position.to_si() - expected).abs() < 2e-3, "t {t}, joint {j}: {:?}", s.position);
            }
        };
        check(&msgs[1..], 0.25, 0.25 / START_RAMP_S);
        b.on_period(START_RAMP_S + 0.25);
        let msgs = drain(&mut b);
        check(&msgs[1..5], START_RAMP_S + 0.25, 1.0);
    }

    #[test]
    fn silent_nodes_are_counted_once() {
        let mut b = brain();
        for i in 0..10 {
            b.on_period(i as f32 * 0.01);
        }
        assert_eq!(b.observed().lost, 4);
    }
}
