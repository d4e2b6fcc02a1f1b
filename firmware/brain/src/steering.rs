//! Line-of-sight steering of the serpenoid (Liljebäck et al., "Path following control of planar
//! snake robots using a cascaded approach", IEEE TCST 2012): the body heads for the point
//! `lookahead` ahead on the commanded line, and the heading error turns it through the joint
//! offset, which bends every joint the same way: a positive offset turns the body clockwise seen
//! from above (towards −y), as measured in the loop.
//!
//! The heading is the direction of the centre of mass's velocity, from the estimator's body
//! states, low-passed: the undulation sways that velocity from side to side once per gait period,
//! and the steering must not follow the sway.

use micromath::F32Ext;

/// How the serpenoid steers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steering {
    /// Look-ahead distance Δ, m: the heading wanted at lateral error `e` is `−atan(e / Δ)`.
    pub lookahead: f32,
    /// Joint offset per rad of heading error.
    pub gain: f32,
    /// Largest offset, rad.
    pub max_offset: f32,
    /// Time constant of the velocity's low-pass, s.
    pub filter_s: f32,
    /// Below this filtered speed, m/s, the heading is unknown and the offset holds.
    pub min_speed: f32,
}

impl Default for Steering {
    /// Measured in the loop (`docs/sil.md`, Steering).
    fn default() -> Self {
        Self { lookahead: 2.0, gain: 0.5, max_offset: 0.2, filter_s: 2.0, min_speed: 0.03 }
    }
}

/// The steering's state: when it last ran, the filtered centre-of-mass velocity and the offset in
/// force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Steerer {
    at: Option<f32>,
    velocity: Option<[f32; 2]>,
    offset: f32,
}

impl Steerer {
    /// Takes the centre of mass's lateral position and velocity `[vx, vy]` (m, m/s) at `t` seconds
    /// and returns the joint offset, rad. A time before the last update changes nothing.
    pub fn update(&mut self, s: &Steering, t: f32, lateral: f32, velocity: [f32; 2]) -> f32 {
        let dt = self.at.map_or(0.0, |at| t - at);
        if dt < 0.0 {
            return self.offset;
        }
        self.at = Some(t);
        let a = dt / (s.filter_s + dt);
        let [vx, vy] = match self.velocity {
            Some([x, y]) => [x + a * (velocity[0] - x), y + a * (velocity[1] - y)],
            None => velocity,
        };
        self.velocity = Some([vx, vy]);
        if F32Ext::sqrt(vx * vx + vy * vy) >= s.min_speed {
            let heading = F32Ext::atan2(vy, vx);
            let wanted = F32Ext::atan(-lateral / s.lookahead);
            self.offset = (s.gain * (heading - wanted)).clamp(-s.max_offset, s.max_offset);
        }
        self.offset
    }

    /// The offset in force, rad.
    pub fn offset(&self) -> f32 {
        self.offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_turns_back_towards_the_line_and_saturates() {
        let s = Steering::default();
        // Left of the line (y > 0), heading along it: turn right, a positive offset.
        let mut st = Steerer::default();
        let off = st.update(&s, 0.0, 0.5, [0.2, 0.0]);
        // micromath's atan is good to a few thousandths.
        assert!((off - s.gain * (0.5 / s.lookahead).atan()).abs() < 2e-3, "{off}");
        // Heading away from the line fast: the largest offset, no more.
        let mut st = Steerer::default();
        assert_eq!(st.update(&s, 0.0, 2.0, [0.1, 0.1]), s.max_offset);
        let mut st = Steerer::default();
        assert_eq!(st.update(&s, 0.0, -2.0, [0.1, -0.1]), -s.max_offset);
        // On the line, along it: no offset.
        let mut st = Steerer::default();
        assert!(st.update(&s, 0.0, 0.0, [0.2, 0.0]).abs() < 1e-6);
    }

    #[test]
    fn the_sway_is_filtered_and_rest_holds_the_offset() {
        let s = Steering::default();
        let mut st = Steerer::default();
        st.update(&s, 0.0, 0.0, [0.2, 0.0]);
        // A sideways sway at the gait's 0.25 Hz that averages to zero moves the offset less than
        // half as much as it would unfiltered.
        let mut worst = 0.0f32;
        let mut t = 0.0;
        for k in 0..800 {
            t += 0.01;
            let vy = 0.1 * (core::f32::consts::TAU * k as f32 / 400.0).sin();
            worst = worst.max(st.update(&s, t, 0.0, [0.2, vy]).abs());
        }
        let unfiltered = s.gain * (0.1f32 / 0.2).atan();
        assert!(worst < unfiltered / 2.0, "{worst} against {unfiltered}");
        // At rest the heading is unknown: once the filtered speed has decayed, the offset holds
        // wherever the robot lies.
        for _ in 0..1000 {
            t += 0.01;
            st.update(&s, t, 0.0, [0.0, 0.0]);
        }
        let held = st.offset();
        for _ in 0..1000 {
            t += 0.01;
            st.update(&s, t, 1.0, [0.0, 0.0]);
        }
        assert_eq!(st.offset(), held);
    }
}
