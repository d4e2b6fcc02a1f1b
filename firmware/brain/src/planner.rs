//! The high-level planner of the posture axis (thesis section 5.2: the pitch joints, or the yaw
//! joints of a robot on its side, `roles.rs`): it runs a [`Posture`] one joint at a time over the
//! robot bus, in Position mode, and sends the next joint's setpoint when the previous one is
//! predicted to settle within [`SETTLE_BAND`] of its target.
//!
//! The prediction is the joint's own: the planner runs a mirror of each moving joint's
//! `snake_joint::Shaper`, retargeted as the joint retargets its own in Position mode (from its
//! reference, not its measured state), under the limits the joint will use (`JointConfig::shaper`
//! with the speed limit and acceleration the joint confirmed). The reported angles only decide
//! when a joint is in the band.
//!
//! A Setpoint carries a speed limit but no acceleration, so before the sequence the planner writes
//! each moving joint's `accel_limit` (and reads its `speed_limit`), and the posture's parameters
//! to every joint module (the loads of a posture are not those of crawling), with `ParamRequest`
//! frames, and starts only when every joint has answered: parameter frames rank below setpoints on
//! the bus, so writing them in the same period as the setpoint would shape it with the old value.
//!
//! Any fault on a joint of the posture axis, a refused parameter, a joint that does not answer, or a joint
//! outside the band after the sequence stops the planner: no further setpoint goes out, the joints
//! already commanded hold their targets (the brain's Sync keeps them alive), and the reason is kept
//! in [`Status::Aborted`].

mod tuning;

use heapless::Vec;
use micromath::F32Ext;
use snake_joint::{JointConfig, Shaper};
use snake_protocol::{Axis, AxisMask, Command, FaultSet, Message, ModuleId, ParamResponse, ParamStatus};

use self::tuning::{Confirmed, Round, Tuning};

use crate::MAX_JOINTS;
use crate::messages::{position, to_all};
use crate::posture::{MAX_MOVES, Move, Posture};
use crate::roles::Lie;
use crate::view::JointView;

/// The band a joint must be predicted to settle in before the next one moves: ±1 deg.
pub const SETTLE_BAND: f32 = core::f32::consts::PI / 180.0;
/// How long after its predicted settle time the last joint may still be outside the band, s.
pub const LAG_GRACE_S: f32 = 1.0;

/// Why the planner stopped a sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Abort {
    /// A joint of the posture axis reported a fault (a stuck joint, for one).
    Fault {
        /// The module.
        module: ModuleId,
        /// Its latched faults.
        faults: FaultSet,
    },
    /// A joint refused a parameter write.
    Refused {
        /// The module.
        module: ModuleId,
        /// Its answer.
        status: ParamStatus,
    },
    /// A joint did not answer its parameter requests.
    NoAnswer {
        /// The module.
        module: ModuleId,
    },
    /// A joint was still outside the band [`LAG_GRACE_S`] after its predicted settle time.
    Lagging {
        /// The module.
        module: ModuleId,
    },
    /// The robot rolled and the axes swapped roles: the posture axis is another joint now, and
    /// the one that held the posture straightens to take the gait.
    Rolled,
}

/// Where the planner is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// No posture.
    Idle,
    /// Writing the shaper limits and waiting for every joint's answer.
    Configuring,
    /// Sending the moves; `next` is the index of the next one.
    Moving {
        /// Index of the next move.
        next: usize,
    },
    /// Every move sent; waiting for the joints to arrive.
    Settling,
    /// Every joint within the band: the posture holds.
    Done,
    /// A released posture is back at straight and every joint module has reloaded its boot
    /// parameters on the axes the posture tuned ([`Brain::release_posture`](crate::Brain::release_posture)).
    Released,
    /// Stopped.
    Aborted(Abort),
}

/// What the planner recorded of one move.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MoveLog {
    /// When its setpoint went out, s.
    pub sent_at: Option<f32>,
    /// When it was predicted to settle within the band, s.
    pub settle_at: Option<f32>,
    /// Since when its reported angle has stayed within the band, s.
    pub settled_at: Option<f32>,
}

/// What the planner keeps of one move's joint.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Track {
    /// The shaper acceleration the joint confirmed.
    accel: Option<f32>,
    /// The speed limit it reported.
    speed_limit: Option<f32>,
    /// The joint's shaper as the joint runs it: the settle predictions come from it.
    mirror: Shaper,
}

impl Track {
    fn config(&self) -> Option<JointConfig> {
        Some(JointConfig {
            accel_limit: self.accel?,
            speed_limit: self.speed_limit?,
            ..JointConfig::default()
        })
    }
}

/// The planner: sans-IO, driven by the brain's control periods and the parameter answers. Its
/// memory is sized for [`MAX_MOVES`] moves and [`MAX_JOINTS`] joints (about 2 KB).
#[derive(Clone, Debug, PartialEq)]
pub struct Planner {
    posture: Posture,
    /// How the robot lay when the posture started: which axis holds it (pitch, or yaw on a side)
    /// and in which sense.
    lie: Lie,
    /// The parameter rounds before the moves.
    tuning: Tuning,
    /// Each posture-axis joint's last target from the planner, in the joint's sense (0: the brain's
    /// first setpoint, or its straightening after a roll).
    held: Vec<f32, MAX_JOINTS>,
    /// Each move's joint, in the posture's order.
    tracks: Vec<Track, MAX_MOVES>,
    log: Vec<MoveLog, MAX_MOVES>,
    status: Status,
    /// When the next move may go out, s (the previous one's predicted settle time).
    ready_at: f32,
    /// The time the mirrors stand at, s.
    mirrored_at: Option<f32>,
    /// The axes whose boot parameters the joints reload once this posture is done: set for a
    /// release.
    restore: Option<AxisMask>,
}

impl Default for Planner {
    fn default() -> Self {
        Self::new()
    }
}

impl Planner {
    /// A planner with no posture.
    pub const fn new() -> Self {
        Self {
            posture: Posture::new(),
            lie: Lie::Upright,
            tuning: Tuning::new(),
            held: Vec::new(),
            tracks: Vec::new(),
            log: Vec::new(),
            status: Status::Idle,
            ready_at: 0.0,
            mirrored_at: None,
            restore: None,
        }
    }

    /// Starts `posture` on a robot with `joints` joint modules lying `lie` from the next period
    /// on, replacing whatever ran.
    pub(crate) fn start(&mut self, posture: Posture, joints: usize, lie: Lie) {
        let joints = joints.min(MAX_JOINTS);
        self.lie = lie;
        while self.held.len() < joints && self.held.push(0.0).is_ok() {}
        self.tuning = Tuning::of(&posture, joints);
        // A joint a previous posture left moving is taken as at rest on its target.
        let held = &self.held;
        self.tracks = posture
            .moves()
            .iter()
            .map(|m| {
                let from = held.get(m.module.index()).copied().unwrap_or(0.0);
                Track { accel: None, speed_limit: None, mirror: Shaper::at_rest(from) }
            })
            .collect();
        // Both hold as many as the posture's moves.
        self.log = core::iter::repeat_n(MoveLog::default(), posture.moves().len()).collect();
        self.posture = posture;
        self.status = Status::Configuring;
        self.ready_at = 0.0;
        self.restore = None;
    }

    /// Takes the posture back: its moves in reverse order, each joint to 0 under the limits it went
    /// out with; once there, every joint module reloads its boot parameters on the posture axis (the
    /// moves' shaper accelerations) and on the gait axis if the posture tuned it. `false` when no
    /// posture ran, or the robot rolled since.
    pub(crate) fn release(&mut self, joints: usize) -> bool {
        // After a roll the brain has straightened the posture's axis, which may carry the gait now.
        if matches!(self.status, Status::Idle | Status::Aborted(Abort::Rolled)) {
            return false;
        }
        let mut back = Posture::new();
        for m in self.posture.moves().iter().rev() {
            // The moves were checked when the posture was built: only the target changes.
            let _ = back.push(Move { target: 0.0, ..*m });
        }
        // A release of a release restores what the first one would have.
        let restore = self.restore.unwrap_or_else(|| self.tuned());
        let lie = self.lie;
        self.start(back, joints, lie);
        self.restore = Some(restore);
        true
    }

    /// The axes the posture wrote parameters to: the posture axis (each move's `accel_limit`), and
    /// the gait axis if it tuned that too.
    fn tuned(&self) -> AxisMask {
        let tuned_gait = self.posture.params().iter().any(|(role, _, _)| *role == Axis::Yaw);
        match (self.axis(), tuned_gait) {
            (_, true) => AxisMask::BOTH,
            (Axis::Pitch, false) => AxisMask::PITCH,
            (Axis::Yaw, false) => AxisMask::YAW,
        }
    }

    /// Drops the posture when the axes swap roles: the brain straightens the axis it ran on, and
    /// has the joints reload their boot parameters on the axes returned (the posture's tuning would
    /// otherwise stay on an axis that may carry the gait now).
    pub(crate) fn on_roll(&mut self) -> Option<AxisMask> {
        self.held.iter_mut().for_each(|h| *h = 0.0);
        let tuned = (self.status != Status::Idle).then(|| self.restore.unwrap_or_else(|| self.tuned()));
        if !matches!(self.status, Status::Idle | Status::Aborted(_)) {
            self.status = Status::Aborted(Abort::Rolled);
        }
        tuned
    }

    /// At the brain's first period, on a robot found lying `lie`: a posture started before it has
    /// sent nothing yet, so it runs on the axis the lie gives.
    pub(crate) fn on_boot_lie(&mut self, lie: Lie) {
        self.lie = lie;
    }

    /// The joint axis the posture runs on.
    pub fn axis(&self) -> Axis {
        self.lie.gait_axis().other()
    }

    /// Where the planner is.
    pub fn status(&self) -> Status {
        self.status
    }

    /// The posture it runs.
    pub fn posture(&self) -> &Posture {
        &self.posture
    }

    /// What happened to each move, in the posture's order.
    pub fn log(&self) -> &[MoveLog] {
        &self.log
    }

    /// Takes a joint's answer to a parameter request.
    pub(crate) fn on_param_response(&mut self, r: &ParamResponse) {
        if self.status != Status::Configuring {
            return;
        }
        match self.tuning.on_response(&self.posture, self.axis(), r) {
            Err(abort) => self.status = Status::Aborted(abort),
            Ok(Some((i, confirmed))) => {
                if let Some(t) = self.tracks.get_mut(i) {
                    match confirmed {
                        Confirmed::Accel(a) => t.accel = Some(a),
                        Confirmed::SpeedLimit(v) => t.speed_limit = Some(v),
                    }
                }
            }
            Ok(None) => {}
        }
    }

    /// Runs one control period at `now` seconds on what the brain knows of the joints (module 1
    /// first), handing each frame to send to `send`.
    pub(crate) fn on_period(&mut self, now: f32, joints: &[JointView], send: &mut impl FnMut(Message)) {
        self.follow(now);
        if matches!(self.status, Status::Idle | Status::Aborted(_)) {
            return;
        }
        if let Some(abort) = faulted(joints, self.axis()) {
            self.status = Status::Aborted(abort);
            return;
        }
        if self.status == Status::Configuring {
            match self.tuning.poll(&self.posture, self.axis(), send) {
                Round::Done => self.status = Status::Moving { next: 0 },
                Round::Going => {}
                Round::NoAnswer(module) => self.status = Status::Aborted(Abort::NoAnswer { module }),
            }
        }
        if let Status::Moving { next } = self.status
            && now >= self.ready_at
        {
            self.send_move(next, now, send);
        }
        self.watch(now, joints);
        if let (Status::Done, Some(axes)) = (self.status, self.restore) {
            send(to_all(Command::LoadDefaults(axes)));
            self.status = Status::Released;
        }
    }

    /// Advances every move's mirror to `now`.
    fn follow(&mut self, now: f32) {
        let dt = self.mirrored_at.map_or(0.0, |at| now - at);
        if dt > 0.0 {
            for t in &mut self.tracks {
                t.mirror.step(dt);
            }
        }
        self.mirrored_at = Some(now);
    }

    fn send_move(&mut self, next: usize, now: f32, send: &mut impl FnMut(Message)) {
        let Some(&m) = self.posture.moves().get(next) else {
            self.status = Status::Settling;
            return;
        };
        let Some(track) = self.tracks.get_mut(next) else { return };
        let Some(config) = track.config() else {
            self.status = Status::Settling;
            return;
        };
        // The joint, in Position mode, retargets from its own reference: so does its mirror.
        let target = self.lie.lift_sign() * m.target;
        let mirror = &mut track.mirror;
        mirror.retarget(target, config.shaper(Some(m.speed)));
        let settle_at = now + mirror.settle_time(SETTLE_BAND);
        send(position(m.module, self.lie.gait_axis().other(), target, m.speed));
        if let Some(h) = self.held.get_mut(m.module.index()) {
            *h = target;
        }
        if let Some(log) = self.log.get_mut(next) {
            log.sent_at = Some(now);
            log.settle_at = Some(settle_at);
        }
        self.ready_at = settle_at;
        self.status = if next + 1 < self.posture.moves().len() {
            Status::Moving { next: next + 1 }
        } else {
            Status::Settling
        };
    }

    /// Tracks which joints sit in the band and decides when the posture is reached or lost.
    fn watch(&mut self, now: f32, joints: &[JointView]) {
        let mut outside = None;
        let (axis, sign) = (self.axis(), self.lie.lift_sign());
        for (m, log) in self.posture.moves().iter().zip(&mut self.log) {
            let Some(view) = joints.get(m.module.index()) else { continue };
            let inside =
                log.sent_at.is_some() && F32Ext::abs(view.angle_of(axis) - sign * m.target) <= SETTLE_BAND;
            log.settled_at = if inside { log.settled_at.or(Some(now)) } else { None };
            if !inside {
                outside = outside.or(Some(m.module));
            }
        }
        // Once reached, the posture holds: only a fault ends it.
        if self.status != Status::Settling || now < self.ready_at {
            return;
        }
        self.status = match outside {
            None => Status::Done,
            Some(module) if now > self.ready_at + LAG_GRACE_S => Status::Aborted(Abort::Lagging { module }),
            Some(_) => self.status,
        };
    }
}

/// The first joint of `axis` that reports a fault.
fn faulted(joints: &[JointView], axis: Axis) -> Option<Abort> {
    joints.iter().enumerate().find_map(|(i, v)| {
        let faults = v.faults.get(axis.index()).copied().unwrap_or(FaultSet::EMPTY);
        let module = ModuleId::at_index(i)?;
        (!faults.is_empty()).then_some(Abort::Fault { module, faults })
    })
}

#[cfg(test)]
mod tests {
    use snake_protocol::units::Fixed16;
    use snake_protocol::{Fault, Setpoint};

    use snake_joint::param;
    use snake_protocol::Destination;

    use super::tuning::TRIES;
    use super::*;
    use crate::posture::Move;

    const SPEED: f32 = 0.5;

    fn module(m: u8) -> ModuleId {
        ModuleId::new(m).unwrap()
    }

    fn planner() -> Planner {
        let mut posture = Posture::new();
        posture.push(Move { module: module(2), target: 0.5, speed: SPEED, accel: 3.0 }).unwrap();
        posture.push(Move { module: module(1), target: 0.3, speed: SPEED, accel: 1.0 }).unwrap();
        let mut p = Planner::new();
        posture.set_param(Axis::Pitch, param::GOVERNOR_GAIN, 10.0).unwrap();
        p.start(posture, 3, Lie::Upright);
        p
    }

    fn period(p: &mut Planner, now: f32, joints: &[JointView]) -> std::vec::Vec<Message> {
        let mut out = std::vec::Vec::new();
        p.on_period(now, joints, &mut |m| out.push(m));
        out
    }

    fn answer(p: &mut Planner, requests: &[Message], speed_limit: f32) {
        for r in requests {
            let Message::ParamRequest(r) = r else { panic!("{r:?}") };
            p.on_param_response(&crate::tests::ok_answer(r, speed_limit).unwrap());
        }
    }

    fn targets(msgs: &[Message]) -> std::vec::Vec<(u8, f32)> {
        msgs.iter()
            .map(|m| match m {
                Message::Setpoint(Setpoint { dest: Destination::Module(d), position, .. }) => {
                    (d.get(), position.to_si())
                }
                other => panic!("{other:?}"),
            })
            .collect()
    }

    #[test]
    fn each_move_waits_for_the_previous_ones_predicted_settle() {
        let mut p = planner();
        let joints = [JointView::UNHEARD; 3];
        let asked = period(&mut p, 0.0, &joints);
        assert_eq!(asked.len(), 3 + 4, "the posture's parameter everywhere, the shaper's per moving joint");
        assert_eq!(p.status(), Status::Configuring);
        answer(&mut p, &asked, 1.0);
        let first = period(&mut p, 0.01, &joints);
        assert_eq!(targets(&first).len(), 1);
        assert_eq!(targets(&first)[0].0, 2);
        assert!((targets(&first)[0].1 - 0.5).abs() < 1e-3);
        let limits =
            JointConfig { accel_limit: 3.0, speed_limit: 1.0, ..JointConfig::default() }.shaper(Some(SPEED));
        let settle = Shaper::plan(0.0, 0.0, 0.5, limits).settle_time(SETTLE_BAND);
        let at = p.log()[0].settle_at.unwrap();
        assert!((at - (0.01 + settle)).abs() < 1e-6);
        assert!(period(&mut p, at - 0.01, &joints).is_empty(), "not before the predicted settle");
        let second = period(&mut p, at, &joints);
        assert_eq!(targets(&second).len(), 1);
        assert_eq!(targets(&second)[0].0, 1);
        assert_eq!(p.status(), Status::Settling);
        // The joints arrive: the posture is done once the last one's prediction has passed.
        let mut arrived = joints;
        arrived[1].angle[1] = Fixed16::saturating_from_si(0.5).value;
        arrived[0].angle[1] = Fixed16::saturating_from_si(0.3).value;
        let done_at = p.log()[1].settle_at.unwrap();
        let _ = period(&mut p, done_at - 0.01, &arrived);
        assert_eq!(p.status(), Status::Settling);
        let _ = period(&mut p, done_at, &arrived);
        assert_eq!(p.status(), Status::Done);
        assert!(p.log().iter().all(|l| l.settled_at.is_some()));
    }

    /// Runs `p` on ideal joints (each at its last target at once) from `from` for `seconds`,
    /// answering every request; returns the moves sent, in order, and the other frames.
    fn run_ideal(
        p: &mut Planner,
        joints: &mut [JointView],
        from: f32,
        seconds: f32,
    ) -> (std::vec::Vec<(u8, f32)>, std::vec::Vec<Message>) {
        let (mut moves, mut other) = (std::vec::Vec::new(), std::vec::Vec::new());
        for k in 0..(seconds / 0.01) as usize {
            let msgs = period(p, from + k as f32 * 0.01, joints);
            let (requests, rest): (std::vec::Vec<_>, std::vec::Vec<_>) =
                msgs.into_iter().partition(|m| matches!(m, Message::ParamRequest(_)));
            answer(p, &requests, 1.0);
            for m in rest {
                if let Message::Setpoint(s) = &m {
                    let Destination::Module(d) = s.dest else { panic!() };
                    joints[d.index()].angle[1] = s.position;
                    moves.push((d.get(), s.position.to_si()));
                } else {
                    other.push(m);
                }
            }
        }
        (moves, other)
    }

    #[test]
    fn a_released_posture_comes_back_in_reverse_and_reloads_the_boot_parameters() {
        let mut p = planner();
        let mut joints = [JointView::UNHEARD; 3];
        let (out, _) = run_ideal(&mut p, &mut joints, 0.0, 5.0);
        assert_eq!(p.status(), Status::Done);
        assert_eq!(out.iter().map(|m| m.0).collect::<std::vec::Vec<_>>(), [2, 1]);
        assert!(p.release(3));
        let (back, other) = run_ideal(&mut p, &mut joints, 5.0, 5.0);
        assert_eq!(back.iter().map(|m| m.0).collect::<std::vec::Vec<_>>(), [1, 2], "the last move first");
        assert!(back.iter().all(|m| m.1 == 0.0), "{back:?}");
        let reloads: std::vec::Vec<_> = other
            .iter()
            .filter(|m| matches!(m, Message::NodeCommand(c) if c.command == Command::LoadDefaults(AxisMask::PITCH)))
            .collect();
        assert_eq!(reloads.len(), 1, "once, after the joints are back: {other:?}");
        assert_eq!(p.status(), Status::Released);
        // Nothing ran, or the robot rolled since: nothing to release.
        assert!(!Planner::new().release(3));
        p.on_roll();
        assert!(!p.release(3));
    }

    #[test]
    fn the_configuration_is_spread_over_periods() {
        let mut posture = Posture::new();
        for id in [param::GOVERNOR_GAIN, param::SPD_KP_MIN, param::SPD_KP_MAX] {
            posture.set_param(Axis::Pitch, id, 1.0).unwrap();
        }
        posture.push(Move { module: module(1), target: 0.3, speed: SPEED, accel: 1.0 }).unwrap();
        let mut p = Planner::new();
        p.start(posture, 10, Lie::Upright);
        let joints = [JointView::UNHEARD; 10];
        let sent: std::vec::Vec<usize> =
            (0..6).map(|k| period(&mut p, k as f32 * 0.01, &joints).len()).collect();
        // Three parameters on ten joints and the moving joint's two: 32 requests, 8 a period.
        assert_eq!(sent, [8, 8, 8, 8, 0, 0]);
        assert_eq!(p.status(), Status::Configuring);
    }

    #[test]
    fn a_fault_stops_the_sequence() {
        let mut p = planner();
        let mut joints = [JointView::UNHEARD; 3];
        let asked = period(&mut p, 0.0, &joints);
        answer(&mut p, &asked, 1.0);
        assert_eq!(targets(&period(&mut p, 0.01, &joints)).len(), 1);
        let mut stuck = FaultSet::EMPTY;
        stuck.insert(Fault::Stuck);
        joints[1].faults[Axis::Pitch.index()] = stuck;
        assert!(period(&mut p, 100.0, &joints).is_empty(), "no further move");
        assert_eq!(p.status(), Status::Aborted(Abort::Fault { module: module(2), faults: stuck }));
    }

    #[test]
    fn a_silent_or_refusing_joint_stops_it_before_anything_moves() {
        let mut p = planner();
        let joints = [JointView::UNHEARD; 3];
        let mut sent = 0;
        for k in 0..100 {
            sent += period(&mut p, k as f32 * 0.01, &joints).len();
        }
        assert_eq!(sent, 7 * TRIES as usize, "each request sent three times");
        assert_eq!(p.status(), Status::Aborted(Abort::NoAnswer { module: module(1) }));

        let mut p = planner();
        let _ = period(&mut p, 0.0, &joints);
        let status = ParamStatus::OutOfRange;
        let param = param::ACCEL_LIMIT;
        p.on_param_response(&ParamResponse {
            source: module(1),
            axis: Axis::Pitch,
            param,
            write: true,
            status,
            value: 4.0,
        });
        assert_eq!(p.status(), Status::Aborted(Abort::Refused { module: module(1), status }));
        assert!(period(&mut p, 1.0, &joints).is_empty());
    }
}
