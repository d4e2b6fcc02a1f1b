//! Ground surfaces: the thesis's contact parameter sets (tables 3.3 and 5.1) and user-defined ones.

use serde::{Deserialize, Serialize};

/// Contact parameters of a surface, as the thesis gives them (spring-damper normal force, smooth
/// stick-slip friction).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    /// Normal stiffness, N/m.
    pub stiffness: f32,
    /// Normal damping, N s/m.
    pub damping: f32,
    /// Static friction coefficient.
    pub mu_static: f32,
    /// Dynamic friction coefficient.
    pub mu_dynamic: f32,
}

impl Surface {
    /// Table 3.3: the surface every training runs on.
    pub const TRAINING: Surface = Surface { stiffness: 1e4, damping: 40.0, mu_static: 3.2, mu_dynamic: 3.0 };
    /// Table 5.1, unseen set 1: stiffer and grippier.
    pub const UNSEEN_1: Surface = Surface { stiffness: 3e4, damping: 57.0, mu_static: 5.8, mu_dynamic: 5.5 };
    /// Table 5.1, unseen set 2: stiff and slippery.
    pub const UNSEEN_2: Surface = Surface { stiffness: 4e4, damping: 40.0, mu_static: 0.9, mu_dynamic: 0.8 };
    /// Table 5.1, unseen set 3: soft.
    pub const UNSEEN_3: Surface = Surface { stiffness: 2e3, damping: 64.0, mu_static: 1.6, mu_dynamic: 1.45 };

    /// The named surfaces.
    pub const NAMED: [(&'static str, Surface); 4] = [
        ("training", Surface::TRAINING),
        ("unseen-1", Surface::UNSEEN_1),
        ("unseen-2", Surface::UNSEEN_2),
        ("unseen-3", Surface::UNSEEN_3),
    ];

    /// The names of [`Surface::NAMED`], for a command line's choices.
    pub fn names() -> clap::builder::PossibleValuesParser {
        clap::builder::PossibleValuesParser::new(Self::NAMED.map(|(n, _)| n))
    }

    /// The surface called `name`.
    pub fn named(name: &str) -> Option<Surface> {
        Self::NAMED.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
    }

    /// Checks that the parameters are physical.
    pub fn validate(&self) -> Result<(), String> {
        let ok = self.stiffness > 0.0
            && self.damping >= 0.0
            && self.mu_dynamic >= 0.0
            && self.mu_static >= self.mu_dynamic
            && [self.stiffness, self.damping, self.mu_static, self.mu_dynamic].iter().all(|v| v.is_finite());
        if ok {
            Ok(())
        } else {
            Err(format!(
                "surface needs stiffness > 0, damping >= 0 and mu_static >= mu_dynamic >= 0, got {self:?}"
            ))
        }
    }
}
