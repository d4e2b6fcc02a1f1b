//! The brain's side of configuration sessions (`snake_protocol::auth`, docs/security.md): the
//! frames a joint node takes only inside a session (parameter writes, `LoadDefaults`) wait here
//! until every module they address has one open, and the brain opens them by challenge-response.

use heapless::{Deque, Vec};
use snake_protocol::auth::{Auth, AuthOp, AuthStatus, RobotSecret};
use snake_protocol::{Command, Destination, Message, ModuleId, NodeCommand, ParamOp, ParamRequest};

use crate::MAX_JOINTS;

/// Session length the brain asks for, s.
const SESSION_S: u8 = 5;
/// The brain stops using a session this long before the module ends it, s: the two clocks drift
/// and a frame takes time to arrive.
const MARGIN_S: f32 = 0.5;
/// A request unanswered for this long is sent again, s.
const RETRY_S: f32 = 0.1;
/// Frames that can wait for sessions: a posture's configuration of every joint.
pub const HELD: usize = 64;

/// Where one module's session stands, as the brain sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    Closed,
    Requested { at_s: f32 },
    Open { until_s: f32 },
}

/// What the sessions did, for `Observed`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SessionCounts {
    /// Sessions a module opened.
    pub opened: u32,
    /// Answers a module refused (a bad tag, or no challenge outstanding).
    pub refused: u32,
    /// Frames dropped because too many waited for sessions.
    pub dropped: u32,
}

/// Every joint module's session, and the frames that wait for them.
#[derive(Debug)]
pub(crate) struct Sessions {
    secret: RobotSecret,
    states: Vec<State, MAX_JOINTS>,
    held: Deque<Message, HELD>,
    pub(crate) counts: SessionCounts,
}

/// Whether a joint node takes `msg` only inside a session.
pub(crate) fn gated(msg: &Message) -> bool {
    matches!(
        msg,
        Message::ParamRequest(ParamRequest { op: ParamOp::Write(_), .. })
            | Message::NodeCommand(NodeCommand { command: Command::LoadDefaults(_), .. })
    )
}

fn dest(msg: &Message) -> Destination {
    match msg {
        Message::ParamRequest(r) => r.dest,
        Message::NodeCommand(c) => c.dest,
        _ => Destination::All,
    }
}

impl Sessions {
    pub(crate) fn new(secret: RobotSecret, joints: usize) -> Self {
        let states = core::iter::repeat_n(State::Closed, joints.min(MAX_JOINTS)).collect();
        Self { secret, states, held: Deque::new(), counts: SessionCounts::default() }
    }

    /// Takes the chain's new joints (`joints` in all), their sessions closed.
    pub(crate) fn grow(&mut self, joints: usize) {
        while self.states.len() < joints.min(MAX_JOINTS) && self.states.push(State::Closed).is_ok() {}
    }

    /// The joint modules `msg` addresses: one, or all for node field 0.
    fn targets(&self, msg: &Message) -> impl Iterator<Item = usize> + '_ {
        let one = match dest(msg) {
            Destination::Module(m) => Some(m.index()),
            Destination::All => None,
        };
        (0..self.states.len()).filter(move |i| one.is_none_or(|o| o == *i))
    }

    fn open_for(&self, msg: &Message, now_s: f32) -> bool {
        self.targets(msg)
            .all(|i| matches!(self.states.get(i), Some(State::Open { until_s }) if now_s < *until_s))
    }

    /// Hands `msg` to `send` now if its modules' sessions are open; else holds it and asks for the
    /// sessions it waits for (through `send`).
    pub(crate) fn submit(&mut self, msg: Message, now_s: f32, send: &mut impl FnMut(Message)) {
        if self.held.is_empty() && self.open_for(&msg, now_s) {
            return send(msg);
        }
        if self.held.push_back(msg).is_err() {
            self.counts.dropped = self.counts.dropped.saturating_add(1);
        }
        self.request(now_s, send);
    }

    /// Asks every module a held frame waits for, and whose session is neither open nor asked for
    /// recently, for a challenge.
    fn request(&mut self, now_s: f32, send: &mut impl FnMut(Message)) {
        let mut wanted = [false; MAX_JOINTS];
        for msg in &self.held {
            self.targets(msg).for_each(|i| wanted.get_mut(i).into_iter().for_each(|w| *w = true));
        }
        for (i, state) in self.states.iter_mut().enumerate() {
            let due = match *state {
                State::Closed => true,
                State::Requested { at_s } => now_s - at_s >= RETRY_S,
                State::Open { until_s } => now_s >= until_s,
            };
            let Some(module) = ModuleId::at_index(i) else { continue };
            if due && wanted.get(i) == Some(&true) {
                *state = State::Requested { at_s: now_s };
                send(Message::Auth(Auth { module, op: AuthOp::Request }));
            }
        }
    }

    /// Handles a module's handshake frame.
    pub(crate) fn on_auth(&mut self, a: &Auth, now_s: f32, send: &mut impl FnMut(Message)) {
        let Some(state) = self.states.get_mut(a.module.index()) else { return };
        match a.op {
            AuthOp::Challenge { nonce } if matches!(state, State::Requested { .. }) => {
                let tag = self.secret.module(a.module).tag(a.module, &nonce, SESSION_S);
                send(Message::Auth(Auth { module: a.module, op: AuthOp::Open { seconds: SESSION_S, tag } }));
            }
            AuthOp::Status { status: AuthStatus::Opened, seconds } => {
                *state = State::Open { until_s: now_s + f32::from(seconds) - MARGIN_S };
                self.counts.opened = self.counts.opened.saturating_add(1);
                self.release(now_s, send);
            }
            AuthOp::Status { status: AuthStatus::BadTag | AuthStatus::NoChallenge, .. } => {
                *state = State::Closed;
                self.counts.refused = self.counts.refused.saturating_add(1);
            }
            // Closed, or the brain's own frames heard back.
            _ => {}
        }
    }

    /// Sends the held frames, oldest first, as far as their sessions are open: the order the
    /// planner queued them in is the order they arrive in.
    fn release(&mut self, now_s: f32, send: &mut impl FnMut(Message)) {
        while let Some(msg) = self.held.front() {
            if !self.open_for(msg, now_s) {
                break;
            }
            if let Some(msg) = self.held.pop_front() {
                send(msg);
            }
        }
    }

    /// Once per period: sends what the open sessions allow and asks again where an answer is late.
    pub(crate) fn on_period(&mut self, now_s: f32, send: &mut impl FnMut(Message)) {
        self.release(now_s, send);
        if !self.held.is_empty() {
            self.request(now_s, send);
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use snake_joint::Session;
    use snake_protocol::{AxisMask, ParamId};

    use super::*;

    const JOINTS: usize = 3;

    fn module(m: u8) -> ModuleId {
        ModuleId::new(m).unwrap()
    }

    fn write(m: u8) -> Message {
        Message::ParamRequest(ParamRequest {
            dest: Destination::Module(module(m)),
            axis: snake_protocol::Axis::Pitch,
            param: ParamId(0),
            op: ParamOp::Write(3.0),
        })
    }

    fn defaults() -> Message {
        Message::NodeCommand(NodeCommand {
            dest: Destination::All,
            command: Command::LoadDefaults(AxisMask::BOTH),
        })
    }

    /// Runs `f` with a sender that collects what the sessions send.
    fn sent(f: impl FnOnce(&mut dyn FnMut(Message))) -> std::vec::Vec<Message> {
        let mut out = std::vec::Vec::new();
        f(&mut |m| out.push(m));
        out
    }

    /// Answers every request in `msgs` as module nodes do, handing their answers to `s`.
    fn answer(
        s: &mut Sessions,
        nodes: &mut [Session],
        msgs: &[Message],
        now_s: f32,
    ) -> std::vec::Vec<Message> {
        let mut out = std::vec::Vec::new();
        for m in msgs {
            let Message::Auth(a) = m else { continue };
            let node = &mut nodes[a.module.index()];
            if let Some(op) = node.on_auth(a.op, (now_s * 1000.0) as u32, 0.001) {
                s.on_auth(&Auth { module: a.module, op }, now_s, &mut |m| out.push(m));
            }
        }
        out
    }

    fn nodes(secret: RobotSecret) -> std::vec::Vec<Session> {
        (1..=JOINTS as u8).map(|m| Session::new(module(m), secret.module(module(m)), 7)).collect()
    }

    #[test]
    fn configuration_waits_for_its_sessions_and_goes_out_in_order() {
        let mut s = Sessions::new(RobotSecret::DEVELOPMENT, JOINTS);
        let mut nodes = nodes(RobotSecret::DEVELOPMENT);
        assert!(!gated(&Message::Sync(snake_protocol::Sync { counter: 0 })));
        let first = sent(|send| {
            s.submit(write(2), 0.0, &mut |m| send(m));
            s.submit(defaults(), 0.0, &mut |m| send(m));
        });
        // Module 2 for the write, then 1 and 3 for the broadcast; nothing configured yet.
        let asked: std::vec::Vec<_> = first
            .iter()
            .filter_map(|m| match m {
                Message::Auth(Auth { module, op: AuthOp::Request }) => Some(module.get()),
                _ => None,
            })
            .collect();
        assert_eq!(asked, [2, 1, 3], "module 2 once: its request is outstanding");
        let opens = answer(&mut s, &mut nodes, &first, 0.01);
        let released = answer(&mut s, &mut nodes, &opens, 0.02);
        assert_eq!(
            released.iter().filter(|m| gated(m)).copied().collect::<std::vec::Vec<_>>(),
            [write(2), defaults()]
        );
        assert_eq!(s.counts, SessionCounts { opened: 3, refused: 0, dropped: 0 });
        // With the sessions open, configuration goes straight out; after them, it waits again.
        assert_eq!(sent(|send| s.submit(write(1), 1.0, &mut |m| send(m))), [write(1)]);
        let later = sent(|send| s.submit(write(1), 5.0, &mut |m| send(m)));
        assert!(matches!(later[..], [Message::Auth(Auth { op: AuthOp::Request, .. })]), "{later:?}");
    }

    #[test]
    fn a_brain_with_the_wrong_secret_configures_nothing() {
        let mut s = Sessions::new(RobotSecret([1; 32]), JOINTS);
        let mut nodes = nodes(RobotSecret::DEVELOPMENT);
        let first = sent(|send| s.submit(write(1), 0.0, &mut |m| send(m)));
        let opens = answer(&mut s, &mut nodes, &first, 0.01);
        let released = answer(&mut s, &mut nodes, &opens, 0.02);
        assert!(released.is_empty());
        assert_eq!(s.counts.refused, 1);
        // It asks again later, and is refused again: the write never goes out.
        let again = sent(|send| s.on_period(0.2, &mut |m| send(m)));
        assert!(matches!(again[..], [Message::Auth(Auth { op: AuthOp::Request, .. })]), "{again:?}");
    }
}
