//! A decoded message's values by signal name, as the [`layout`](crate::layout) table (and so the DBC
//! database) names them: what `snake decode --json` prints.

use crate::auth::AuthOp;
use crate::fault::{Fault, FaultSet, Limit, LimitSet};
use crate::id::{CanId, Function};
use crate::layout::{FrameName, Layout};
use crate::message::{Command, Message, ParamOp};
use crate::transfer::TransferControl;
use crate::units::{Fixed16, Roll, Unit};

/// One signal's physical value: SI units for quantities, the wire code for enumerations and flags.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignalValue {
    /// The signal's name in the layout table.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
}

/// The signals of one message (a joint state has the most: 16).
pub type Signals = heapless::Vec<SignalValue, 16>;

struct Out(Signals);

impl Out {
    fn put(&mut self, name: &'static str, value: impl Into<f64>) -> &mut Self {
        // Capacity is the largest layout's signal count; the layout tests check every message.
        let _ = self.0.push(SignalValue { name, value: value.into() });
        self
    }

    /// In f64 from the count, so that a value prints as the decimal the DBC's scale gives.
    fn fixed<U: Unit>(&mut self, name: &'static str, v: Fixed16<U>) -> &mut Self {
        self.put(name, f64::from(v.raw()) / f64::from(U::PER_UNIT_16))
    }

    fn faults(&mut self, faults: FaultSet) -> &mut Self {
        for f in Fault::ALL {
            self.put(f.name(), u8::from(faults.contains(f)));
        }
        self
    }

    fn limits(&mut self, limits: LimitSet) -> &mut Self {
        for l in Limit::ALL {
            self.put(l.name(), u8::from(limits.contains(l)));
        }
        self
    }
}

impl Message {
    /// Its identifier's name in the layout table and the DBC (`JointStateYaw_M3`).
    pub fn frame_name(&self) -> Option<FrameName> {
        self.encode().id().frame_name()
    }

    /// Every signal the frame of this message holds, in layout order, from the message's typed
    /// fields (not from its bytes: the tests compare the two).
    pub fn signals(&self) -> Signals {
        let mut o = Out(Signals::new());
        match self {
            Message::EStop(m) => {
                o.put("cause", m.cause as u8);
            }
            Message::Fault(m) => {
                o.put("axis", m.axis as u8).faults(m.faults);
            }
            Message::Sync(m) => {
                o.put("counter", m.counter);
            }
            Message::GroupTorque(m) => {
                for (name, t) in ["torque_0", "torque_1", "torque_2", "torque_3"].into_iter().zip(m.torques) {
                    // No command is the raw value the layout names NoCommand.
                    o.fixed(name, t.unwrap_or(Fixed16::MIN));
                }
            }
            Message::NodeCommand(m) => {
                match m.command {
                    Command::Stop(a) => o.put("command", 1).put("stop_axes", a.bits()),
                    Command::ClearFaults(a) => o.put("command", 2).put("clear_axes", a.bits()),
                    Command::SetGaitAxis(axis) => o.put("command", 3).put("gait_axis", axis as u8),
                    Command::LoadDefaults(a) => o.put("command", 4).put("defaults_axes", a.bits()),
                };
            }
            Message::Setpoint(m) => {
                o.put("axis", m.axis as u8).put("mode", m.mode as u8);
                o.fixed("position", m.position).fixed("speed", m.speed).fixed("torque", m.torque);
            }
            Message::JointState(m) => {
                o.fixed("angle", m.angle).fixed("speed", m.speed).fixed("torque", m.torque);
                o.faults(m.faults).limits(m.limits);
            }
            Message::BodyState(m) => {
                o.fixed("lateral", m.lateral).fixed("vx", m.vx).fixed("vy", m.vy);
                o.put("contact", u8::from(m.contact)).put(
                    "roll",
                    f64::from(m.roll.raw()) * core::f64::consts::TAU / f64::from(Roll::PER_TURN),
                );
            }
            Message::Heartbeat(m) => {
                let [yaw, pitch] = m.modes;
                o.put("state", m.state as u8).put("yaw_mode", yaw as u8).put("pitch_mode", pitch as u8);
                o.put("uptime", m.uptime_s).put("rejected", m.rejected).put("bus_errors", m.bus_errors);
            }
            Message::ParamRequest(m) => {
                let write = matches!(m.op, ParamOp::Write(_));
                o.put("op", u8::from(write)).put("axis", m.axis as u8).put("param", m.param.0);
                if let ParamOp::Write(v) = m.op {
                    o.put("value", v);
                }
            }
            Message::ParamResponse(m) => {
                o.put("op", u8::from(m.write)).put("status", m.status as u8).put("axis", m.axis as u8);
                o.put("param", m.param.0).put("value", m.value);
            }
            Message::TransferControl(m) => {
                match *m {
                    TransferControl::Start { session, kind, len, .. } => {
                        o.put("op", 0).put("session", session).put("kind", kind as u8).put("len", len)
                    }
                    TransferControl::End { session, crc, .. } => {
                        o.put("op", 1).put("session", session).put("crc", crc)
                    }
                    TransferControl::Abort { session, .. } => o.put("op", 2).put("session", session),
                };
            }
            Message::TransferData(m) => {
                o.put("seq", m.seq);
                let names = ["byte_1", "byte_2", "byte_3", "byte_4", "byte_5", "byte_6", "byte_7"];
                for (name, b) in names.into_iter().zip(m.bytes()) {
                    o.put(name, *b);
                }
            }
            Message::TransferAck(m) => {
                o.put("session", m.session).put("status", m.status as u8).put("received", m.received);
            }
            Message::Auth(m) => {
                let six = |b: [u8; 6]| {
                    let [a, b, c, d, e, f] = b;
                    u64::from_le_bytes([a, b, c, d, e, f, 0, 0]) as f64
                };
                match m.op {
                    AuthOp::Request => o.put("op", 0),
                    AuthOp::Challenge { nonce } => o.put("op", 1).put("nonce", six(nonce)),
                    AuthOp::Open { seconds, tag } => {
                        o.put("op", 2).put("open_seconds", seconds).put("tag", six(tag))
                    }
                    AuthOp::Status { status, seconds } => {
                        o.put("op", 3).put("status", status as u8).put("status_seconds", seconds)
                    }
                    AuthOp::Close => o.put("op", 4),
                };
            }
        }
        o.0
    }
}

impl CanId {
    /// The name of this identifier's frames in the layout table and the DBC, if it is a robot-bus
    /// identifier.
    pub fn frame_name(self) -> Option<FrameName> {
        let layout = Layout::of(Function::from_code(self.function_code()).ok()?)?;
        Some(layout.frame_name(self.node()))
    }
}
