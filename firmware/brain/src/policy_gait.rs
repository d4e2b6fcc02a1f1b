//! The learned gait source: the brain's side of a `snake_policy::Policy`.
//!
//! Each period with a policy, the brain builds the observation from what it heard on the robot bus
//! (body states per module, yaw joint states per joint, the torques it sent last period), runs the
//! policy and sends its torques as Torque commands: a Torque-mode setpoint to a yaw joint that is not
//! in Torque mode yet (the switch, or a node whose heartbeat says it restarted Off), and the group
//! torque frames for all. Inputs older than [`MAX_AGE`](crate::MAX_AGE) periods are never fed to
//! the policy: the period runs the serpenoid instead (the safe source, followed by the joints with
//! their own sensors) and counts a [`Fallback`].
//!
//! The caller owns the weight store and the [`Policy`] that borrows it, so the brain holds no
//! borrow and outlives any policy: to replace one, the caller drops it and loads the next into the
//! same store ([`Brain::load_policy`] for a blob in flash, [`Brain::load_received`] for one that
//! arrived over the bus as a `TransferKind::PolicyBlob` transfer). Either must be signed by the key
//! in the brain's configuration (`snake_policy::signed`). A blob that fails any check is
//! refused, counted and reported in the brain's heartbeat (`rejected`), and the caller has no policy
//! to pass: the brain stays on the serpenoid.

use heapless::Vec;
use snake_policy::{BlobError, Layout, MAX_ACTIONS, Observation, Policy, Signal, action, signed};
use snake_protocol::transfer::{AckStatus, TransferAck, TransferControl, TransferData, TransferKind};
use snake_protocol::units::{Angle, Speed, Torque};
use snake_protocol::{Destination, GROUP_SIZE, GroupIndex, GroupTorque, Message, Mode, ModuleId, Setpoint};

use crate::brain::Brain;
use crate::roles::Lie;

/// Bus inbox of [`Brain::new`]: the largest blob (16 modules, 64x64 hidden layers, every varint at
/// its longest) is 23,903 bytes (test).
pub const POLICY_BLOB_BYTES: usize = 24 * 1024;

/// Why a period with a policy ran the serpenoid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fallback {
    /// The policy is for another number of modules than the brain drives.
    WrongModules,
    /// This module's yaw joint state is older than `MAX_AGE` periods (or never came).
    StaleJoint(ModuleId),
    /// This module's body state is older than `MAX_AGE` periods (or never came).
    StaleBody(ModuleId),
}

impl<const BLOB: usize> Brain<BLOB> {
    /// The policy's observation this period, from the robot-bus integers
    /// (`snake_policy::Layout::observe`), or why there is none.
    pub fn observation(&self) -> Result<Observation, Fallback> {
        let layout = Layout::new(self.config.modules).map_err(|_| Fallback::WrongModules)?;
        let stale = |heard: crate::Heard| !heard.fresh(self.period);
        let gait = self.lie().gait_axis().index();
        let gait_stale = |v: &crate::JointView| v.heard.get(gait).is_none_or(|h| stale(*h));
        if let Some(m) = self.joints.iter().position(gait_stale).and_then(ModuleId::at_index) {
            return Err(Fallback::StaleJoint(m));
        }
        if let Some(m) = self.bodies.iter().position(|v| stale(v.heard)).and_then(ModuleId::at_index) {
            return Err(Fallback::StaleBody(m));
        }
        Ok(layout.observe(|signal, i| self.counts(signal, i).unwrap_or(0)))
    }

    /// The policy's inputs in the upright robot's terms: the gait axis's, in the sense of an
    /// upright yaw joint (`Lie::sign`).
    fn counts(&self, signal: Signal, i: usize) -> Option<i16> {
        let body = self.bodies.get(i);
        let joint = self.joints.get(i);
        let gait = self.lie().gait_axis().index();
        let signed = |raw: i16| in_sense(self.lie(), raw);
        match signal {
            Signal::VelocityX => body.map(|b| b.vx.raw()),
            Signal::VelocityY => body.map(|b| b.vy.raw()),
            Signal::LateralPosition => body.map(|b| b.lateral.raw()),
            Signal::JointAngle => joint.and_then(|j| j.angle.get(gait)).map(|a| signed(a.raw())),
            Signal::JointSpeed => joint.and_then(|j| j.speed.get(gait)).map(|s| signed(s.raw())),
            Signal::PreviousTorque => self.sent.get(i).map(|t| t.raw()),
        }
    }

    /// The yaw torques `policy` commands this period.
    pub(crate) fn policy_torques(
        &mut self,
        policy: &Policy<'_>,
    ) -> Result<Vec<Torque, MAX_ACTIONS>, Fallback> {
        if policy.layout().modules() != self.config.modules {
            return Err(Fallback::WrongModules);
        }
        let observation = self.observation()?;
        // The observation has the policy's length: both come from the same module count.
        let actions = policy.act(&observation, &mut self.scratch).map_err(|_| Fallback::WrongModules)?;
        Ok(actions.iter().map(|&a| action::torque(snake_policy::Q15::from_bits(a))).collect())
    }

    /// Queues the policy's torques on the gait axis (in its sense, `Lie::sign`): Torque-mode
    /// setpoints for the joints to enable, then the group frames, except while `swapping` axes.
    pub(crate) fn send_torques(&mut self, policy: &[Torque], swapping: bool) {
        let axis = self.lie().gait_axis();
        let torques: Vec<Torque, MAX_ACTIONS> =
            policy.iter().map(|t| Torque::from_raw(in_sense(self.lie(), t.raw()))).collect();
        let enable_all = !self.torque_mode;
        for (j, (m, &torque)) in self.modules().zip(&torques).enumerate() {
            let off = self.joints.get(j).and_then(|v| v.modes.get(axis.index())) == Some(&Mode::Off);
            if (enable_all || off) && self.commandable(j, axis) {
                self.send(Message::Setpoint(Setpoint {
                    dest: Destination::Module(m),
                    axis,
                    mode: Mode::Torque,
                    position: Angle::ZERO,
                    speed: Speed::ZERO,
                    torque,
                }));
            }
        }
        // In the period the axes swap, the setpoints carry all the torques. Group frames outrank
        // setpoints and the swap itself on the bus: they would reach a node before its new gait
        // axis, and drive the old one, still in Torque mode, for a tick.
        let groups = if swapping { 0 } else { torques.len() };
        for (g, chunk) in torques.get(..groups).unwrap_or_default().chunks(GROUP_SIZE).enumerate() {
            let Some(group) = u8::try_from(g).ok().and_then(GroupIndex::new) else { break };
            let mut slots = [None; GROUP_SIZE];
            slots.iter_mut().zip(chunk).for_each(|(slot, &t)| *slot = Some(t));
            self.send(Message::GroupTorque(GroupTorque { group, torques: slots }));
        }
        self.sent = policy.iter().copied().collect();
        self.torque_mode = true;
    }

    /// Checks `blob` (in flash, or anywhere the caller has it): its signature by the brain's
    /// `policy_key` first, then its format and module count; then unpacks it into `store`
    /// (`snake_policy::MAX_WEIGHTS` entries always do). A refusal is counted, and leaves `store`
    /// untouched when the signature is what fails.
    pub fn load_policy<'w>(&mut self, blob: &[u8], store: &'w mut [i16]) -> Result<Policy<'w>, BlobError> {
        let loaded = Policy::load_signed(blob, &self.config.policy_key, self.config.modules, store);
        self.count_refusal(loaded)
    }

    /// Whether a policy blob arrived complete over the bus and waits for [`Brain::load_received`].
    pub fn policy_received(&self) -> bool {
        self.received
    }

    /// Loads the blob that arrived over the bus, as [`Brain::load_policy`] does; `None` when none
    /// waits. Each arrival is loaded once.
    pub fn load_received<'w>(&mut self, store: &'w mut [i16]) -> Option<Result<Policy<'w>, BlobError>> {
        if !core::mem::take(&mut self.received) {
            return None;
        }
        let Some((TransferKind::PolicyBlob, blob)) = self.inbox.completed() else { return None };
        let loaded = Policy::load_signed(blob, &self.config.policy_key, self.config.modules, store);
        Some(self.count_refusal(loaded))
    }

    /// Checks the signature of the blob that arrived over the bus, without loading it, so that a
    /// caller with a single weight store gives up its running policy only for a blob its key
    /// signed (then [`Brain::load_received`]); `None` when none waits. A refused blob is counted,
    /// as [`Brain::load_received`] counts one, and dropped.
    pub fn check_received(&mut self) -> Option<Result<(), BlobError>> {
        if !self.received {
            return None;
        }
        let Some((TransferKind::PolicyBlob, blob)) = self.inbox.completed() else { return None };
        let checked = signed::open(blob, &self.config.policy_key).map(|_| ());
        if let Err(e) = checked {
            self.received = false;
            self.refuse(e);
        }
        Some(checked)
    }

    fn count_refusal<'w>(&mut self, loaded: Result<Policy<'w>, BlobError>) -> Result<Policy<'w>, BlobError> {
        if let Err(e) = loaded {
            self.refuse(e);
        }
        loaded
    }

    fn refuse(&mut self, e: BlobError) {
        self.observed.policy_refused = self.observed.policy_refused.saturating_add(1);
        self.observed.last_refusal = Some(e);
    }

    pub(crate) fn on_transfer_control(&mut self, c: &TransferControl) {
        if matches!(c, TransferControl::Start { .. }) {
            // A new transfer replaces the reassembler's last payload.
            self.received = false;
        }
        if let Some(ack) = self.inbox.on_control(c) {
            self.received = ack.status == AckStatus::Complete;
            self.acknowledge(ack);
        }
    }

    pub(crate) fn on_transfer_data(&mut self, d: &TransferData) {
        if let Some(ack) = self.inbox.on_data(d) {
            self.acknowledge(ack);
        }
    }

    fn acknowledge(&mut self, ack: TransferAck) {
        if !matches!(ack.status, AckStatus::Ready | AckStatus::Complete) {
            self.observed.transfers_failed = self.observed.transfers_failed.saturating_add(1);
        }
        self.send(Message::TransferAck(ack));
    }
}

/// A gait-axis count between the upright robot's sense and the joint's (`Lie::sign`).
fn in_sense(lie: Lie, raw: i16) -> i16 {
    if lie.mirrors_gait() { raw.saturating_neg() } else { raw }
}
