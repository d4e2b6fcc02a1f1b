//! The brain's state machine.

use heapless::{Deque, Vec};
use snake_protocol::units::Fixed16;
use snake_protocol::{
    Axis, AxisMask, ClassicFrame, Command, Destination, FaultSet, Heartbeat, Message, Mode, ModuleId,
    NodeCommand, NodeState, Setpoint, Source, Sync,
};

use crate::serpenoid::Serpenoid;

/// Most joint modules a brain drives (a 63-module robot).
pub const MAX_JOINTS: usize = 62;
/// Control periods between the brain's heartbeats (10 Hz at a 100 Hz control rate).
const HEARTBEAT_PERIODS: u32 = 10;
/// Frames the brain can hold for sending: a full period of setpoints and more.
const TX_QUEUE: usize = 80;

/// How the brain runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrainConfig {
    /// Modules in the robot; modules 1..N-1 carry joints.
    pub modules: u8,
    /// The gait.
    pub gait: Serpenoid,
    /// Periods of silence (no joint state) after which a node counts as lost.
    pub lost_after: u32,
}

/// What the brain knows of one joint module.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointView {
    /// Last yaw angle reported, rad.
    pub yaw: f32,
    /// Last pitch angle reported, rad.
    pub pitch: f32,
    /// Latched faults of yaw and pitch.
    pub faults: [FaultSet; 2],
    /// Node state from its last heartbeat.
    pub state: Option<NodeState>,
    /// Periods since its last joint state.
    pub silent: u32,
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
}

/// The brain node.
#[derive(Debug)]
pub struct Brain {
    config: BrainConfig,
    joints: Vec<JointView, MAX_JOINTS>,
    period: u32,
    observed: Observed,
    tx: Deque<ClassicFrame, TX_QUEUE>,
}

impl Brain {
    /// A brain for `config`; the robot's joint modules are 1..modules-1 (clamped to [`MAX_JOINTS`]).
    pub fn new(config: BrainConfig) -> Self {
        let n = usize::from(config.modules.saturating_sub(1)).min(MAX_JOINTS);
        let mut joints = Vec::new();
        for _ in 0..n {
            // Capacity is MAX_JOINTS and n is at most that.
            let _ = joints.push(JointView::default());
        }
        Self { config, joints, period: 0, observed: Observed::default(), tx: Deque::new() }
    }

    /// What the brain knows of each joint module, module 1 first.
    pub fn joints(&self) -> &[JointView] {
        &self.joints
    }

    /// What went wrong so far.
    pub fn observed(&self) -> Observed {
        self.observed
    }

    /// Handles one robot-bus frame.
    pub fn on_frame(&mut self, frame: &ClassicFrame) {
        let Ok(msg) = Message::decode(frame.id().raw(), frame.data()) else {
            self.observed.undecodable = self.observed.undecodable.saturating_add(1);
            return;
        };
        match msg {
            Message::JointState(s) => {
                if let Some(v) = self.view(s.source) {
                    match s.axis {
                        Axis::Yaw => v.yaw = s.angle.to_si(),
                        Axis::Pitch => v.pitch = s.angle.to_si(),
                    }
                    if let Some(f) = v.faults.get_mut(s.axis.index()) {
                        *f = s.faults;
                    }
                    v.silent = 0;
                }
            }
            Message::Fault(f) => {
                self.observed.fault_reports = self.observed.fault_reports.saturating_add(1);
                if let Some(slot) = self.view(f.source).and_then(|v| v.faults.get_mut(f.axis.index())) {
                    *slot = f.faults;
                }
            }
            Message::Heartbeat(h) => {
                if let Source::Module(m) = h.source
                    && let Some(v) = self.view(m)
                {
                    v.state = Some(h.state);
                }
            }
            _ => {}
        }
    }

    fn view(&mut self, module: ModuleId) -> Option<&mut JointView> {
        self.joints.get_mut(usize::from(module.get()).checked_sub(1)?)
    }

    /// Starts a control period at `t` seconds: queues the Sync and the gait's setpoints. The first
    /// period first clears faults everywhere and puts every pitch joint in Position mode at 0.
    pub fn on_period(&mut self, t: f32) {
        if self.period == 0 {
            self.send(Message::NodeCommand(NodeCommand {
                dest: Destination::All,
                command: Command::ClearFaults(AxisMask::BOTH),
            }));
            for m in self.modules() {
                self.send(position(m, Axis::Pitch, 0.0));
            }
        }
        self.send(Message::Sync(Sync { counter: self.period as u8 }));
        if self.period.is_multiple_of(HEARTBEAT_PERIODS) {
            self.heartbeat();
        }
        for (j, m) in self.modules().enumerate() {
            let target = self.config.gait.angle(j, t);
            self.send(position(m, Axis::Yaw, target));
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
        self.period = self.period.wrapping_add(1);
    }

    fn modules(&self) -> impl Iterator<Item = ModuleId> + use<> {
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
            rejected: saturate(self.observed.undecodable),
            bus_errors: saturate(self.observed.tx_dropped),
        }));
    }

    /// The next frame to send.
    #[must_use]
    pub fn poll_transmit(&mut self) -> Option<ClassicFrame> {
        self.tx.pop_front()
    }

    fn send(&mut self, msg: Message) {
        if self.tx.push_back(msg.encode()).is_err() {
            self.observed.tx_dropped = self.observed.tx_dropped.saturating_add(1);
        }
    }
}

/// A Position-mode setpoint; the target is within ±3.27 rad by the gait's own limits, and a larger
/// one saturates (the joint then refuses it as out of range, and counts it).
fn position(module: ModuleId, axis: Axis, target: f32) -> Message {
    Message::Setpoint(Setpoint {
        dest: Destination::Module(module),
        axis,
        mode: Mode::Position,
        position: Fixed16::saturating_from_si(target).value,
        speed: Fixed16::ZERO,
        torque: Fixed16::ZERO,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brain() -> Brain {
        let gait = Serpenoid { amplitude: 0.5, omega: 2.0, phase_lag: 1.0, offset: 0.0 };
        Brain::new(BrainConfig { modules: 5, gait, lost_after: 3 })
    }

    fn drain(b: &mut Brain) -> std::vec::Vec<Message> {
        std::iter::from_fn(|| b.poll_transmit())
            .map(|f| Message::decode(f.id().raw(), f.data()).unwrap())
            .collect()
    }

    #[test]
    fn each_period_is_a_sync_then_the_yaw_setpoints() {
        let mut b = brain();
        b.on_period(0.0);
        let first = drain(&mut b);
        assert!(matches!(first[0], Message::NodeCommand(_)));
        assert!(matches!(
            first[6],
            Message::Heartbeat(Heartbeat { source: Source::Brain, state: NodeState::Boot, .. })
        ));
        assert_eq!(first.len(), 1 + 4 + 1 + 1 + 4);
        b.on_period(0.25);
        let msgs = drain(&mut b);
        assert_eq!(msgs.len(), 1 + 4, "no heartbeat until the tenth period");
        assert!(matches!(msgs[0], Message::Sync(Sync { counter: 1 })));
        for (j, m) in msgs[1..].iter().enumerate() {
            let Message::Setpoint(s) = m else { panic!("{m:?}") };
            assert_eq!((s.axis, s.mode), (Axis::Yaw, Mode::Position));
            let expected = 0.5 * (2.0f32 * 0.25 - j as f32).sin();
            assert!((s.position.to_si() - expected).abs() < 2e-3, "joint {j}: {:?}", s.position);
        }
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
