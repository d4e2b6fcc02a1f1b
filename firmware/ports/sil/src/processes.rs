//! The node processes of a SocketCAN run: every joint node and the brain, killed when dropped.

use std::io;
use std::path::Path;
use std::process::{Child, Command};

use crate::faulty::FaultArgs;

/// Running `joint-node` and `brain-node` processes.
#[derive(Debug)]
pub struct NodeProcesses(Vec<Child>);

/// What the node processes are told beyond their buses and rates.
#[derive(Clone, Debug, Default)]
pub struct NodeArgs {
    /// Faults each node injects into what it sends on the robot bus (its own seed: the fault seed
    /// and its node id).
    pub faults: FaultArgs,
    /// Further `brain-node` arguments (`--posture NAME`).
    pub brain: Vec<String>,
}

impl From<FaultArgs> for NodeArgs {
    fn from(faults: FaultArgs) -> Self {
        Self { faults, brain: Vec::new() }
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
        let mut nodes = Self(Vec::new());
        for m in 1..modules {
            let joint = ["--id", &m.to_string(), "--bus", bus, "--plant", plant, "--dt", &dt.to_string()];
            nodes.0.push(Command::new(joint_node).args(joint).args(&faults).spawn()?);
        }
        let brain = ["--modules", &modules.to_string(), "--bus", bus, "--hz", &hz.to_string()];
        nodes.0.push(Command::new(brain_node).args(brain).args(&faults).args(&args.brain).spawn()?);
        Ok(nodes)
    }

    /// The brain process's id (to stall it with `kill -STOP`, as a loaded machine would).
    pub fn brain_pid(&self) -> Option<u32> {
        self.0.last().map(Child::id)
    }
}

impl Drop for NodeProcesses {
    fn drop(&mut self) {
        for child in &mut self.0 {
            // Already gone is fine: the point is that none outlives the run.
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}
