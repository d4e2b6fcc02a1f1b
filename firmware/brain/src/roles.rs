//! Which joint of each module drives the gait: the one whose axis stands vertical (thesis section
//! 5.2: both axes are alike, and the robot swaps their roles with its posture).
//!
//! Upright, the yaw joints bend the body in the ground plane and the pitch joints lift it. Rolled
//! a quarter turn onto a side, the pitch joints' axes stand vertical and take the gait, and the yaw
//! joints lift. The senses flip with the side, and upside down: the gait axis's angles, speeds and
//! torques are multiplied by [`Lie::sign`] between the joints and the gait source (the serpenoid or
//! the policy), and a posture's targets by [`Lie::lift_sign`], so both stay in the upright robot's
//! terms (a positive posture angle raises the modules in front of the joint).

use core::f32::consts::{FRAC_PI_2, PI};

use micromath::F32Ext;
use snake_protocol::Axis;

/// How far (rad) the roll must come to another lie's nominal angle before the roles swap: 30 deg,
/// so a robot rocking about 45 deg does not swap back and forth.
pub const CAPTURE: f32 = PI / 6.0;

/// Which face of the modules is down.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lie {
    /// Wheels down (roll 0).
    #[default]
    Upright,
    /// On its right side (roll +90 deg): the pitch joints' axes point up.
    RightSide,
    /// Wheels up (roll 180 deg).
    UpsideDown,
    /// On its left side (roll -90 deg): the pitch joints' axes point down.
    LeftSide,
}

impl Lie {
    const ALL: [Lie; 4] = [Lie::Upright, Lie::RightSide, Lie::UpsideDown, Lie::LeftSide];

    /// Its roll, rad.
    pub fn nominal(self) -> f32 {
        match self {
            Lie::Upright => 0.0,
            Lie::RightSide => FRAC_PI_2,
            Lie::UpsideDown => PI,
            Lie::LeftSide => -FRAC_PI_2,
        }
    }

    /// The joint axis that bends the body in the ground plane.
    pub fn gait_axis(self) -> Axis {
        match self {
            Lie::Upright | Lie::UpsideDown => Axis::Yaw,
            Lie::RightSide | Lie::LeftSide => Axis::Pitch,
        }
    }

    /// +1 where the gait axis turns the body as an upright yaw joint does, -1 where it turns it the
    /// other way (the joint axis points down).
    pub fn sign(self) -> f32 {
        match self {
            Lie::Upright | Lie::RightSide => 1.0,
            Lie::UpsideDown | Lie::LeftSide => -1.0,
        }
    }

    /// +1 where a positive angle of the posture axis raises the modules in front of the joint, as an
    /// upright pitch joint does, -1 where it lowers them. The posture axis turns about the
    /// horizontal across the body: +y upright and on the left side, -y on the right side and upside
    /// down.
    pub fn lift_sign(self) -> f32 {
        match self {
            Lie::Upright | Lie::LeftSide => 1.0,
            Lie::RightSide | Lie::UpsideDown => -1.0,
        }
    }

    /// Whether the gait axis turns the other way from an upright yaw joint.
    pub(crate) fn mirrors_gait(self) -> bool {
        self.sign() < 0.0
    }

    /// The lie after a roll estimate of `roll` rad: the lie whose nominal angle is within
    /// [`CAPTURE`] of it, else this one.
    pub fn after(self, roll: f32) -> Self {
        let near = |lie: &Lie| F32Ext::abs(wrap(roll - lie.nominal())) <= CAPTURE;
        Self::ALL.into_iter().find(near).unwrap_or(self)
    }
}

/// `angle` wrapped into [-π, π).
pub(crate) fn wrap(angle: f32) -> f32 {
    let turns = F32Ext::floor((angle + PI) / (2.0 * PI));
    angle - turns * 2.0 * PI
}

/// The mean of `rolls` (rad) on the circle, so rolls either side of ±180 deg average to 180, not 0;
/// `None` for none, or for rolls that disagree (half the modules at +90 deg and half at -90 have no
/// mean worth acting on: the resultant is shorter than half their number).
pub(crate) fn mean_roll(rolls: impl Iterator<Item = f32>) -> Option<f32> {
    let (mut s, mut c, mut n) = (0.0f32, 0.0f32, 0u32);
    for r in rolls {
        let (sin, cos) = F32Ext::sin_cos(r);
        (s, c, n) = (s + sin, c + cos, n + 1);
    }
    let agree = F32Ext::sqrt(s * s + c * c) >= 0.5 * n as f32;
    (n > 0 && agree).then(|| F32Ext::atan2(s, c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lie_changes_only_near_another_lies_roll() {
        let deg = |d: f32| d.to_radians();
        assert_eq!(Lie::Upright.after(deg(40.0)), Lie::Upright, "within the dead band");
        assert_eq!(Lie::Upright.after(deg(62.0)), Lie::RightSide);
        assert_eq!(Lie::RightSide.after(deg(50.0)), Lie::RightSide);
        assert_eq!(Lie::RightSide.after(deg(25.0)), Lie::Upright);
        assert_eq!(Lie::Upright.after(deg(-175.0)), Lie::UpsideDown);
        assert_eq!(Lie::Upright.after(deg(185.0)), Lie::UpsideDown);
        assert_eq!(Lie::UpsideDown.after(deg(-80.0)), Lie::LeftSide);
        assert_eq!((Lie::LeftSide.gait_axis(), Lie::LeftSide.sign()), (Axis::Pitch, -1.0));
        assert_eq!((Lie::RightSide.lift_sign(), Lie::UpsideDown.lift_sign()), (-1.0, -1.0));
    }

    #[test]
    fn rolls_average_on_the_circle() {
        let m = mean_roll([179.0f32.to_radians(), -179.0f32.to_radians()].into_iter()).unwrap();
        assert!(F32Ext::abs(F32Ext::abs(m) - PI) < 1e-3, "{m}");
        assert_eq!(mean_roll(core::iter::empty()), None);
        let split = [90.0f32.to_radians(), -90.0f32.to_radians()];
        assert_eq!(mean_roll(split.into_iter()), None, "no mean of opposite sides");
    }
}
