//! The planner's parameter rounds: before a posture's first move, each moving joint's shaper
//! acceleration is written and its speed limit read, and the posture's parameters are written to
//! every joint module; the moves start once every joint has answered.
//!
//! The requests go out a few per period (`REQUESTS_PER_PERIOD`), and the unanswered ones go again
//! in later rounds before a silent joint stops the posture.

use heapless::Vec;
use snake_joint::param;
use snake_protocol::{
    Axis, Destination, Message, ModuleId, ParamOp, ParamRequest, ParamResponse, ParamStatus,
};

use super::Abort;
use crate::MAX_JOINTS;
use crate::posture::Posture;

/// Periods after a complete round of parameter requests before the unanswered ones go again.
const RESEND_PERIODS: u32 = 10;
/// Rounds of parameter requests sent before a silent joint stops the planner.
pub(super) const TRIES: u32 = 3;
/// Parameter requests sent per control period at most: about 1 ms of the robot bus, so the
/// configuration never crowds out a period's states and commands (all at once, an 11-module
/// posture's 68 requests held a joint state back 18 ms).
const REQUESTS_PER_PERIOD: usize = 8;

/// Bits of a joint's pending requests: one per posture parameter from bit 0, then the moving
/// joints' own two.
const ACCEL_BIT: u8 = 1 << 6;
const SPEED_BIT: u8 = 1 << 7;

/// What a moving joint confirmed of the limits its shaper will run under.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Confirmed {
    /// The shaper acceleration it took, rad/s².
    Accel(f32),
    /// Its speed limit, rad/s.
    SpeedLimit(f32),
}

/// Where the rounds are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Round {
    /// Every joint answered everything.
    Done,
    /// Requests are out or waiting for their turn.
    Going,
    /// This joint did not answer in [`TRIES`] rounds.
    NoAnswer(ModuleId),
}

/// The requests of one posture's configuration and their answers.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Tuning {
    /// Each joint module's unanswered requests, module 1's first.
    pending: Vec<u8, MAX_JOINTS>,
    /// Each joint module's requests sent in this round.
    asked: Vec<u8, MAX_JOINTS>,
    /// Periods since the round of parameter requests was complete.
    since_asked: u32,
    tries: u32,
}

impl Tuning {
    /// No configuration.
    pub(super) const fn new() -> Self {
        Self { pending: Vec::new(), asked: Vec::new(), since_asked: 0, tries: 0 }
    }

    /// The configuration of `posture` on a robot with `joints` joint modules.
    pub(super) fn of(posture: &Posture, joints: usize) -> Self {
        let params = (1u8 << posture.params().len()) - 1;
        let pending = (1..=joints)
            .map(|j| {
                let moves = posture.moves().iter().any(|m| usize::from(m.module.get()) == j);
                if moves { params | ACCEL_BIT | SPEED_BIT } else { params }
            })
            .collect();
        Self { pending, asked: core::iter::repeat_n(0, joints).collect(), since_asked: 0, tries: 1 }
    }

    /// Takes a joint's answer for `posture` run on `axis`: what it confirmed of move `i`'s joint's
    /// limits, if anything, or the abort a refusal is.
    pub(super) fn on_response(
        &mut self,
        posture: &Posture,
        axis: Axis,
        r: &ParamResponse,
    ) -> Result<Option<(usize, Confirmed)>, Abort> {
        let Some(pending) = self.pending.get_mut(r.source.index()) else { return Ok(None) };
        if r.status != ParamStatus::Ok {
            return Err(Abort::Refused { module: r.source, status: r.status });
        }
        let posture_param =
            posture.params().iter().position(|(a, id, _)| (physical(axis, *a), *id) == (r.axis, r.param));
        let moving = posture.moves().iter().position(|m| m.module == r.source).filter(|_| r.axis == axis);
        Ok(match (moving, posture_param) {
            (Some(i), _) if r.write && r.param == param::ACCEL_LIMIT => {
                *pending &= !ACCEL_BIT;
                Some((i, Confirmed::Accel(r.value)))
            }
            (Some(i), _) if !r.write && r.param == param::SPEED_LIMIT => {
                *pending &= !SPEED_BIT;
                Some((i, Confirmed::SpeedLimit(r.value)))
            }
            (_, Some(i)) if r.write => {
                *pending &= !(1 << i);
                None
            }
            _ => None,
        })
    }

    /// Hands `send` this period's share of the requests of `posture` run on `axis`.
    pub(super) fn poll(&mut self, posture: &Posture, axis: Axis, send: &mut impl FnMut(Message)) -> Round {
        let mut budget = REQUESTS_PER_PERIOD;
        let mut first_waiting = None;
        let mut round_done = true;
        for (j, &pending) in self.pending.iter().enumerate().filter(|(_, p)| **p != 0) {
            let Some(module) = u8::try_from(j + 1).ok().and_then(ModuleId::new) else { continue };
            first_waiting = first_waiting.or(Some(module));
            let Some(asked) = self.asked.get_mut(j) else { continue };
            let fresh = pending & !*asked;
            for bit in (0..8).map(|b| 1u8 << b).filter(|b| fresh & b != 0) {
                if budget == 0 {
                    round_done = false;
                    break;
                }
                if let Some(msg) = request(posture, axis, module, bit) {
                    send(msg);
                }
                budget -= 1;
                *asked |= bit;
            }
        }
        match first_waiting {
            None => Round::Done,
            // The round goes on next period.
            Some(_) if !round_done => Round::Going,
            Some(module) => {
                self.since_asked += 1;
                if self.since_asked < RESEND_PERIODS {
                    return Round::Going;
                }
                if self.tries >= TRIES {
                    return Round::NoAnswer(module);
                }
                self.tries += 1;
                self.since_asked = 0;
                self.asked.iter_mut().for_each(|a| *a = 0);
                Round::Going
            }
        }
    }
}

/// The joint axis of posture role `role` while postures run on `posture_axis`: a posture's pitch
/// parameters are for the axis that holds it, its yaw ones for the gait axis.
fn physical(posture_axis: Axis, role: Axis) -> Axis {
    if posture_axis == Axis::Pitch { role } else { role.other() }
}

/// The request of `posture`'s configuration (run on `axis`) that `bit` stands for, to `module`.
fn request(posture: &Posture, axis: Axis, module: ModuleId, bit: u8) -> Option<Message> {
    let (axis, param, op) = match bit {
        ACCEL_BIT => {
            let m = posture.moves().iter().find(|m| m.module == module)?;
            (axis, param::ACCEL_LIMIT, ParamOp::Write(m.accel))
        }
        SPEED_BIT => (axis, param::SPEED_LIMIT, ParamOp::Read),
        _ => {
            let &(role, id, value) = posture.params().get(usize::try_from(bit.trailing_zeros()).ok()?)?;
            (physical(axis, role), id, ParamOp::Write(value))
        }
    };
    Some(Message::ParamRequest(ParamRequest { dest: Destination::Module(module), axis, param, op }))
}
