//! Tests over the brain and the firmware around it: the policy gait source driven by bus frames,
//! the axes' roles, faulted joints; and what the unit tests share.

mod chain;
mod faults;
mod policy_gait;
mod roles;

use snake_joint::Session;
use snake_protocol::auth::{Auth, RobotSecret};
use snake_protocol::{
    Axis, Destination, Message, ModuleId, ParamOp, ParamRequest, ParamResponse, ParamStatus,
};

use crate::{Brain, BrainConfig, Serpenoid};

/// The tests' brain configuration for `modules` modules: a quick serpenoid, no steering, the
/// development key and secret.
pub(crate) fn config(modules: u8) -> BrainConfig {
    BrainConfig {
        modules,
        discover: false,
        // 0.5 rad, 2 rad/s and 1 rad of lag: `0.5 sin(2 t - j)`.
        gait: Serpenoid {
            amplitude_deg: 0.5f32.to_degrees(),
            frequency_hz: 2.0 / core::f32::consts::TAU,
            phase_lag_deg: 1.0f32.to_degrees(),
            offset_deg: 0.0,
        },
        lost_after: 3,
        steering: None,
        policy_key: snake_policy::PolicyKey::DEVELOPMENT,
        robot_secret: RobotSecret::DEVELOPMENT,
        body: crate::BodyGeometry::default(),
    }
}

/// What the brain queued to send, decoded.
pub(crate) fn drain(b: &mut Brain) -> Vec<Message> {
    std::iter::from_fn(|| b.poll_transmit())
        .map(|f| Message::decode(f.id().raw(), f.data()).unwrap())
        .collect()
}

/// The modules `msgs` send an `axis` setpoint to, in order.
pub(crate) fn setpoint_modules(msgs: &[Message], axis: Axis) -> Vec<u8> {
    msgs.iter()
        .filter_map(|m| match m {
            Message::Setpoint(s) if s.axis == axis => match s.dest {
                Destination::Module(m) => Some(m.get()),
                Destination::All => None,
            },
            _ => None,
        })
        .collect()
}

/// A joint's Ok answer to `r`: the value written, or `read` for a read; `None` for a request to
/// all.
pub(crate) fn ok_answer(r: &ParamRequest, read: f32) -> Option<ParamResponse> {
    let Destination::Module(source) = r.dest else { return None };
    let (write, value) = match r.op {
        ParamOp::Write(v) => (true, v),
        ParamOp::Read => (false, read),
    };
    Some(ParamResponse { source, axis: r.axis, param: r.param, write, status: ParamStatus::Ok, value })
}

/// The joint nodes' configuration sessions, with the development secret, as the nodes keep them.
pub(crate) struct Nodes {
    sessions: Vec<Session>,
    tick: u32,
}

impl Nodes {
    pub(crate) fn new(joints: usize) -> Self {
        let sessions = (1..=joints as u8)
            .map(|m| {
                let id = ModuleId::new(m).unwrap();
                Session::new(id, RobotSecret::DEVELOPMENT.module(id), 1)
            })
            .collect();
        Self { sessions, tick: 0 }
    }

    /// Answers `msgs` as the nodes would, within the period (a node answers in a tick): parameter
    /// requests (Ok, `read` for reads) and session handshakes, until the brain has nothing more to
    /// say. Returns what the brain sent meanwhile.
    pub(crate) fn answer(&mut self, b: &mut Brain, msgs: &[Message], read: f32) -> Vec<Message> {
        let mut more = Vec::new();
        let mut pending: Vec<Message> = msgs.to_vec();
        while !pending.is_empty() {
            self.tick += 1;
            for m in &pending {
                let reply = match m {
                    Message::ParamRequest(r) => ok_answer(r, read).map(Message::ParamResponse),
                    Message::Auth(a) => self
                        .sessions
                        .get_mut(a.module.index())
                        .and_then(|s| s.on_auth(a.op, self.tick, 0.01))
                        .map(|op| Message::Auth(Auth { module: a.module, op })),
                    _ => None,
                };
                if let Some(reply) = reply {
                    b.on_frame(&reply.encode());
                }
            }
            pending = drain(b);
            more.extend(pending.iter().copied());
        }
        more
    }
}
