//! The command shaper: turns a step in the position setpoint into a time-optimal profile under speed
//! and acceleration limits, from any current position and speed, retargetable at any time.
//!
//! The profile has three constant-acceleration segments: reach the peak speed (accelerating, or
//! braking when the start is faster than the limit, or reversing when the start moves away), cruise,
//! and brake to rest on the target. Position is S-shaped and speed triangular or trapezoidal (thesis
//! figs. 5.35, 5.36). When the target lies inside the stopping distance, the profile overshoots as
//! little as physics allows and comes back. Because the profile is closed-form, the shaper knows
//! exactly when it will arrive; [`Shaper::settle_time`] is what the planner sequences on.

use crate::math::{abs, max, min, sign, sqrt};

/// The shaper's limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShaperLimits {
    /// Peak speed, rad/s (positive).
    pub speed: f32,
    /// Acceleration, rad/s² (positive).
    pub accel: f32,
}

/// Shaped reference at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// Position, rad.
    pub position: f32,
    /// Speed, rad/s.
    pub speed: f32,
    /// Acceleration, rad/s².
    pub accel: f32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Segment {
    duration: f32,
    accel: f32,
}

/// A planned profile and the time elapsed along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaper {
    start: Reference,
    segments: [Segment; 3],
    /// The segments' total duration, summed once at planning.
    total: f32,
    target: f32,
    elapsed: f32,
}

impl Shaper {
    /// A shaper at rest at `position`.
    pub fn at_rest(position: f32) -> Self {
        Self {
            start: Reference { position, speed: 0.0, accel: 0.0 },
            segments: [Segment::default(); 3],
            total: 0.0,
            target: position,
            elapsed: 0.0,
        }
    }

    /// Plans from the current reference to rest at `target`.
    pub fn retarget(&mut self, target: f32, limits: ShaperLimits) {
        let now = self.reference();
        *self = Self::plan(now.position, now.speed, target, limits);
    }

    /// Plans from an explicit state (for a bumpless start from the measured joint state). An
    /// acceleration of zero turns shaping off: the reference steps to the target.
    pub fn plan(position: f32, speed: f32, target: f32, limits: ShaperLimits) -> Self {
        if limits.accel == 0.0 && target.is_finite() {
            return Self::at_rest(target);
        }
        let a = abs(limits.accel);
        let vmax = abs(limits.speed);
        let sane = [position, speed, target, a, vmax].iter().all(|v| v.is_finite()) && a > 0.0 && vmax > 0.0;
        if !sane {
            return Self::at_rest(if position.is_finite() { position } else { 0.0 });
        }
        let distance = target - position;
        let stopping = speed * abs(speed) / (2.0 * a);
        // Work in the frame where the final approach is positive.
        let dir = if distance - stopping >= 0.0 { 1.0 } else { -1.0 };
        let (v0, d) = (dir * speed, dir * distance);
        let peak = if v0 > vmax { vmax } else { min(sqrt(max(a * d + 0.5 * v0 * v0, 0.0)), vmax) };
        let a1 = if peak >= v0 { a } else { -a };
        let d1 = (peak * peak - v0 * v0) / (2.0 * a1);
        let d3 = peak * peak / (2.0 * a);
        let cruise = max(d - d1 - d3, 0.0);
        let segments = [
            Segment { duration: abs(peak - v0) / a, accel: dir * a1 },
            Segment { duration: if peak > 0.0 { cruise / peak } else { 0.0 }, accel: 0.0 },
            Segment { duration: peak / a, accel: -dir * a },
        ];
        let total = segments.iter().map(|s| s.duration).sum();
        Self { start: Reference { position, speed, accel: 0.0 }, segments, total, target, elapsed: 0.0 }
    }

    /// Advances by `dt` and returns the reference there.
    pub fn step(&mut self, dt: f32) -> Reference {
        self.elapsed += dt;
        self.reference()
    }

    /// The target.
    pub fn target(&self) -> f32 {
        self.target
    }

    /// Total duration of the plan from its start.
    fn duration(&self) -> f32 {
        self.total
    }

    /// Whether the profile has arrived.
    pub fn done(&self) -> bool {
        self.elapsed >= self.duration()
    }

    /// The reference at the current time.
    pub fn reference(&self) -> Reference {
        if self.done() {
            return Reference { position: self.target, speed: 0.0, accel: 0.0 };
        }
        let mut t = self.elapsed;
        let (mut p, mut v) = (self.start.position, self.start.speed);
        for seg in &self.segments {
            let dt = min(t, seg.duration);
            p += v * dt + 0.5 * seg.accel * dt * dt;
            v += seg.accel * dt;
            if t <= seg.duration {
                return Reference { position: p, speed: v, accel: seg.accel };
            }
            t -= seg.duration;
        }
        Reference { position: self.target, speed: 0.0, accel: 0.0 }
    }

    /// Seconds from now until the reference is within `tolerance` of the target for good.
    pub fn settle_time(&self, tolerance: f32) -> f32 {
        let total = self.duration();
        // The final approach runs in the direction opposite to the last segment's braking.
        let dir = -sign(self.segments[2].accel);
        if dir == 0.0 {
            return 0.0;
        }
        // Walk back from the end. In the approach frame, the distance still to go at time `tau`
        // before a segment's end is `r(tau) = r_end + u tau - alpha tau² / 2`; the answer is the
        // first `tau`, counting back, where |r| reaches the tolerance.
        let (mut end, mut r_end, mut u) = (total, 0.0f32, 0.0f32);
        for seg in self.segments.iter().rev() {
            let alpha = dir * seg.accel;
            let dur = seg.duration;
            let crossing = [tolerance, -tolerance]
                .iter()
                .filter_map(|g| first_root(0.5 * alpha, -u, g - r_end, dur))
                .reduce(f32::min);
            if let Some(tau) = crossing {
                return max(end - tau - self.elapsed, 0.0);
            }
            r_end += u * dur - 0.5 * alpha * dur * dur;
            u -= alpha * dur;
            end -= dur;
        }
        0.0
    }
}

/// The smallest root in `[0, max]` of `a t² + b t + c = 0`.
fn first_root(a: f32, b: f32, c: f32, max: f32) -> Option<f32> {
    let in_range = |t: f32| (t.is_finite() && (0.0..=max).contains(&t)).then_some(t);
    if abs(a) < 1e-9 {
        return if abs(b) < 1e-12 { None } else { in_range(-c / b) };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    let root = sqrt(disc);
    let (t1, t2) = ((-b - root) / (2.0 * a), (-b + root) / (2.0 * a));
    let (lo, hi) = if t1 <= t2 { (t1, t2) } else { (t2, t1) };
    in_range(lo).or_else(|| in_range(hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const DT: f32 = 0.001;

    fn sample(shaper: &mut Shaper, seconds: f32) -> Vec<Reference> {
        (0..(seconds / DT) as usize).map(|_| shaper.step(DT)).collect()
    }

    proptest! {
        #[test]
        fn profiles_respect_the_limits_from_any_start(
            p0 in -1.0f32..1.0, v0 in -2.0f32..2.0, target in -1.0f32..1.0,
            vmax in 0.1f32..2.0, accel in 0.5f32..50.0,
        ) {
            let limits = ShaperLimits { speed: vmax, accel };
            let mut s = Shaper::plan(p0, v0, target, limits);
            let total = s.settle_time(0.0);
            let trace = sample(&mut s, total + 0.1);
            let mut last = Reference { position: p0, speed: v0, accel: 0.0 };
            for r in &trace {
                prop_assert!(r.accel.abs() <= accel * 1.0001);
                // Speed stays within the limit, or (starting faster) only falls towards it.
                prop_assert!(r.speed.abs() <= vmax.max(v0.abs()) + 1e-3);
                // Consecutive samples agree with the acceleration bound.
                prop_assert!((r.speed - last.speed).abs() <= accel * DT * 1.01 + 1e-5);
                last = *r;
            }
            let end = trace.last().unwrap();
            prop_assert_eq!((end.position, end.speed), (target, 0.0));
        }

        #[test]
        fn retargeting_is_continuous(
            target in -1.0f32..1.0, second in -1.0f32..1.0, at in 0.0f32..1.0,
        ) {
            let limits = ShaperLimits { speed: 1.0, accel: 4.0 };
            let mut s = Shaper::at_rest(0.0);
            s.retarget(target, limits);
            let before = sample(&mut s, at).last().copied().unwrap_or_default();
            s.retarget(second, limits);
            let now = s.reference();
            prop_assert!((now.position - before.position).abs() < 1e-5 || at < DT);
            prop_assert!((now.speed - before.speed).abs() < 1e-5 || at < DT);
        }

        #[test]
        fn settle_time_is_when_the_reference_enters_the_band(
            v0 in -1.0f32..1.0, target in -0.8f32..0.8, tol in 0.001f32..0.05,
        ) {
            let mut s = Shaper::plan(0.0, v0, target, ShaperLimits { speed: 1.1, accel: 4.0 });
            let predicted = s.settle_time(tol);
            let trace = sample(&mut s, predicted + 1.0);
            let last_out = trace.iter().rposition(|r| (r.position - target).abs() > tol);
            let measured = last_out.map_or(0.0, |i| (i + 1) as f32 * DT);
            prop_assert!((measured - predicted).abs() <= 2.0 * DT, "measured {} predicted {}", measured, predicted);
        }
    }

    #[test]
    fn the_thesis_cases() {
        let limits = ShaperLimits { speed: 1.0, accel: 4.0 };
        // From rest, short move: triangular speed, peak below the limit.
        let mut s = Shaper::plan(0.0, 0.0, 0.1, limits);
        let peak = sample(&mut s, 1.0).iter().map(|r| r.speed).fold(0.0, f32::max);
        assert!((peak - (4.0f32 * 0.1).sqrt()).abs() < 1e-2, "peak {peak}");
        // Long move: trapezoidal, cruising at the limit.
        let mut s = Shaper::plan(0.0, 0.0, 1.0, limits);
        let peak = sample(&mut s, 2.0).iter().map(|r| r.speed).fold(0.0, f32::max);
        assert!((peak - 1.0).abs() < 1e-6);
        // Target inside the stopping distance: overshoot the least physics allows, then return.
        let mut s = Shaper::plan(0.0, 1.0, 0.05, limits);
        let far = sample(&mut s, 2.0).iter().map(|r| r.position).fold(f32::MIN, f32::max);
        assert!((far - 1.0 / 8.0).abs() < 1e-3, "turned at {far}");
        assert_eq!(s.reference().position, 0.05);
        // Zero acceleration turns shaping off.
        let s = Shaper::plan(0.0, 0.0, 0.3, ShaperLimits { speed: 1.0, accel: 0.0 });
        assert_eq!(s.reference().position, 0.3);
    }
}
