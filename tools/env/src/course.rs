//! The commanded direction: a straight line, or a circular arc whose heading changes as the robot
//! goes along it (thesis 5.1: straight and curved path commands).

use std::f32::consts::PI;

use rapier3d::math::Vector;
use serde::{Deserialize, Serialize};

use snake_sim::CommandedFrame;

/// The path the robot is commanded to follow, starting at the head's initial position.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Course {
    /// A straight line at `heading_deg` from the robot's initial heading.
    Straight {
        /// Heading, deg (0: straight ahead).
        heading_deg: f32,
    },
    /// A circular arc tangent to the robot's initial heading; positive radius turns left.
    Arc {
        /// Radius, m; its sign gives the side.
        radius_m: f32,
    },
}

impl Default for Course {
    fn default() -> Self {
        Course::Straight { heading_deg: 0.0 }
    }
}

impl Course {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            Course::Straight { heading_deg } if heading_deg.is_finite() => Ok(()),
            Course::Arc { radius_m } if radius_m.is_finite() && radius_m.abs() >= 0.5 => Ok(()),
            c => Err(format!("{c:?}: the heading must be finite and an arc's |radius| at least 0.5 m")),
        }
    }

    /// The commanded frame for a robot whose reference point (its central module) is at `p`, with
    /// the path starting at `start` heading along world x: x along the path's tangent at the
    /// path point nearest `p`, through that point.
    pub fn frame(&self, start: Vector, p: Vector) -> CommandedFrame {
        match *self {
            Course::Straight { heading_deg } => {
                CommandedFrame { origin: start, heading: heading_deg.to_radians() }
            }
            Course::Arc { radius_m } => {
                let centre = start + Vector::new(0.0, radius_m, 0.0);
                let out = Vector::new(p.x - centre.x, p.y - centre.y, 0.0);
                // At the centre every point is nearest: keep the initial tangent.
                let angle =
                    if out.length() > 1e-6 { out.y.atan2(out.x) } else { -radius_m.signum() * 0.5 * PI };
                let nearest = centre + radius_m.abs() * Vector::new(angle.cos(), angle.sin(), 0.0);
                CommandedFrame { origin: nearest, heading: angle + radius_m.signum() * 0.5 * PI }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arc_starts_along_the_initial_heading_and_turns_to_its_side() {
        let start = Vector::new(0.0, 0.0, 0.0);
        let left = Course::Arc { radius_m: 2.0 };
        let f = left.frame(start, start);
        assert!(f.heading.abs() < 1e-6 && f.origin.length() < 1e-6, "{f:?}");
        // A quarter of the way round the left turn the tangent points along +y.
        let f = left.frame(start, Vector::new(2.0, 2.0, 0.0));
        assert!((f.heading - 0.5 * PI).abs() < 1e-5, "{f:?}");
        assert!((f.origin - Vector::new(2.0, 2.0, 0.0)).length() < 1e-5);
        let right = Course::Arc { radius_m: -2.0 };
        let f = right.frame(start, Vector::new(2.0, -2.0, 0.0));
        assert!((f.heading + 0.5 * PI).abs() < 1e-5, "{f:?}");
    }

    #[test]
    fn a_point_off_the_arc_maps_to_the_nearest_point_on_it() {
        let f = Course::Arc { radius_m: 2.0 }.frame(Vector::ZERO, Vector::new(0.0, -0.5, 0.0));
        assert!(f.origin.length() < 1e-5 && f.heading.abs() < 1e-5, "{f:?}");
        assert!(Course::Arc { radius_m: 0.1 }.validate().is_err());
        assert!(Course::Straight { heading_deg: f32::NAN }.validate().is_err());
    }
}
