//! Lockstep on SocketCAN: the simulator's side of a run whose joint nodes and brain are separate
//! processes (`joint-node`, `brain-node`) on real interfaces (`vcan0`, `vcan1`, or a real `can0`).
//!
//! The same lockstep as in-process: each step the simulator sends the sensor frames, waits for the
//! actuator frames of that step's sequence number until a wall-clock deadline, applies zero torque
//! for a node that missed it, and steps. Body states go out at the control rate; the brain paces
//! its periods on them, and the simulator waits for the period's output (its Sync) before the next
//! sensor frames, as the in-process run calls the brain between the two. Without that wait a
//! brain process descheduled for a few milliseconds of wall time, which at the lockstep's pace is
//! tens of simulated ones, let the joints' 30 ms command watchdog expire: they latched
//! CommandTimeout, the brain stopped commanding them, and the crawl ended where it was.
//!
//! A node that misses the deadline is taken for gone (a killed process, a module whose board is
//! off): from then on the simulator does not wait for it, applies zero torque (an unpowered
//! joint) and counts its steps as dead. Any frame it sends again, even one answering an earlier
//! step, makes it awaited again from the next step (a restarted process answers at once). Waiting the
//! deadline every step for a node that is gone made a crash cost 2 s of wall time per
//! millisecond simulated.

use std::time::{Duration, Instant};

use snake_protocol::{Function, ID_MAX, NODE_MAX};
use snake_sim::run::{sample, summarise};
use snake_sim::{Sim, SpecError};

use crate::bus::CanBus;
use crate::lockstep::{
    SilConfig, SilError, SilReport, SilStats, collect_actuators, publish_body_states, send_sensors,
};
use crate::socketcan_bus::SocketCanBus;

/// The simulator on two SocketCAN interfaces.
#[derive(Debug)]
pub struct SocketSil {
    cfg: SilConfig,
    sim: Sim,
    robot: SocketCanBus,
    plant: SocketCanBus,
    deadline: Duration,
    stats: SilStats,
    robot_bits: u64,
    /// Per joint node: taken for gone (see the module's docs).
    gone: Vec<bool>,
}

impl SocketSil {
    /// Opens `bus` (robot) and `plant`; a node that has not answered a sensor frame within
    /// `deadline` gets zero torque until it is heard again (the module's docs).
    pub fn new(cfg: SilConfig, bus: &str, plant: &str, deadline: Duration) -> Result<Self, SilError> {
        let sim = Sim::new(cfg.spec.clone()).map_err(SilError::Spec)?;
        if cfg.babbler.is_some() || !cfg.crashes.is_empty() || cfg.robot_faults.any() {
            return Err(SilError::Spec(SpecError::Invalid(
                "on SocketCAN, faults are injected by the processes themselves (kill a node, cangen a flood)"
                    .into(),
            )));
        }
        let robot = SocketCanBus::open(bus)?;
        let plant = SocketCanBus::open(plant)?;
        plant.set_filter((Function::PlantActuator as u16) << 6, ID_MAX & !u16::from(NODE_MAX))?;
        let gone = vec![false; sim.spec().joints()];
        Ok(Self { cfg, sim, robot, plant, deadline, stats: SilStats::default(), robot_bits: 0, gone })
    }

    /// Waits until the brain's heartbeat is heard and every joint node answers a sensor frame (the
    /// processes are starting), at most `patience`.
    pub fn wait_for_nodes(&mut self, patience: Duration) -> Result<(), SilError> {
        let start = Instant::now();
        let joints = self.sim.spec().joints();
        let mut brain = false;
        while start.elapsed() < patience {
            while let Some(f) = self.robot.recv(Duration::ZERO)? {
                brain |= matches!(
                    snake_protocol::Message::decode(f.id().raw(), f.data()),
                    Ok(snake_protocol::Message::Heartbeat(h)) if h.source == snake_protocol::Source::Brain
                );
            }
            if !brain {
                std::thread::sleep(Duration::from_millis(20));
                continue;
            }
            // Step numbers from the top of the range never collide with the run's.
            let probe = u64::from(u32::MAX);
            send_sensors(&mut self.sim, probe, &mut self.plant)?;
            let answers = collect_actuators(&vec![true; joints], probe, &mut self.plant, || {
                Duration::from_millis(100)
            })?;
            if answers.torques.iter().all(Option::is_some) {
                return Ok(());
            }
        }
        let who = if brain {
            "the joint nodes did not all answer"
        } else {
            "the brain was not heard (no heartbeat)"
        };
        Err(SilError::Spec(SpecError::Invalid(format!("{who} within {patience:?}"))))
    }

    /// Reads the robot bus until a frame that only the brain sends (its Sync, a setpoint, a group
    /// torque) shows that it ran the period the body states started, or the deadline passes (a
    /// brain that dropped its Sync is heard by its setpoints; one that is gone costs the deadline
    /// once a period, counted).
    fn await_brain(&mut self) -> Result<(), SilError> {
        let until = Instant::now() + self.deadline;
        loop {
            let Some(f) = self.robot.recv(until.saturating_duration_since(Instant::now()))? else {
                self.stats.brain_late += 1;
                return Ok(());
            };
            self.robot_bits += u64::from(f.bits());
            let from_brain = matches!(
                Function::from_code(f.id().function_code()),
                Ok(Function::Sync | Function::Setpoint | Function::GroupTorque)
            );
            if from_brain {
                return Ok(());
            }
        }
    }

    /// Step `k`'s actuator frames: waited for until the deadline from the nodes not taken for
    /// gone, and taken from the others if they came in meanwhile. A gone node heard again, even
    /// answering an earlier step, is waited for from the next step on.
    fn collect(&mut self, k: u64) -> Result<Vec<Option<[f32; 2]>>, SilError> {
        let until = Instant::now() + self.deadline;
        let awaited: Vec<bool> = self.gone.iter().map(|g| !g).collect();
        let answers = collect_actuators(&awaited, k, &mut self.plant, || {
            until.saturating_duration_since(Instant::now())
        })?;
        let replies = answers.torques.iter().zip(&answers.heard);
        for (((answer, heard), gone), awaited) in replies.zip(&mut self.gone).zip(awaited) {
            match (answer.is_some(), awaited) {
                (true, _) => {}
                (false, true) => self.stats.late += 1,
                (false, false) => self.stats.dead += 1,
            }
            *gone = !heard;
        }
        Ok(answers.torques)
    }

    /// Runs for `seconds` of simulated time.
    pub fn run(&mut self, seconds: f64, progress: impl FnMut(f64)) -> Result<SilReport, SilError> {
        self.run_with(seconds, progress, |_| {})
    }

    /// [`Self::run`], handing the simulator to `each_step` after every physics step: the nodes are
    /// other processes, so what a run measures beyond the report comes from the simulator alone
    /// (`posture::sim_sample`).
    pub fn run_with(
        &mut self,
        seconds: f64,
        mut progress: impl FnMut(f64),
        mut each_step: impl FnMut(&Sim),
    ) -> Result<SilReport, SilError> {
        let dt = f64::from(self.sim.dt());
        let steps = (seconds / dt).round() as u64;
        let per_period = ((1.0 / (f64::from(self.cfg.control_hz.max(1)) * dt)).round() as u64).max(1);
        let every = ((0.02 / dt).round() as u64).max(1);
        let start = self.sim.centre_of_mass();
        let mut samples = vec![sample(&self.sim)];
        for k in 0..steps {
            if k.is_multiple_of(per_period) {
                publish_body_states(&self.sim, &mut self.robot)?;
                self.await_brain()?;
            }
            send_sensors(&mut self.sim, k, &mut self.plant)?;
            let answers = self.collect(k)?;
            let torques: Vec<[f32; 2]> = answers.into_iter().map(|t| t.unwrap_or([0.0; 2])).collect();
            self.stats.observe(&self.sim, &torques);
            self.sim.step(&torques);
            each_step(&self.sim);
            // The robot-bus traffic the simulator's socket sees: everything but its own frames.
            while let Some(f) = self.robot.recv(Duration::ZERO)? {
                self.robot_bits += u64::from(f.bits());
            }
            if (k + 1) % every == 0 {
                samples.push(sample(&self.sim));
            }
            if (k + 1) % 500 == 0 {
                progress((k + 1) as f64 / steps as f64);
            }
        }
        let elapsed = self.sim.time().max(1e-9);
        Ok(SilReport {
            summary: summarise(&self.sim, start),
            stats: self.stats,
            robot: Default::default(),
            robot_load: self.robot_bits as f64 / f64::from(self.cfg.robot_bitrate) / elapsed,
            plant: Default::default(),
            samples,
        })
    }
}
