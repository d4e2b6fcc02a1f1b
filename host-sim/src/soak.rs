//! The soak: many seeded random episodes (random gait, random initial yaw angles; the pitch joints
//! start straight so the body starts on the ground), checked for NaN, joint separation and
//! tunnelling.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::gait::{GaitDriver, Serpenoid};
use crate::sim::Sim;
use crate::spec::{RobotSpec, SpecError};

/// Largest joint separation accepted, m.
pub const MAX_SEPARATION: f32 = 1e-3;
/// Deepest wheel penetration accepted before it counts as tunnelling, m.
pub const MAX_PENETRATION: f32 = 0.01;

/// What the soak found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SoakReport {
    /// Episodes run.
    pub episodes: usize,
    /// Physics steps taken.
    pub steps: u64,
    /// Episodes in which a body's state became NaN or infinite.
    pub non_finite: usize,
    /// Episodes whose joint separation exceeded [`MAX_SEPARATION`].
    pub separated: usize,
    /// Episodes whose penetration exceeded [`MAX_PENETRATION`] or whose body went below the ground.
    pub tunnelled: usize,
    /// Largest joint separation seen, m.
    pub max_separation: f32,
    /// Deepest penetration seen, m.
    pub max_penetration: f32,
    /// Lowest module axis height seen, m.
    pub min_height: f32,
}

impl SoakReport {
    /// Whether every episode passed.
    pub fn passed(&self) -> bool {
        self.non_finite == 0 && self.separated == 0 && self.tunnelled == 0
    }
}

/// A random gait within the joint limits of `spec`.
fn random_gait(rng: &mut ChaCha8Rng, spec: &RobotSpec) -> Serpenoid {
    let offset = rng.random_range(-5.0..5.0);
    let amplitude = rng.random_range(5.0..(spec.joint_range_deg - 5.0).max(5.1));
    let f_max = spec.speed_limit_deg_s / (std::f32::consts::TAU * amplitude);
    Serpenoid {
        amplitude_deg: amplitude,
        frequency_hz: rng.random_range(0.05..f_max.max(0.06)),
        phase_lag_deg: rng.random_range(20.0..120.0),
        offset_deg: offset,
    }
}

/// Runs `episodes` episodes of `seconds` each on robots built from `spec`, seeded by `spec.seed`,
/// calling `progress` after each.
pub fn soak(
    spec: &RobotSpec,
    episodes: usize,
    seconds: f64,
    mut progress: impl FnMut(usize),
) -> Result<SoakReport, SpecError> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut report = SoakReport { min_height: f32::MAX, ..SoakReport::default() };
    let range = spec.joint_range_deg - 5.0;
    for e in 0..episodes {
        let gait = random_gait(&mut rng, spec);
        let angles: Vec<[f32; 2]> =
            (0..spec.joints()).map(|_| [rng.random_range(-range..range).to_radians(), 0.0]).collect();
        let mut sim = Sim::with_joint_angles(RobotSpec { seed: rng.random(), ..spec.clone() }, &angles)?;
        let driver = GaitDriver::new(gait);
        let steps = (seconds / f64::from(sim.dt())).round() as u64;
        let (mut finite, mut separation, mut height) = (true, 0.0f32, f32::MAX);
        for i in 0..steps {
            let states: Vec<_> = (0..sim.spec().joints()).map(|j| sim.joint_state(j)).collect();
            sim.step(&driver.torques(sim.time(), &states));
            if i % 50 == 0 || i + 1 == steps {
                finite &= sim.is_finite();
                if !finite {
                    break;
                }
                separation = separation.max(sim.joint_separation());
                height = height.min(sim.lowest_body_point());
            }
        }
        report.episodes += 1;
        report.steps += sim.steps();
        report.non_finite += usize::from(!finite);
        report.separated += usize::from(separation > MAX_SEPARATION);
        report.tunnelled += usize::from(sim.max_penetration() > MAX_PENETRATION || height <= 0.0);
        report.max_separation = report.max_separation.max(separation);
        report.max_penetration = report.max_penetration.max(sim.max_penetration());
        report.min_height = report.min_height.min(height);
        progress(e + 1);
    }
    Ok(report)
}

impl std::fmt::Display for SoakReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "episodes         {} ({} steps)", self.episodes, self.steps)?;
        writeln!(f, "non-finite       {}", self.non_finite)?;
        writeln!(
            f,
            "separated        {} (max {:.4} mm, limit {} mm)",
            self.separated,
            self.max_separation * 1e3,
            MAX_SEPARATION * 1e3
        )?;
        write!(
            f,
            "tunnelled        {} (max penetration {:.2} mm, limit {} mm; lowest module axis {:.1} mm)",
            self.tunnelled,
            self.max_penetration * 1e3,
            MAX_PENETRATION * 1e3,
            self.min_height * 1e3
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::GroundModel;

    #[test]
    fn random_episodes_stay_physical() {
        for ground in [GroundModel::Fast, GroundModel::Wheels] {
            let spec = RobotSpec { modules: 7, ground, dt: 0.005, ..RobotSpec::default() };
            let report = soak(&spec, 12, 1.0, |_| {}).unwrap();
            assert!(report.passed(), "{ground:?}: {report}");
        }
    }

    #[test]
    fn random_gaits_respect_the_limits() {
        let spec = RobotSpec::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..1000 {
            random_gait(&mut rng, &spec).validate(spec.joint_range_deg, spec.speed_limit_deg_s).unwrap();
        }
    }
}
