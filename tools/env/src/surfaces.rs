//! Surfaces drawn at random for each episode (domain randomisation): trained over a range of grip and
//! stiffness, a policy has to find a gait that works on whatever ground it meets, not on the one
//! surface it learnt (docs/training.md, Surfaces).

use rand::Rng;
use serde::{Deserialize, Serialize};

use snake_sim::Surface;

/// How each episode's surface is drawn: the dynamic friction coefficient log-uniform in
/// `mu_dynamic`, the normal stiffness log-uniform in `stiffness`, the damping uniform in `damping`,
/// and the static coefficient the training surface's ratio above the dynamic one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSurface {
    /// Least and most dynamic friction coefficient.
    pub mu_dynamic: [f32; 2],
    /// Least and most normal stiffness, N/m.
    pub stiffness: [f32; 2],
    /// Least and most normal damping, N s/m.
    pub damping: [f32; 2],
}

impl Default for RandomSurface {
    /// The span of the thesis's four sets (tables 3.3 and 5.1): μ 0.5 to 6 (theirs are 0.8 to 5.5),
    /// stiffness 2e3 to 4e4 N/m, damping 40 to 64 N s/m. Each draw is a new surface; the thesis's
    /// sets themselves are never drawn (a draw lands on one with probability 0).
    fn default() -> Self {
        Self { mu_dynamic: [0.5, 6.0], stiffness: [2e3, 4e4], damping: [40.0, 64.0] }
    }
}

impl RandomSurface {
    /// `random` (the default ranges) or `random:LO-HI` (the dynamic friction's range, the others
    /// the default's); `None` for any other name.
    pub fn parse(arg: &str) -> Result<Option<Self>, String> {
        let range = match (arg, arg.strip_prefix("random:")) {
            ("random", _) => return Ok(Some(Self::default())),
            (_, Some(range)) => range,
            _ => return Ok(None),
        };
        let bounds = range.split_once('-').and_then(|(lo, hi)| Some([lo.parse().ok()?, hi.parse().ok()?]));
        let Some(mu_dynamic) = bounds else {
            return Err(format!(
                "surface {arg}: `random:LO-HI` takes two friction coefficients, as random:0.5-6"
            ));
        };
        let drawn = Self { mu_dynamic, ..Self::default() };
        drawn.validate()?;
        Ok(Some(drawn))
    }

    /// Whether the ranges describe physical surfaces.
    pub fn validate(&self) -> Result<(), String> {
        let ordered = |[lo, hi]: [f32; 2]| lo.is_finite() && hi.is_finite() && 0.0 < lo && lo <= hi;
        if !ordered(self.mu_dynamic) {
            return Err(format!("random surface: friction {:?} is not 0 < LO <= HI", self.mu_dynamic));
        }
        if !(ordered(self.stiffness) && ordered(self.damping)) {
            return Err(format!(
                "random surface: stiffness {:?} and damping {:?} are not positive ranges",
                self.stiffness, self.damping
            ));
        }
        Ok(())
    }

    /// One episode's surface.
    pub fn draw(&self, rng: &mut impl Rng) -> Surface {
        let mu_dynamic = log_uniform(rng, self.mu_dynamic);
        let stiffness = log_uniform(rng, self.stiffness);
        let [lo, hi] = self.damping;
        let damping = lo + rng.random::<f32>() * (hi - lo);
        let ratio = Surface::TRAINING.mu_static / Surface::TRAINING.mu_dynamic;
        Surface { stiffness, damping, mu_static: ratio * mu_dynamic, mu_dynamic }
    }
}

/// A number log-uniform in `[lo, hi]`: as likely within any factor of the range as within any other.
fn log_uniform(rng: &mut impl Rng, [lo, hi]: [f32; 2]) -> f32 {
    (lo.ln() + rng.random::<f32>() * (hi.ln() - lo.ln())).exp().clamp(lo, hi)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn the_names_give_the_default_or_a_friction_range_and_leave_named_surfaces_alone() {
        assert_eq!(RandomSurface::parse("random").unwrap(), Some(RandomSurface::default()));
        let narrow = RandomSurface::parse("random:1-4").unwrap().unwrap();
        assert_eq!(narrow.mu_dynamic, [1.0, 4.0]);
        assert_eq!(narrow.stiffness, RandomSurface::default().stiffness);
        assert_eq!(RandomSurface::parse("unseen-2").unwrap(), None);
        for bad in ["random:", "random:4", "random:4-1", "random:0-3", "random:a-b", "random:1-inf"] {
            let e = RandomSurface::parse(bad).unwrap_err();
            assert!(e.contains("random"), "{bad}: {e}");
        }
    }

    #[test]
    fn draws_are_valid_surfaces_within_the_ranges_that_span_them() {
        let r = RandomSurface::default();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let draws: Vec<Surface> = (0..2000).map(|_| r.draw(&mut rng)).collect();
        for s in &draws {
            s.validate().unwrap();
            assert!((r.mu_dynamic[0]..=r.mu_dynamic[1]).contains(&s.mu_dynamic), "{s:?}");
            assert!((r.stiffness[0]..=r.stiffness[1]).contains(&s.stiffness), "{s:?}");
            assert!((r.damping[0]..=r.damping[1]).contains(&s.damping), "{s:?}");
        }
        // Log-uniform: as many draws below the geometric mean of the range as above it.
        let mid = (r.mu_dynamic[0] * r.mu_dynamic[1]).sqrt();
        let below = draws.iter().filter(|s| s.mu_dynamic < mid).count();
        assert!((900..1100).contains(&below), "{below} of 2000 below {mid}");
        // The slippery and the grippy ends are both reached.
        assert!(draws.iter().any(|s| s.mu_dynamic < 0.6) && draws.iter().any(|s| s.mu_dynamic > 5.5));
    }
}
