//! Faults drawn at random for each episode: a policy trained on them has to crawl on whatever
//! joints it finds working, not on one defective robot it learnt by heart (issue 15, point 5).

use rand::Rng;
use serde::{Deserialize, Serialize};
use snake_policy::modular::Flagged;
use snake_protocol::Axis;

use snake_sim::FaultSpec;

/// How each episode's yaw-joint faults are drawn: a count uniform in `0..=max_faults` (capped at
/// the joints), on distinct joints chosen uniformly, each a lost node with probability
/// `lost_share`, else stuck with probability `stuck_share` (at an angle uniform in
/// ±`stuck_angle_deg`) and otherwise unpowered.
///
/// A lost node is what the brain makes of a module whose node went silent (a passive link,
/// docs/reconfiguration.md): both its joints unpowered and no encoder reading ever, so that the
/// environment observes its angle, speed and torque as 0, as the brain does.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomFaults {
    /// Most faulty joints in an episode.
    pub max_faults: usize,
    /// Probability that a faulty joint is stuck rather than unpowered.
    pub stuck_share: f32,
    /// Stuck angles are uniform in ± this, deg.
    pub stuck_angle_deg: f32,
    /// Probability that a faulty joint is a lost node.
    #[serde(default)]
    pub lost_share: f32,
}

impl Default for RandomFaults {
    /// Up to three faulty joints, half stuck, anywhere within the serpenoid's ±30 deg.
    fn default() -> Self {
        Self { max_faults: 3, stuck_share: 0.5, stuck_angle_deg: 30.0, lost_share: 0.0 }
    }
}

/// How far a drawn stuck joint can still move either way, deg: the thesis's defective robot's
/// (section 5.1.5, ±0.05 deg).
const STUCK_TOLERANCE_DEG: f32 = 0.05;

impl RandomFaults {
    /// Whether the numbers describe a draw.
    pub fn validate(&self) -> Result<(), String> {
        for (name, p) in [("stuck_share", self.stuck_share), ("lost_share", self.lost_share)] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("random faults: {name} {p} is not a probability"));
            }
        }
        if !(self.stuck_angle_deg.is_finite() && (0.0..=90.0).contains(&self.stuck_angle_deg)) {
            return Err(format!("random faults: stuck_angle_deg {} is outside 0..=90", self.stuck_angle_deg));
        }
        Ok(())
    }

    /// One episode's faults for a robot whose modules 1..=`joints` carry joints.
    pub fn draw(&self, rng: &mut impl Rng, joints: usize) -> Vec<FaultSpec> {
        let count = rng.random_range(0..=self.max_faults.min(joints));
        let mut modules: Vec<usize> = (1..=joints).collect();
        // A partial Fisher-Yates shuffle: the first `count` are distinct and uniform.
        for i in 0..count {
            let j = rng.random_range(i..joints);
            modules.swap(i, j);
        }
        modules
            .into_iter()
            .take(count)
            .flat_map(|module| {
                // Drawn only when asked for: draws without lost nodes stay as they were.
                if self.lost_share > 0.0 && rng.random::<f32>() < self.lost_share {
                    return lost_node(module);
                }
                let fault = if rng.random::<f32>() < self.stuck_share {
                    let angle_deg = rng.random_range(-1.0..=1.0f32) * self.stuck_angle_deg;
                    FaultSpec::Stuck {
                        module,
                        axis: Axis::Yaw,
                        angle_deg,
                        tolerance_deg: STUCK_TOLERANCE_DEG,
                    }
                } else {
                    FaultSpec::Unpowered { module, axis: Axis::Yaw }
                };
                vec![fault]
            })
            .collect()
    }
}

/// A lost node's module: both joints unpowered, neither encoder ever read.
pub fn lost_node(module: usize) -> Vec<FaultSpec> {
    [Axis::Yaw, Axis::Pitch]
        .into_iter()
        .flat_map(|axis| {
            [
                FaultSpec::Unpowered { module, axis },
                FaultSpec::EncoderDropout { module, axis, probability: 1.0 },
            ]
        })
        .collect()
}

/// Whether `module` is a lost node's ([`lost_node`]): its yaw joint unpowered and never read.
pub fn is_lost(faults: &[FaultSpec], module: usize) -> bool {
    let never_read = faults.iter().any(|f| {
        matches!(f, FaultSpec::EncoderDropout { module: m, axis: Axis::Yaw, probability } if *m == module && *probability >= 1.0)
    });
    let unpowered = faults
        .iter()
        .any(|f| matches!(f, FaultSpec::Unpowered { module: m, axis: Axis::Yaw } if *m == module));
    never_read && unpowered
}

/// The yaw joints of modules 1..=`joints` that `faults` leave stuck or unpowered (bit `j` for
/// module `j + 1`): the joints the firmware latches and the brain stops driving.
pub fn flagged(faults: &[FaultSpec], joints: usize) -> Flagged {
    faults
        .iter()
        .filter_map(|f| match f {
            FaultSpec::Stuck { module, axis: Axis::Yaw, .. }
            | FaultSpec::Unpowered { module, axis: Axis::Yaw } => {
                module.checked_sub(1).filter(|&j| j < joints)
            }
            _ => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn draws_cover_every_count_module_and_kind_on_distinct_joints() {
        let faults = RandomFaults::default();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut counts, mut modules, mut stuck, mut unpowered) = ([0; 4], [0; 9], 0, 0);
        let mut widest = 0.0f32;
        for _ in 0..4000 {
            let drawn = faults.draw(&mut rng, 8);
            counts[drawn.len()] += 1;
            let mut seen = Vec::new();
            for f in &drawn {
                let module = match *f {
                    FaultSpec::Stuck { module, axis, angle_deg, .. } => {
                        assert_eq!(axis, Axis::Yaw);
                        assert!(angle_deg.abs() <= 30.0);
                        widest = widest.max(angle_deg.abs());
                        stuck += 1;
                        module
                    }
                    FaultSpec::Unpowered { module, .. } => {
                        unpowered += 1;
                        module
                    }
                    ref other => panic!("{other:?}"),
                };
                assert!((1..=8).contains(&module));
                assert!(!seen.contains(&module), "distinct joints: {drawn:?}");
                seen.push(module);
                modules[module] += 1;
            }
        }
        // 1000 of each count and 750 faults per module expected; binomial spreads are ~30.
        assert!(counts.iter().all(|c| (850..1150).contains(c)), "{counts:?}");
        assert!(modules[1..].iter().all(|c| (600..900).contains(c)), "{modules:?}");
        assert!((stuck as f32 / (stuck + unpowered) as f32 - 0.5).abs() < 0.05);
        assert!(widest > 29.0, "the whole range is drawn: {widest}");
    }

    #[test]
    fn a_robot_with_fewer_joints_than_the_count_gets_all_of_them_at_most() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let faults = RandomFaults { max_faults: 5, ..RandomFaults::default() };
        assert!((0..200).all(|_| faults.draw(&mut rng, 2).len() <= 2));
    }

    #[test]
    fn stuck_unpowered_and_lost_yaw_joints_are_flagged_and_nothing_else() {
        let mut faults = vec![
            FaultSpec::Stuck { module: 2, axis: Axis::Yaw, angle_deg: 10.0, tolerance_deg: 0.05 },
            FaultSpec::Unpowered { module: 5, axis: Axis::Yaw },
            FaultSpec::Unpowered { module: 3, axis: Axis::Pitch },
            FaultSpec::EncoderDropout { module: 4, axis: Axis::Yaw, probability: 0.5 },
            FaultSpec::Unpowered { module: 9, axis: Axis::Yaw },
        ];
        faults.extend(lost_node(7));
        assert_eq!(flagged(&faults, 8), Flagged(0b0101_0010), "modules 2, 5 and 7 of 8 joints");
        assert_eq!(flagged(&[], 8), Flagged::NONE);
    }

    #[test]
    fn bad_numbers_are_refused() {
        assert!(RandomFaults { stuck_share: 1.5, ..RandomFaults::default() }.validate().is_err());
        assert!(RandomFaults { stuck_angle_deg: f32::NAN, ..RandomFaults::default() }.validate().is_err());
        assert!(RandomFaults::default().validate().is_ok());
        assert!(RandomFaults { lost_share: -0.1, ..RandomFaults::default() }.validate().is_err());
    }

    #[test]
    fn lost_nodes_are_drawn_whole_both_joints_unpowered_and_never_read() {
        let lost = RandomFaults { max_faults: 2, lost_share: 1.0, ..RandomFaults::default() };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut counts = [0; 3];
        for _ in 0..300 {
            let drawn = lost.draw(&mut rng, 6);
            assert_eq!(drawn.len() % 4, 0, "{drawn:?}");
            counts[drawn.len() / 4] += 1;
            for module in drawn.iter().map(|f| f.joint().0) {
                assert!(is_lost(&drawn, module));
                assert_eq!(drawn.iter().filter(|f| f.joint().0 == module).count(), 4);
            }
        }
        assert!(counts.iter().all(|c| *c > 70), "{counts:?}");
        assert!(!is_lost(&[FaultSpec::Unpowered { module: 2, axis: Axis::Yaw }], 2));
        let dead_encoder = FaultSpec::EncoderDropout { module: 2, axis: Axis::Yaw, probability: 1.0 };
        assert!(!is_lost(&[dead_encoder], 2), "a dead encoder alone is no lost node");
    }
}
