//! A posture of the pitch axis as the planner runs it: which joints move, where to, in which order,
//! and under which shaper limits (thesis section 5.2), and the joint parameters its loads need. Built by the caller (a host loads it from a
//! posture file, a robot from flash); the brain only checks it.

use heapless::Vec;
use snake_protocol::{Axis, ModuleId, ParamId};

/// One move of the sequence: the pitch joint of `module` goes to `target` through its shaper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    /// The module carrying the pitch joint.
    pub module: ModuleId,
    /// Target angle, rad.
    pub target: f32,
    /// Shaper speed limit, rad/s (sent with the setpoint; the joint also caps it at its own).
    pub speed: f32,
    /// Shaper acceleration, rad/s² (written to the joint's `accel_limit` before the sequence).
    pub accel: f32,
}

/// Why a posture was refused. The numbers are stable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum PostureError {
    /// More than [`MAX_MOVES`] moves.
    TooManyMoves = 1,
    /// A target, speed or acceleration is not finite.
    NotFinite = 2,
    /// A speed or acceleration is not positive.
    BadLimit = 3,
    /// A joint appears twice: a posture moves each joint once.
    Repeated = 4,
    /// A module the robot does not have (or one without joints).
    NoSuchJoint = 5,
    /// More than [`MAX_PARAMS`] parameters.
    TooManyParams = 6,
    /// The pitch shaper's acceleration is each move's own, not a posture parameter.
    AccelIsPerMove = 7,
    /// No posture ran, so none can be released.
    NothingToRelease = 8,
    /// At some step of the sequence the robot would fall over the end of its wheels on the ground,
    /// or rest with its centre of mass less than the body's margin inside them
    /// ([`BodyGeometry::stability`](crate::BodyGeometry::stability) tells where).
    Unstable = 9,
}

/// Most joint parameters a posture sets.
pub const MAX_PARAMS: usize = 6;
/// Most moves in a posture: enough for every pitch joint of a 17-module robot. The brain's RAM
/// (32 KiB on the STM32G474 image) holds the planner at this size, not at 62.
pub const MAX_MOVES: usize = 16;

/// A sequence of moves, run in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Posture {
    moves: Vec<Move, MAX_MOVES>,
    params: Vec<(Axis, ParamId, f32), MAX_PARAMS>,
}

impl Posture {
    /// An empty posture (nothing moves).
    pub const fn new() -> Self {
        Self { moves: Vec::new(), params: Vec::new() }
    }

    /// Appends `m`, checking it on its own and against the moves before it.
    pub fn push(&mut self, m: Move) -> Result<(), PostureError> {
        if ![m.target, m.speed, m.accel].iter().all(|v| v.is_finite()) {
            return Err(PostureError::NotFinite);
        }
        if m.speed <= 0.0 || m.accel <= 0.0 {
            return Err(PostureError::BadLimit);
        }
        if self.moves.iter().any(|o| o.module == m.module) {
            return Err(PostureError::Repeated);
        }
        self.moves.push(m).map_err(|_| PostureError::TooManyMoves)
    }

    /// Sets joint parameter `id` of `axis` to `value` on every joint module before the sequence:
    /// the tuning the posture's loads need (the pitch axis lifts the body, the yaw axis of a robot
    /// standing in a posture holds it against twisting; the crawling tuning does neither).
    pub fn set_param(&mut self, axis: Axis, id: ParamId, value: f32) -> Result<(), PostureError> {
        if !value.is_finite() {
            return Err(PostureError::NotFinite);
        }
        if axis == Axis::Pitch && id == snake_joint::param::ACCEL_LIMIT {
            return Err(PostureError::AccelIsPerMove);
        }
        match self.params.iter_mut().find(|(a, p, _)| (*a, *p) == (axis, id)) {
            Some(slot) => slot.2 = value,
            None => self.params.push((axis, id, value)).map_err(|_| PostureError::TooManyParams)?,
        }
        Ok(())
    }

    /// The parameters it sets on every joint module, with their axis.
    pub fn params(&self) -> &[(Axis, ParamId, f32)] {
        &self.params
    }

    /// The moves, in order.
    pub fn moves(&self) -> &[Move] {
        &self.moves
    }

    /// Whether every move's joint exists on a robot of `modules` modules.
    pub(crate) fn fits(&self, modules: u8) -> bool {
        self.moves.iter().all(|m| m.module.get() < modules)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mv(module: u8, target: f32) -> Move {
        Move { module: ModuleId::new(module).unwrap(), target, speed: 1.0, accel: 4.0 }
    }

    #[test]
    fn bad_moves_are_refused_with_their_reason() {
        let mut p = Posture::new();
        p.push(mv(1, 0.5)).unwrap();
        assert_eq!(p.push(mv(1, 0.2)), Err(PostureError::Repeated));
        assert_eq!(p.push(mv(2, f32::NAN)), Err(PostureError::NotFinite));
        assert_eq!(p.push(Move { accel: 0.0, ..mv(2, 0.1) }), Err(PostureError::BadLimit));
        assert_eq!(p.push(Move { speed: -1.0, ..mv(2, 0.1) }), Err(PostureError::BadLimit));
        assert_eq!(p.moves().len(), 1);
        assert!(p.fits(2) && !p.fits(1));
    }
}
