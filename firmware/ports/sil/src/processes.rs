//! The node processes of a SocketCAN run: every joint node and the brain, killed when dropped.
//!
//! A crash on SocketCAN is what it is on a robot: the node's process is killed (its module's
//! joints get no torque, its heartbeat stops), and a restart is a fresh process, a fresh boot.
//! [`CrashSchedule`] does both at the simulated times of [`Crash`]es.

use std::io;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};

use crate::faulty::FaultArgs;
use crate::lockstep::Crash;

/// Running `joint-node` and `brain-node` processes.
#[derive(Debug)]
pub struct NodeProcesses {
    /// Module `m`'s joint node at `m - 1`; `None` while it is killed.
    joints: Vec<Option<Child>>,
    brain: Child,
    joint_node: PathBuf,
    /// A joint node's arguments but its id.
    joint_args: Vec<String>,
}

/// What the node processes are told beyond their buses and rates.
#[derive(Clone, Debug, Default)]
pub struct NodeArgs {
    /// Faults each node injects into what it sends on the robot bus (its own seed: the fault seed
    /// and its node id).
    pub faults: FaultArgs,
    /// Further `brain-node` arguments (`--posture NAME`, `--policy FILE`).
    pub brain: Vec<String>,
    /// Further `joint-node` arguments (`--watchdog S`).
    pub joint: Vec<String>,
}

impl From<FaultArgs> for NodeArgs {
    fn from(faults: FaultArgs) -> Self {
        Self { faults, ..Self::default() }
    }
}

impl NodeProcesses {
    /// Starts `joint_node` for modules 1..`modules` and `brain_node`, on `bus` and `plant`, with the
    /// joints ticking every `dt` seconds and the brain at `hz`, given `args`.
    pub fn start(
        joint_node: &Path,
        brain_node: &Path,
        modules: usize,
        (bus, plant): (&str, &str),
        dt: f32,
        hz: u32,
        args: &NodeArgs,
    ) -> io::Result<Self> {
        let faults = args.faults.to_args();
        let joint_args: Vec<String> = ["--bus", bus, "--plant", plant, "--dt", &dt.to_string()]
            .map(String::from)
            .into_iter()
            .chain(faults.iter().cloned())
            .chain(args.joint.iter().cloned())
            .collect();
        let joints = (1..modules)
            .map(|m| spawn_joint(joint_node, &joint_args, m).map(Some))
            .collect::<io::Result<_>>()?;
        let brain = ["--modules", &modules.to_string(), "--bus", bus, "--hz", &hz.to_string()];
        let brain = Command::new(brain_node).args(brain).args(&faults).args(&args.brain).spawn()?;
        Ok(Self { joints, brain, joint_node: joint_node.to_path_buf(), joint_args })
    }

    /// The brain process's id (to stall it with `kill -STOP`, as a loaded machine would).
    pub fn brain_pid(&self) -> u32 {
        self.brain.id()
    }

    /// Kills module `module`'s joint node (`kill -9`: no goodbye on the bus); one already killed,
    /// or a module without a joint, is left as it is.
    pub fn kill_joint(&mut self, module: usize) -> io::Result<()> {
        let Some(mut child) = self.joints.get_mut(module.wrapping_sub(1)).and_then(Option::take) else {
            return Ok(());
        };
        // One that exited already cannot be killed, and must still be reaped.
        let killed = child.kill();
        child.wait()?;
        killed
    }

    /// Starts module `module`'s joint node again, a fresh boot, if it was killed.
    pub fn restart_joint(&mut self, module: usize) -> io::Result<()> {
        if matches!(self.joints.get(module.wrapping_sub(1)), Some(None)) {
            self.joints[module - 1] = Some(spawn_joint(&self.joint_node, &self.joint_args, module)?);
        }
        Ok(())
    }
}

fn spawn_joint(joint_node: &Path, args: &[String], module: usize) -> io::Result<Child> {
    Command::new(joint_node).args(["--id", &module.to_string()]).args(args).spawn()
}

impl Drop for NodeProcesses {
    fn drop(&mut self) {
        for child in self.joints.iter_mut().flatten().chain([&mut self.brain]) {
            // Already gone is fine: the point is that none outlives the run.
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Crashes carried out on node processes as simulated time passes them.
#[derive(Debug)]
pub struct CrashSchedule {
    /// Each crash, and whether its kill and its restart are done.
    crashes: Vec<(Crash, bool, bool)>,
}

/// What a [`CrashSchedule`] does to a module's node process.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeAction {
    /// Kill it (`kill -9`).
    Kill(u8),
    /// Start a fresh one.
    Restart(u8),
}

impl CrashSchedule {
    /// The schedule of `crashes`.
    pub fn new(crashes: &[Crash]) -> Self {
        Self { crashes: crashes.iter().map(|c| (*c, false, false)).collect() }
    }

    /// Kills and restarts the nodes whose times `t` (simulated, s) has reached.
    pub fn at(&mut self, t: f64, nodes: &mut NodeProcesses) -> io::Result<()> {
        for action in self.due(t) {
            match action {
                NodeAction::Kill(module) => nodes.kill_joint(module.into())?,
                NodeAction::Restart(module) => nodes.restart_joint(module.into())?,
            }
        }
        Ok(())
    }

    /// The actions `t` has reached and not yet taken, each once, a kill before its restart (a
    /// step long enough to pass both does both).
    pub fn due(&mut self, t: f64) -> Vec<NodeAction> {
        let mut due = Vec::new();
        for (crash, killed, restarted) in &mut self.crashes {
            if !*killed && t >= crash.at_s {
                due.push(NodeAction::Kill(crash.module));
                *killed = true;
            }
            if *killed && !*restarted && crash.restart_s.is_some_and(|r| t >= r) {
                due.push(NodeAction::Restart(crash.module));
                *restarted = true;
            }
        }
        due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_crash_kills_once_then_restarts_once_at_its_times() {
        let mut schedule = CrashSchedule::new(&[
            Crash { module: 4, at_s: 3.0, restart_s: Some(6.0) },
            Crash { module: 2, at_s: 5.0, restart_s: None },
        ]);
        assert_eq!(schedule.due(2.999), []);
        assert_eq!(schedule.due(3.0), [NodeAction::Kill(4)]);
        assert_eq!(schedule.due(4.0), []);
        assert_eq!(schedule.due(5.5), [NodeAction::Kill(2)]);
        assert_eq!(schedule.due(6.0), [NodeAction::Restart(4)]);
        // Module 2 never comes back, and nothing is done twice.
        assert_eq!(schedule.due(100.0), []);
    }

    #[test]
    fn a_step_past_both_times_kills_before_it_restarts() {
        let mut schedule = CrashSchedule::new(&[Crash { module: 3, at_s: 1.0, restart_s: Some(1.5) }]);
        assert_eq!(schedule.due(2.0), [NodeAction::Kill(3), NodeAction::Restart(3)]);
    }
}
