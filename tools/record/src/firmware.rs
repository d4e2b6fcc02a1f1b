//! The firmware's side of a run in the loop: each joint's command, mode, faults and limiters, the
//! robot bus's load and the brain's lie. Watched after every physics step, so an event carries the
//! millisecond it happened in; the plant and the series are kept every [`SAMPLE_S`].

use snake_protocol::{Axis, FaultSet, Limit, LimitSet, Mode, ModuleId};
use snake_sil::Sil;

use super::{Level, Recorder, joint_path};

/// How often the plant and the series are kept, s of sim time: the plots' 20 ms.
pub const SAMPLE_S: f64 = 0.02;

/// What the last sample saw, to record only changes as events.
#[derive(Debug, Default)]
pub struct FirmwareWatch {
    axes: Vec<[(Mode, FaultSet, LimitSet); 2]>,
    busy_s: f64,
    /// When the plant was last kept, s.
    kept: Option<f64>,
    lie: Option<snake_brain::Lie>,
}

impl FirmwareWatch {
    /// Keeps `sil`'s plant and what its firmware did since the last call.
    pub fn sample(&mut self, recorder: &mut Recorder, sil: &Sil) {
        let t = sil.sim().time();
        let keep = self.kept.is_none_or(|k| t - k >= SAMPLE_S - 1e-9);
        for (j, node) in sil.nodes().enumerate() {
            if self.axes.len() <= j {
                self.axes.push([(Mode::Off, FaultSet::EMPTY, LimitSet::EMPTY); 2]);
            }
            for (a, axis) in [Axis::Yaw, Axis::Pitch].into_iter().enumerate() {
                let joint = node.joint(axis);
                let path = || joint_path(j, axis);
                if keep && joint.mode() == Mode::Position {
                    recorder.scalar(&format!("{}/command", path()), t, f64::from(joint.shaper().target()));
                }
                let now = (joint.mode(), joint.faults(), joint.limits());
                let Some(before) = self.axes.get_mut(j).and_then(|s| s.get_mut(a)) else { continue };
                if now.0 != before.0 {
                    recorder.event(t, path(), Level::Info, format!("mode {:?}", now.0));
                }
                let module = ModuleId::at_index(j).map_or(0, ModuleId::get);
                for fault in now.1.since(before.1).iter() {
                    recorder.event(t, path(), Level::Warn, format!("module {module} {axis:?} {fault:?}"));
                }
                // The brain took the joint back (after a fall, or a stall at the start).
                for fault in before.1.since(now.1).iter() {
                    recorder.event(
                        t,
                        path(),
                        Level::Info,
                        format!("module {module} {axis:?} {fault:?} cleared"),
                    );
                }
                let engaged = now.2.bits() & !before.2.bits();
                for limit in Limit::ALL.into_iter().filter(|l| engaged & 1 << *l as u8 != 0) {
                    recorder.event(t, path(), Level::Debug, format!("{limit:?} limit"));
                }
                *before = now;
            }
        }
        if keep {
            recorder.plant(sil.sim());
            let busy_s = sil.robot_bus().stats().busy_s;
            if let Some(k) = self.kept.filter(|k| t > *k) {
                recorder.scalar("bus/robot/load", t, (busy_s - self.busy_s) / (t - k));
            }
            (self.busy_s, self.kept) = (busy_s, Some(t));
        }
        let lie = sil.brain().lie();
        if self.lie != Some(lie) {
            recorder.event(t, "brain", Level::Info, format!("lying {lie:?}"));
            self.lie = Some(lie);
        }
    }
}
