//! What the brain knows of the robot: the last report of each joint module and each module's body
//! state, each stamped with the control period it arrived in, so the policy can tell fresh inputs
//! from stale ones.

use snake_protocol::units::{Angle, Position, Roll, Speed, Velocity};
use snake_protocol::{Axis, BodyState, FaultSet, Mode, ModuleId, NodeState};

use crate::roles::Lie;

/// Inputs older than this many periods are stale: the policy does not run on them. One period of
/// slack lets a single lost frame pass (at 100 Hz the value is then 10 ms old, about 3 mm of a
/// crawl); two in a row are a lost node or feed.
pub const MAX_AGE: u32 = 1;

/// The period stamp of the last report of something.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Heard(Option<u32>);

impl Heard {
    pub(crate) fn at(period: u32) -> Self {
        Self(Some(period))
    }

    /// Whether it was heard within [`MAX_AGE`] periods before `period` (the period counter wraps).
    pub fn fresh(self, period: u32) -> bool {
        self.0.is_some_and(|at| period.wrapping_sub(at) <= MAX_AGE)
    }
}

/// What the brain knows of one joint module; each pair is yaw then pitch (`Axis::index`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointView {
    /// Last angles reported.
    pub angle: [Angle; 2],
    /// Last speeds reported.
    pub speed: [Speed; 2],
    /// When the last state of each arrived.
    pub heard: [Heard; 2],
    /// Latched faults of yaw and pitch.
    pub faults: [FaultSet; 2],
    /// Node state from its last heartbeat.
    pub state: Option<NodeState>,
    /// Yaw and pitch modes from its last heartbeat (Off until one arrives).
    pub modes: [Mode; 2],
    /// Periods since its last joint state.
    pub silent: u32,
}

impl JointView {
    /// A module not heard from yet.
    pub const UNHEARD: Self = Self {
        angle: [Angle::ZERO; 2],
        speed: [Speed::ZERO; 2],
        heard: [Heard(None); 2],
        faults: [FaultSet::EMPTY; 2],
        state: None,
        modes: [Mode::Off; 2],
        silent: 0,
    };

    /// The last angle of `axis`, rad.
    pub fn angle_of(&self, axis: Axis) -> f32 {
        self.angle.get(axis.index()).map_or(0.0, |a| a.to_si())
    }

    /// Whether its node is lost: silent for `lost_after` periods or more, or never heard. The module
    /// is then a passive link (`chain.rs`).
    pub fn passive(&self, lost_after: u32) -> bool {
        self.silent >= lost_after
    }

    /// Whether its `axis` takes commands: not while it reports a latched fault, nor while its node is
    /// lost. A faulted joint refuses every setpoint until its faults are cleared; sending them
    /// anyway only loads the bus (two unpowered joints of an 11-module robot took it from 48 % to
    /// 51 %), and a lost node hears nothing.
    pub fn commandable(&self, axis: Axis, lost_after: u32) -> bool {
        !self.passive(lost_after) && self.faults.get(axis.index()).is_none_or(|f| f.is_empty())
    }
}

/// What the brain knows of the robot in one control period, as its gait sources read it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Readings<'a> {
    /// Each joint module, module 1 first.
    pub joints: &'a [JointView],
    /// Each module's body state, the head's first.
    pub bodies: &'a [BodyView],
    /// The control period.
    pub period: u32,
    /// Which face is down.
    pub lie: Lie,
    /// Periods of silence after which a joint's node is lost ([`JointView::passive`]).
    pub lost_after: u32,
}

impl Readings<'_> {
    /// The joint modules, module 1 first.
    pub fn joint_modules(&self) -> impl Iterator<Item = ModuleId> + use<> {
        (1..=self.joints.len() as u8).filter_map(ModuleId::new)
    }

    /// Modules in the chain, the head's included.
    pub fn modules(&self) -> u8 {
        u8::try_from(self.joints.len() + 1).unwrap_or(u8::MAX)
    }

    /// Whether joint `j`'s `axis` takes commands ([`JointView::commandable`]).
    pub fn commandable(&self, j: usize, axis: Axis) -> bool {
        self.joints.get(j).is_none_or(|v| v.commandable(axis, self.lost_after))
    }

    /// Whether joint `j`'s node is lost ([`JointView::passive`]).
    pub fn passive(&self, j: usize) -> bool {
        self.joints.get(j).is_some_and(|v| v.passive(self.lost_after))
    }
}

/// One module's motion from the estimator's body-state frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyView {
    /// Lateral position p_y.
    pub lateral: Position,
    /// Velocity along the commanded direction, v_x.
    pub vx: Velocity,
    /// Velocity across it, v_y.
    pub vy: Velocity,
    /// Whether the module touches the ground.
    pub contact: bool,
    /// Its roll about its long axis.
    pub roll: Roll,
    /// When the last body state arrived.
    pub heard: Heard,
}

impl BodyView {
    /// A module whose body state has not arrived yet.
    pub const UNHEARD: Self = Self {
        lateral: Position::ZERO,
        vx: Velocity::ZERO,
        vy: Velocity::ZERO,
        contact: false,
        roll: Roll::ZERO,
        heard: Heard(None),
    };

    pub(crate) fn update(&mut self, s: &BodyState, period: u32) {
        *self = Self {
            lateral: s.lateral,
            vx: s.vx,
            vy: s.vy,
            contact: s.contact,
            roll: s.roll,
            heard: Heard::at(period),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn freshness_allows_one_missed_period_and_wraps() {
        assert!(!Heard::default().fresh(0));
        assert!(Heard::at(7).fresh(7) && Heard::at(7).fresh(8));
        assert!(!Heard::at(7).fresh(9));
        assert!(Heard::at(u32::MAX).fresh(0));
    }
}
