//! The ports' loops: they only move frames between the buses and the sans-IO firmware.

use std::time::Duration;

use snake_brain::Brain;
use snake_joint::{Node, Sensor};
use snake_policy::{BlobError, MAX_WEIGHTS, Policy};
use snake_protocol::plant::{ActuatorFrame, JointSensor, PlantMessage, SensorFrame};
use snake_protocol::units::Fixed32;
use snake_protocol::{Message, ModuleId};

use crate::bus::{BusError, CanBus};
use crate::frame::BusFrame;

/// One control tick of `node` on a plant-link sensor frame, and the actuator frame that answers it
/// (its sequence number echoed, the torques in the link's 32-bit fields).
pub fn actuate(node: &mut Node, s: &SensorFrame) -> ActuatorFrame {
    let reading = |j: JointSensor| Sensor {
        angle: j.angle.to_si(),
        speed: j.speed.to_si(),
        current: j.current.to_si(),
    };
    // The torque limit is at most 10 N m (its parameter range), far inside the field.
    let torques = node.tick(s.joints.map(|j| j.map(reading))).map(|t| Fixed32::saturating_from_si(t).value);
    ActuatorFrame { module: node.id(), seq: s.seq, torques }
}
/// What a runner could not hand to its firmware.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PortCounters {
    /// Error frames and bus-off reports.
    pub bus_errors: u64,
    /// Frames of the wrong kind or that do not decode on this bus.
    pub foreign: u64,
}

/// A joint node between the robot bus and its plant link.
#[derive(Debug)]
pub struct JointRunner<R, P> {
    /// The firmware.
    pub node: Node,
    robot: R,
    plant: P,
    counters: PortCounters,
}

impl<R: CanBus, P: CanBus> JointRunner<R, P> {
    /// A runner for `node` on the two buses.
    pub fn new(node: Node, robot: R, plant: P) -> Self {
        Self { node, robot, plant, counters: PortCounters::default() }
    }

    /// What the runner could not deliver.
    pub fn counters(&self) -> PortCounters {
        self.counters
    }

    /// The two ports, for a node that crashed and lost its receive buffers.
    pub fn ports_mut(&mut self) -> (&mut R, &mut P) {
        (&mut self.robot, &mut self.plant)
    }

    /// Hands the firmware every sensor frame arriving within `timeout` of the last, each preceded
    /// by the robot-bus frames waiting by then (commands act on the tick they precede), and answers
    /// each sensor frame with its actuator frame; returns the frames handled.
    pub fn pump(&mut self, timeout: Duration) -> Result<usize, BusError> {
        let mut handled = 0;
        loop {
            while let Some(frame) = self.recv_robot(Duration::ZERO)? {
                match frame {
                    BusFrame::Classic(f) => self.node.on_frame(&f),
                    BusFrame::Fd(_) => self.counters.foreign += 1,
                }
                handled += 1;
            }
            let frame = match self.plant.recv(timeout) {
                Ok(Some(f)) => f,
                Ok(None) => break,
                Err(BusError::ErrorFrame) => {
                    self.counters.bus_errors += 1;
                    continue;
                }
                Err(e) => return Err(e),
            };
            handled += 1;
            match PlantMessage::decode(frame.id().raw(), frame.data()) {
                Ok(PlantMessage::Sensor(s)) if s.module == self.node.id() => {
                    let out = actuate(&mut self.node, &s);
                    self.plant.send(&BusFrame::Fd(PlantMessage::Actuator(out).encode()))?;
                }
                // Other modules' sensor frames and actuator frames are not for this node.
                Ok(_) => {}
                Err(_) => self.counters.foreign += 1,
            }
            self.flush()?;
        }
        self.flush()?;
        Ok(handled)
    }

    fn recv_robot(&mut self, timeout: Duration) -> Result<Option<BusFrame>, BusError> {
        loop {
            match self.robot.recv(timeout) {
                Err(BusError::ErrorFrame) => self.counters.bus_errors += 1,
                other => return other,
            }
        }
    }

    fn flush(&mut self) -> Result<(), BusError> {
        while let Some(f) = self.node.poll_transmit() {
            self.robot.send(&BusFrame::Classic(f))?;
        }
        Ok(())
    }
}

/// The brain on the robot bus, with the policy it runs, if any.
#[derive(Debug)]
pub struct BrainRunner<R> {
    /// The firmware.
    pub brain: Brain,
    policy: Option<Policy<'static>>,
    robot: R,
    counters: PortCounters,
}

/// A weight store for the life of the process, as a brain's RAM is for the life of the MCU (one
/// per loaded policy: `snake_policy::MAX_WEIGHTS` entries).
fn store() -> &'static mut [i16] {
    Box::leak(vec![0; MAX_WEIGHTS].into_boxed_slice())
}

impl<R: CanBus> BrainRunner<R> {
    /// A runner for `brain` on `robot`, on the brain's serpenoid until a policy is loaded.
    pub fn new(brain: Brain, robot: R) -> Self {
        Self { brain, policy: None, robot, counters: PortCounters::default() }
    }

    /// Loads `blob` (the brain checks it and counts a refusal), as a brain loads one from flash.
    pub fn load_policy(&mut self, blob: &[u8]) -> Result<(), BlobError> {
        self.policy = Some(self.brain.load_policy(blob, store())?);
        Ok(())
    }

    /// Whether the brain runs a policy.
    pub fn has_policy(&self) -> bool {
        self.policy.is_some()
    }

    /// What the runner could not deliver.
    pub fn counters(&self) -> PortCounters {
        self.counters
    }

    /// Hands the brain every frame arriving within `timeout`; returns how many.
    pub fn pump(&mut self, timeout: Duration) -> Result<usize, BusError> {
        let mut handled = 0;
        loop {
            match self.robot.recv(timeout) {
                Ok(Some(BusFrame::Classic(f))) => self.brain.on_frame(&f),
                Ok(Some(BusFrame::Fd(_))) => self.counters.foreign += 1,
                Ok(None) => return Ok(handled),
                Err(BusError::ErrorFrame) => self.counters.bus_errors += 1,
                Err(e) => return Err(e),
            }
            handled += 1;
        }
    }

    /// Hands the brain the frames arriving within `timeout` until the estimator's body state of the
    /// last module (the estimator sends them head to tail, so that one completes a control
    /// period's inputs on a robot paced by its state feed); returns whether that frame came.
    pub fn pump_until_period(&mut self, timeout: Duration) -> Result<bool, BusError> {
        let tail = ModuleId::at_index(self.brain.joints().len());
        loop {
            match self.robot.recv(timeout) {
                Ok(Some(BusFrame::Classic(f))) => {
                    self.brain.on_frame(&f);
                    let last_body_state = matches!(
                        Message::decode(f.id().raw(), f.data()),
                        Ok(Message::BodyState(b)) if Some(b.module) == tail
                    );
                    if last_body_state {
                        return Ok(true);
                    }
                }
                Ok(Some(BusFrame::Fd(_))) => self.counters.foreign += 1,
                Ok(None) => return Ok(false),
                Err(BusError::ErrorFrame) => self.counters.bus_errors += 1,
                Err(e) => return Err(e),
            }
        }
    }

    /// Sends the brain's heartbeat (a process waiting for its first period says it is there).
    pub fn heartbeat(&mut self) -> Result<(), BusError> {
        self.brain.heartbeat();
        self.flush()
    }

    fn flush(&mut self) -> Result<(), BusError> {
        while let Some(f) = self.brain.poll_transmit() {
            self.robot.send(&BusFrame::Classic(f))?;
        }
        Ok(())
    }

    /// Starts a control period at `t` seconds and sends what the brain queued. A blob that arrived
    /// over the bus replaces the policy if the brain accepts it; a refused one leaves the running
    /// policy (the brain counts the refusal).
    pub fn period(&mut self, t: f32) -> Result<(), BusError> {
        if self.brain.policy_received()
            && let Some(Ok(policy)) = self.brain.load_received(store())
        {
            self.policy = Some(policy);
        }
        self.brain.on_period_with(t, self.policy.as_ref());
        self.flush()
    }
}
