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
//! Where the policy comes from is `loader.rs`'s part.

use heapless::Vec;
use snake_policy::modular::{Context, Flagged};
use snake_policy::{Layout, MAX_ACTIONS, Observation, Policy, Scratch, Signal, action};
use snake_protocol::units::{Angle, Speed, Torque};
use snake_protocol::{GROUP_SIZE, GroupIndex, GroupTorque, Message, Mode, ModuleId};

use crate::messages;
use crate::roles::Lie;
use crate::view::{Heard, JointView, Readings};

/// Bus inbox of [`Brain::new`](crate::Brain::new): the largest blob (16 modules, 64x64 hidden
/// layers, every varint at its longest, a residual base) is 23,915 bytes (test).
pub const POLICY_BLOB_BYTES: usize = 24 * 1024;

/// Why a period with a policy ran the serpenoid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fallback {
    /// The policy is for another number of modules than the brain drives (and is not shared).
    WrongModules,
    /// This module's yaw joint state is older than `MAX_AGE` periods (or never came).
    StaleJoint(ModuleId),
    /// This module's body state is older than `MAX_AGE` periods (or never came).
    StaleBody(ModuleId),
}

/// The policy gait's memory between periods.
#[derive(Debug)]
pub(crate) struct PolicyGait {
    /// The torques the policy commanded last period (in the upright robot's sense), its
    /// previous-torque input (zero after a serpenoid period: the brain then sent no torque).
    sent: Vec<Torque, MAX_ACTIONS>,
    /// Whether the last period's gait commands were the policy's (the gait axis is in Torque mode).
    torque_mode: bool,
    scratch: Scratch,
}

impl PolicyGait {
    pub(crate) fn new() -> Self {
        Self { sent: Vec::new(), torque_mode: false, scratch: Scratch::new() }
    }

    /// The policy's observation this period, from the robot-bus integers
    /// (`snake_policy::Layout::observe`), or why there is none.
    pub(crate) fn observation(&self, r: &Readings<'_>) -> Result<Observation, Fallback> {
        let layout = Layout::new(r.modules()).map_err(|_| Fallback::WrongModules)?;
        let stale = |heard: Heard| !heard.fresh(r.period);
        let gait = r.lie.gait_axis().index();
        // A passive link's joint has no inputs to be stale: it reads as an unpowered joint at rest.
        let gait_stale =
            |v: &JointView| !v.passive(r.lost_after) && v.heard.get(gait).is_none_or(|h| stale(*h));
        if let Some(m) = r.joints.iter().position(gait_stale).and_then(ModuleId::at_index) {
            return Err(Fallback::StaleJoint(m));
        }
        if let Some(m) = r.bodies.iter().position(|v| stale(v.heard)).and_then(ModuleId::at_index) {
            return Err(Fallback::StaleBody(m));
        }
        Ok(layout.observe(|signal, i| self.counts(r, signal, i).unwrap_or(0)))
    }

    /// The policy's inputs in the upright robot's terms: the gait axis's, in the sense of an
    /// upright yaw joint (`Lie::sign`).
    fn counts(&self, r: &Readings<'_>, signal: Signal, i: usize) -> Option<i16> {
        let body = r.bodies.get(i);
        match signal {
            Signal::VelocityX => body.map(|b| b.vx.raw()),
            Signal::VelocityY => body.map(|b| b.vy.raw()),
            Signal::LateralPosition => body.map(|b| b.lateral.raw()),
            Signal::JointAngle => gait_state(r, i).0,
            Signal::JointSpeed => gait_state(r, i).1,
            Signal::PreviousTorque => self.sent.get(i).map(|t| t.raw()).filter(|_| !r.passive(i)),
        }
    }

    /// The yaw torques `policy` commands this period. A shared policy runs on the chain the brain
    /// drives whatever its length; a dense one only on its own N. A residual policy's torques are
    /// added to its base's, which tracks the serpenoid with the steering's `offset` (rad) from the
    /// joints' readings (`snake_policy::residual`).
    pub(crate) fn torques(
        &mut self,
        policy: &Policy<'_>,
        r: &Readings<'_>,
        offset: f32,
    ) -> Result<Vec<Torque, MAX_ACTIONS>, Fallback> {
        let observation = self.observation(r)?;
        // What a fault-aware actor reads: the joints this brain no longer drives, and its clock.
        let axis = r.lie.gait_axis();
        let flagged: Flagged = (0..r.joints.len()).filter(|&j| !r.commandable(j, axis)).collect();
        let context = Context { flagged, tick: r.period };
        // The one length a policy refuses is a chain it was not made for.
        let actions =
            policy.act_in(&observation, context, &mut self.scratch).map_err(|_| Fallback::WrongModules)?;
        let own = actions.iter().map(|&a| action::torque(snake_policy::Q15::from_bits(a)));
        let Some(base) = policy.base() else { return Ok(own.collect()) };
        Ok(own
            .enumerate()
            .map(|(j, torque)| {
                let (angle, speed) = reading(r, j);
                // The sum saturates at the type's ±32.8 N m only where the joint's limiter (its
                // torque limit is at most 10 N m) would clamp it anyway.
                Torque::saturating_from_si(torque.to_si() + base.torque(j, context, offset, angle, speed))
                    .value
            })
            .collect())
    }

    /// Hands `send` the policy's torques on the gait axis (in its sense, `Lie::sign`): Torque-mode
    /// setpoints for the joints to enable, then the group frames, except while `swapping` axes.
    pub(crate) fn send(
        &mut self,
        policy: &[Torque],
        r: &Readings<'_>,
        swapping: bool,
        send: &mut impl FnMut(Message),
    ) {
        let axis = r.lie.gait_axis();
        let torques: Vec<Torque, MAX_ACTIONS> =
            policy.iter().map(|t| Torque::from_raw(in_sense(r.lie, t.raw()))).collect();
        for (j, (m, &torque)) in r.joint_modules().zip(&torques).enumerate() {
            let off = r.joints.get(j).and_then(|v| v.modes.get(axis.index())) == Some(&Mode::Off);
            if (!self.torque_mode || off) && r.commandable(j, axis) {
                send(messages::torque(m, axis, torque));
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
            send(Message::GroupTorque(GroupTorque { group, torques: slots }));
        }
        // A passive link got nothing: its previous torque is 0.
        self.sent =
            policy.iter().enumerate().map(|(j, &t)| if r.passive(j) { Torque::ZERO } else { t }).collect();
        self.torque_mode = true;
    }

    /// The torques the policy commanded last period, in the upright robot's sense.
    #[cfg(test)]
    pub(crate) fn sent(&self) -> &[Torque] {
        &self.sent
    }

    /// The period ran another gait source: the policy's next period starts from no torque, and
    /// switches the gait axis into Torque mode again.
    pub(crate) fn stand_down(&mut self) {
        self.sent.clear();
        self.torque_mode = false;
    }

    /// Switches the gait axis into Torque mode again next period (joints a fall whipped were
    /// re-armed), keeping the previous torques.
    pub(crate) fn reenable(&mut self) {
        self.torque_mode = false;
    }
}

/// Joint `i`'s gait-axis angle and speed counts in the upright robot's sense (`Lie::sign`): none
/// for a passive link, or an axis never heard.
fn gait_state(r: &Readings<'_>, i: usize) -> (Option<i16>, Option<i16>) {
    let gait = r.lie.gait_axis().index();
    let joint = r.joints.get(i).filter(|_| !r.passive(i));
    let signed = |raw: Option<i16>| raw.map(|raw| in_sense(r.lie, raw));
    (
        signed(joint.and_then(|j| j.angle.get(gait)).map(|a| a.raw())),
        signed(joint.and_then(|j| j.speed.get(gait)).map(|s| s.raw())),
    )
}

/// Joint `j`'s gait-axis angle and speed (rad, rad/s) in the upright robot's sense; a passive
/// link's, or one never heard, read 0 as its observation does.
fn reading(r: &Readings<'_>, j: usize) -> (f32, f32) {
    let (angle, speed) = gait_state(r, j);
    (angle.map_or(0.0, |a| Angle::from_raw(a).to_si()), speed.map_or(0.0, |s| Speed::from_raw(s).to_si()))
}

/// A gait-axis count between the upright robot's sense and the joint's (`Lie::sign`).
fn in_sense(lie: Lie, raw: i16) -> i16 {
    if lie.mirrors_gait() { raw.saturating_neg() } else { raw }
}
