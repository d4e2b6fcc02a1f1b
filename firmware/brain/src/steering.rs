//! Line-of-sight steering of the serpenoid (Liljebäck et al., "Path following control of planar
//! snake robots using a cascaded approach", IEEE TCST 2012): the body heads for the point
//! `lookahead` ahead on the commanded line, and the heading error turns it through the joint
//! offset, which bends every joint the same way: a positive offset turns the body clockwise seen
//! from above (towards −y), as measured in the loop.
//!
//! The heading is the direction of the centre of mass's velocity, from the estimator's body
//! states, low-passed: the undulation sways that velocity from side to side once per gait period,
//! and the steering must not follow the sway.
//!
//! The commanded path is a line or an arc from where the robot starts, heading along +x. The body
//! states give the lateral position `y` but not `x`, so the steerer dead-reckons `x` from the
//! velocities. On an arc the wanted heading is the path's own plus the look-ahead's correction,
//! and a feed-forward offset for the arc's curvature bends the body into the turn, so the
//! line-of-sight term only corrects. A turn may take more offset than the joints' range leaves the
//! wave; the wave's amplitude then gives way ([`Steering::angle`]).

use core::f32::consts::FRAC_PI_2;

use micromath::F32Ext;
use snake_protocol::gait::Serpenoid;

use crate::roles::wrap;

/// The path the serpenoid follows, in the frame where the robot starts at the origin heading
/// along +x.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Path {
    /// The x axis.
    #[default]
    Line,
    /// A circle through the origin tangent to +x: radius in m, positive turning left
    /// (counter-clockwise seen from above), its centre at `(0, radius)`.
    Arc {
        /// Radius, m (|radius| well above the body's length).
        radius: f32,
    },
}

impl Path {
    /// For a point `(x, y)`: the cross-track error (m, positive to the left of the path's
    /// direction) and the path's heading at its nearest point (rad).
    pub fn track(&self, x: f32, y: f32) -> (f32, f32) {
        match *self {
            Path::Line => (y, 0.0),
            Path::Arc { radius } => {
                let (dx, dy) = (x, y - radius);
                let d = distance(dx, dy);
                let side = if radius >= 0.0 { 1.0 } else { -1.0 };
                // At the centre every point of the circle is nearest: the start's tangent.
                let heading = if d > 1e-6 { F32Ext::atan2(dy, dx) + side * FRAC_PI_2 } else { 0.0 };
                (side * (F32Ext::abs(radius) - d), wrap(heading))
            }
        }
    }

    /// The path's curvature, 1/m (positive turning left).
    pub fn curvature(&self) -> f32 {
        match *self {
            Path::Line => 0.0,
            Path::Arc { radius } => 1.0 / radius,
        }
    }
}

/// `√(dx² + dy²)` to f32 precision: micromath's square root is a few per cent off, a few
/// centimetres on a 3 m arc, so two Newton steps refine it.
fn distance(dx: f32, dy: f32) -> f32 {
    let sq = dx * dx + dy * dy;
    if sq <= 0.0 {
        return 0.0;
    }
    let mut d = F32Ext::sqrt(sq);
    d = 0.5 * (d + sq / d);
    0.5 * (d + sq / d)
}

/// Why a path did not parse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathError;

impl core::fmt::Display for PathError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(
            "expected `straight` or `arc:RADIUS_M` (metres, negative turning right, |RADIUS_M| at least 0.5)",
        )
    }
}

impl core::error::Error for PathError {}

impl core::fmt::Display for Path {
    /// As [`Path::from_str`](core::str::FromStr) reads it.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Path::Line => f.write_str("straight"),
            Path::Arc { radius } => write!(f, "arc:{radius}"),
        }
    }
}

impl core::str::FromStr for Path {
    type Err = PathError;

    /// `straight`, or `arc:RADIUS_M` (`arc:4`, `arc:-4` turns right).
    fn from_str(s: &str) -> Result<Self, PathError> {
        match s.strip_prefix("arc:") {
            None if s == "straight" => Ok(Path::Line),
            Some(r) => r
                .parse::<f32>()
                .ok()
                .filter(|r| r.is_finite() && F32Ext::abs(*r) >= 0.5)
                .map(|radius| Path::Arc { radius })
                .ok_or(PathError),
            None => Err(PathError),
        }
    }
}

/// How the serpenoid steers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steering {
    /// Look-ahead distance Δ, m: the heading wanted at lateral error `e` is `−atan(e / Δ)`.
    pub lookahead: f32,
    /// Joint offset per rad of heading error.
    pub gain: f32,
    /// Largest offset on a line, rad: what the range leaves the wave.
    pub max_offset: f32,
    /// Largest offset on an arc, rad: beyond what the range leaves the wave, whose amplitude then
    /// gives way ([`Steering::angle`]). On unseen-1 (μ 5.5) the body turns into a left arc only
    /// slowly: at 0.2 rad the 5-module robot on wheels ended 0.41 m outside it. On a line the
    /// cut wave only slowed the robot (9 modules, fast ground, 250 s: 30.6 m against 45.3 m).
    pub max_arc_offset: f32,
    /// Time constant of the velocity's low-pass, s.
    pub filter_s: f32,
    /// Below this filtered speed, m/s, the heading is unknown and the offset holds.
    pub min_speed: f32,
    /// Joint offset per 1/m of the path's curvature, rad m: the feed-forward that holds the body
    /// on an arc (negative: a left turn wants a negative offset).
    pub curve_offset: f32,
    /// The largest angle the steered wave may ask of a joint, rad: inside the joints' range,
    /// beyond which a position target is refused. An offset past what it leaves the wave takes
    /// its excess from the amplitude.
    pub reach: f32,
    /// The commanded path.
    pub path: Path,
}

impl Default for Steering {
    fn default() -> Self {
        Self::SERPENOID
    }
}

impl Steering {
    /// The serpenoid's, measured in the loop (`docs/sil.md`, Steering).
    pub const SERPENOID: Self = Self {
        lookahead: 2.0,
        gain: 0.5,
        max_offset: 0.2,
        max_arc_offset: 0.3,
        filter_s: 2.0,
        min_speed: 0.03,
        curve_offset: -0.2,
        // Half a degree inside the 42.5 deg range, for micromath's sine.
        reach: 42.0 * core::f32::consts::PI / 180.0,
        path: Path::Line,
    };

    /// The largest offset on the path.
    fn limit(&self) -> f32 {
        match self.path {
            Path::Line => self.max_offset,
            Path::Arc { .. } => self.max_arc_offset,
        }
    }

    /// Joint `j`'s angle at `t` seconds: `gait` bent by the steering's `offset`, its amplitude
    /// cut where amplitude and offsets together would pass [`Steering::reach`].
    pub fn angle(&self, gait: &Serpenoid, j: usize, t: f32, offset: f32) -> f32 {
        let room = self.reach - F32Ext::abs(offset + gait.offset_deg.to_radians());
        let amplitude_deg = gait.amplitude_deg.min(room.max(0.0).to_degrees());
        Serpenoid { amplitude_deg, ..*gait }.angle(j, t) + offset
    }
}

/// The steering's state: when it last ran, the dead-reckoned `x`, the filtered centre-of-mass
/// velocity and the offset in force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Steerer {
    at: Option<f32>,
    x: f32,
    velocity: Option<[f32; 2]>,
    /// The filtered heading of the last update, rad.
    heading: Option<f32>,
    offset: f32,
}

impl Steerer {
    /// Takes the centre of mass's lateral position and velocity `[vx, vy]` (m, m/s) at `t` seconds
    /// and returns the joint offset, rad. A time before the last update changes nothing.
    pub fn update(&mut self, s: &Steering, t: f32, lateral: f32, velocity: [f32; 2]) -> f32 {
        let feedforward = s.curve_offset * s.path.curvature();
        let dt = match self.at {
            Some(at) => t - at,
            // Before the heading is known, the arc's feed-forward alone bends the body into it.
            None => {
                self.offset = feedforward.clamp(-s.limit(), s.limit());
                0.0
            }
        };
        if dt < 0.0 {
            return self.offset;
        }
        self.at = Some(t);
        self.x += dt * velocity[0];
        let a = dt / (s.filter_s + dt);
        let [vx, vy] = match self.velocity {
            Some([x, y]) => [x + a * (velocity[0] - x), y + a * (velocity[1] - y)],
            None => velocity,
        };
        self.velocity = Some([vx, vy]);
        if F32Ext::sqrt(vx * vx + vy * vy) >= s.min_speed {
            // The low-pass lags a turning heading by its turn rate times its time constant: on an
            // arc that is added back, or the steering over-turns by the lag. On a line the wanted
            // heading stands still and the rate is the sway the filter let through: adding it
            // only made the body weave (N 9 fast: 4.366 m against 4.593 m in 20 s).
            let filtered = F32Ext::atan2(vy, vx);
            let turn = match self.heading {
                Some(h) if dt > 0.0 && s.path != Path::Line => wrap(filtered - h) / dt,
                _ => 0.0,
            };
            self.heading = Some(filtered);
            let heading = filtered + s.filter_s * turn;
            let (error, along) = s.path.track(self.x, lateral);
            // A body the start's forming wave pushes backwards heads away from the path to the
            // filter, and steering it round would turn it hard either way (wheels, N 5, unseen-1:
            // 0.2 rad right from 1.5 s on a left arc, 0.76 m off it in the end).
            if F32Ext::abs(wrap(heading - along)) > FRAC_PI_2 {
                return self.offset;
            }
            let wanted = along + F32Ext::atan(-error / s.lookahead);
            self.offset = (feedforward + s.gain * wrap(heading - wanted)).clamp(-s.limit(), s.limit());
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
    use core::f32::consts::PI;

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
    fn an_arc_gives_the_error_and_heading_of_its_nearest_point() {
        let left = Path::Arc { radius: 3.0 };
        let close = |a: (f32, f32), b: (f32, f32)| (a.0 - b.0).abs() < 2e-3 && (a.1 - b.1).abs() < 2e-3;
        assert!(close(left.track(0.0, 0.0), (0.0, 0.0)));
        // A quarter of the way round, at (3, 3), heading +y; half a metre outside is to the right.
        assert!(close(left.track(3.0, 3.0), (0.0, FRAC_PI_2)), "{:?}", left.track(3.0, 3.0));
        assert!(close(left.track(3.5, 3.0), (-0.5, FRAC_PI_2)));
        // Turning right, mirrored.
        let right = Path::Arc { radius: -3.0 };
        assert!(close(right.track(3.0, -3.0), (0.0, -FRAC_PI_2)));
        assert!(close(right.track(3.5, -3.0), (0.5, -FRAC_PI_2)));
        // Half way round the heading wraps to ±π.
        assert!((left.track(0.0, 6.0).1.abs() - PI).abs() < 2e-3);
        assert_eq!((Path::Line.track(1.0, -0.2), Path::Line.curvature()), ((-0.2, 0.0), 0.0));
    }

    #[test]
    fn paths_parse_and_bad_ones_say_why() {
        assert_eq!("straight".parse(), Ok(Path::Line));
        assert_eq!("arc:-4".parse(), Ok(Path::Arc { radius: -4.0 }));
        assert_eq!(Path::Arc { radius: 2.5 }.to_string().parse(), Ok(Path::Arc { radius: 2.5 }));
        for bad in ["arc:0.2", "arc:nan", "arc:", "circle", "arc:inf"] {
            assert_eq!(bad.parse::<Path>(), Err(PathError), "{bad}");
        }
    }

    #[test]
    fn on_an_arc_the_feedforward_turns_and_the_position_is_dead_reckoned() {
        let s = Steering { path: Path::Arc { radius: 3.0 }, curve_offset: -0.3, ..Steering::default() };
        let mut st = Steerer::default();
        // On the arc, heading along it: the feed-forward alone, a left turn.
        let off = st.update(&s, 0.0, 0.0, [0.2, 0.0]);
        assert!((off - (-0.1)).abs() < 2e-3, "{off}");
        // Ten seconds at 0.2 m/s along +x without turning: 2 m along, now 0.61 m outside the arc
        // (to its right), and the heading 0.59 rad right of the path's: it turns left hard.
        for k in 1..=1000 {
            st.update(&s, k as f32 * 0.01, 0.0, [0.2, 0.0]);
        }
        assert!((st.x - 2.0).abs() < 1e-3, "{}", st.x);
        assert_eq!(st.offset(), -s.max_arc_offset);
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

    #[test]
    fn a_body_pushed_backwards_is_not_steered() {
        let s = Steering { path: Path::Arc { radius: 4.0 }, ..Steering::default() };
        let mut st = Steerer::default();
        let feedforward = st.update(&s, 0.0, 0.0, [-0.05, 0.0]);
        assert!((feedforward - s.curve_offset / 4.0).abs() < 1e-6);
        // Still backwards and a little off the arc: the feed-forward holds.
        for k in 1..50 {
            assert_eq!(st.update(&s, k as f32 * 0.02, -0.01, [-0.05, -0.01]), feedforward);
        }
        // Once it heads along the path, it steers.
        for k in 50..500 {
            st.update(&s, k as f32 * 0.02, -0.01, [0.2, 0.0]);
        }
        assert_ne!(st.offset(), feedforward);
    }

    #[test]
    fn an_offset_beyond_the_range_takes_from_the_amplitude() {
        let (s, gait) = (Steering::default(), Serpenoid::default());
        let times = (0..300).map(|k| k as f32 * 0.01);
        let widest = |offset: f32| {
            times
                .clone()
                .flat_map(|t| (0..10).map(move |j| (j, t)))
                .fold(0.0f32, |most, (j, t)| most.max(F32Ext::abs(s.angle(&gait, j, t, offset))))
        };
        // Within the room the range leaves, the wave is only shifted.
        for (j, t) in [(0, 0.3), (3, 1.1), (7, 2.9)] {
            assert_eq!(s.angle(&gait, j, t, 0.1), gait.angle(j, t) + 0.1);
        }
        // Beyond it, no target passes the reach, and the wave is what the offset leaves.
        for offset in [0.25, -0.3] {
            let most = widest(offset);
            assert!(most <= s.reach + 1e-6 && most > s.reach - 1e-3, "{offset}: {most}");
        }
    }
}
