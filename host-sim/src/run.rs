//! Running a scenario: the robot driven by the built-in gait for a while, recorded and summarised.

use crate::gait::GaitDriver;
use crate::sim::{ModuleState, Sim};

/// One recorded instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub time: f64,
    /// Every module, head first, in the commanded frame.
    pub modules: Vec<ModuleState>,
    /// Joint `[yaw, pitch]` angles, rad.
    pub joints: Vec<[f32; 2]>,
}

/// What a run achieved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// Simulated time, s.
    pub seconds: f64,
    /// Centre-of-mass displacement along the commanded direction, m.
    pub distance: f32,
    /// `distance / seconds`, m/s.
    pub mean_speed: f32,
    /// Final centre-of-mass offset from the commanded line, m.
    pub lateral_drift: f32,
    /// Motor energy `∫ Σ |τ ω| dt`, J.
    pub energy: f64,
    /// Energy over weight times distance (dimensionless); infinite without forward progress.
    pub cost_of_transport: f64,
    /// Deepest wheel penetration, m.
    pub max_penetration: f32,
    /// Largest joint separation at the end, m.
    pub joint_separation: f32,
    /// Torque commands clamped to the limit.
    pub clamped: u64,
}

/// Runs `sim` for `seconds` under `driver`, recording a sample every `sample_every` seconds and
/// calling `progress` with the fraction done.
pub fn run_gait(
    sim: &mut Sim,
    driver: &GaitDriver,
    seconds: f64,
    sample_every: f64,
    mut progress: impl FnMut(f64),
) -> (Summary, Vec<Sample>) {
    run_gait_watched(sim, driver, seconds, sample_every, |_, done| progress(done))
}

/// [`run_gait`], calling `watch` with the sim and the fraction done at every sample (the first
/// before the first step): what a recording of the run reads.
pub fn run_gait_watched(
    sim: &mut Sim,
    driver: &GaitDriver,
    seconds: f64,
    sample_every: f64,
    mut watch: impl FnMut(&Sim, f64),
) -> (Summary, Vec<Sample>) {
    let dt = f64::from(sim.dt());
    let steps = (seconds / dt).round() as u64;
    let every = ((sample_every / dt).round() as u64).max(1);
    let start = sim.centre_of_mass();
    let mut samples = vec![sample(sim)];
    watch(sim, 0.0);
    for i in 1..=steps {
        let states: Vec<_> = (0..sim.spec().joints()).map(|j| sim.joint_state(j)).collect();
        let torques = driver.torques(sim.time(), &states);
        sim.step(&torques);
        if i % every == 0 {
            samples.push(sample(sim));
            watch(sim, i as f64 / steps as f64);
        }
    }
    (summarise(sim, start), samples)
}

/// The state of `sim` now, for plots.
pub fn sample(sim: &Sim) -> Sample {
    let joints = (0..sim.spec().joints()).map(|j| sim.joint_state(j).0).collect();
    Sample { time: sim.time(), modules: sim.modules(), joints }
}

/// The summary of `sim` since its centre of mass was at `start`.
pub fn summarise(sim: &Sim, start: rapier3d::math::Vector) -> Summary {
    let end = sim.centre_of_mass();
    let seconds = sim.time();
    let distance = end.x - start.x;
    let weight = f64::from(sim.spec().module_mass) * sim.spec().modules as f64 * 9.81;
    let cost_of_transport =
        if distance > 0.0 { sim.energy() / (weight * f64::from(distance)) } else { f64::INFINITY };
    Summary {
        seconds,
        distance,
        mean_speed: if seconds > 0.0 { (f64::from(distance) / seconds) as f32 } else { 0.0 },
        lateral_drift: end.y,
        energy: sim.energy(),
        cost_of_transport,
        max_penetration: sim.max_penetration(),
        joint_separation: sim.joint_separation(),
        clamped: sim.clamped(),
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "simulated        {:.2} s", self.seconds)?;
        writeln!(f, "distance         {:.3} m", self.distance)?;
        writeln!(f, "mean speed       {:.3} m/s", self.mean_speed)?;
        writeln!(f, "lateral drift    {:.3} m", self.lateral_drift)?;
        writeln!(f, "energy           {:.2} J", self.energy)?;
        writeln!(f, "cost of transport {:.3}", self.cost_of_transport)?;
        writeln!(f, "max penetration  {:.2} mm", self.max_penetration * 1e3)?;
        writeln!(f, "joint separation {:.3} mm", self.joint_separation * 1e3)?;
        write!(f, "clamped torques  {}", self.clamped)
    }
}
