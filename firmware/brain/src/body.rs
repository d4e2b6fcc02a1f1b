//! The body's forward kinematics (nalgebra) and the static stability of a posture: before the
//! planner runs one, the brain checks that at every step of its sequence the centre of mass stands
//! over the wheels on the ground, with a margin.
//!
//! The model is quasi-static and lies in the body's vertical plane (the planner moves the pitch
//! axis with the yaw axis straight). After each move the heavier side of the moved joint keeps its
//! place and the lighter side turns (thesis section 5.2: the outer joints tip the light ends up).
//! Then the body, rigid at its new angles, settles on its wheels: while its centre of mass is not
//! over the wheels on the ground, it pivots on the end of those wheels nearer the centre of mass
//! until another axle touches. The first such turn after a move that pushed the lighter side into
//! the ground is the joint lifting the body on it (how an arch raises its middle); any other is the
//! body falling over an end axle.
//!
//! A posture is refused if, at any step, the centre of mass comes to rest less than `margin` inside
//! the ends of the wheels on the ground, or the body falls through more than `max_fall`. The
//! predicted rest agrees with the simulator within 3 mm in height on every shipped posture
//! (`tests/postures.rs`). Lateral stability needs no check here: with the yaw axis straight the
//! centre of mass is on the body's axis, half the wheel track inside both rows of wheels.

use heapless::Vec;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::MAX_JOINTS;
use crate::posture::Move;

/// Most modules: one more than joints.
const MAX_BODY: usize = MAX_JOINTS + 1;
/// A contact within this height of the ground touches it, m.
const TOUCH: f32 = 1e-3;

/// The robot's geometry and masses, as the stability check needs them. The defaults are the
/// simulator's robot (thesis table 3.1: 0.7 kg modules of 0.13 m diameter).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyGeometry {
    /// Distance between consecutive joints, m.
    pub link_length: f32,
    /// Distance between a module's front and rear axles, m.
    pub axle_spacing: f32,
    /// Depth of the axles below the module's axis, m (half its diameter).
    pub axle_depth: f32,
    /// Wheel radius, m.
    pub wheel_radius: f32,
    /// Mass of a module with its wheels, kg.
    pub module_mass: f32,
    /// Mass of one of its four wheels, kg (part of `module_mass`, at the axles).
    pub wheel_mass: f32,
    /// How far inside the ends of the support the centre of mass must stay, m.
    pub margin: f32,
    /// The largest fall over an end axle a posture may take, rad.
    pub max_fall: f32,
}

impl Default for BodyGeometry {
    fn default() -> Self {
        Self {
            link_length: 0.19,
            axle_spacing: 0.1,
            axle_depth: 0.065,
            wheel_radius: 0.025,
            module_mass: 0.7,
            wheel_mass: 0.02,
            // A quarter of the axle spacing: the shipped postures keep 0.23 m or more (tests).
            margin: 0.025,
            // A robot left standing on one module falls 20 deg onto its lifted end; settling
            // back onto the ground after arch-11's last move is 8.9 deg in this model, where the
            // simulator's body lies flat (the model keeps a side tilted that the ground holds up).
            max_fall: 15.0 * core::f32::consts::PI / 180.0,
        }
    }
}

/// How stable a posture is: the least margin of the centre of mass over the support in any step,
/// and the largest fall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stability {
    /// Least distance from the centre of mass to the nearer end of the support, m (negative: it is
    /// beyond the end, and the body falls).
    pub margin: f32,
    /// The step it happens at: 0 is the straight body before the first move, k the body after
    /// move k.
    pub step: usize,
    /// Largest angle the body falls through in one step, rad: how far it turns over the end of its
    /// support before it rests again.
    pub fall: f32,
}

impl Stability {
    /// Whether a posture this stable may run on `body`.
    pub fn holds(&self, body: &BodyGeometry) -> bool {
        self.margin >= body.margin && self.fall <= body.max_fall
    }
}

impl BodyGeometry {
    /// The pose of every module in the frame of the head (module 1) resting on its wheels, heading
    /// +x, for the joint angles `angles` (`[yaw, pitch]` per joint, rad): each module hangs off the
    /// rear anchor of the one in front, as the simulator builds the robot.
    pub fn module_poses(&self, angles: &[[f32; 2]]) -> Vec<Isometry3<f32>, MAX_BODY> {
        let half = Vector3::new(self.link_length / 2.0, 0.0, 0.0);
        let mut pose = Isometry3::translation(0.0, 0.0, self.axle_depth + self.wheel_radius);
        let mut poses = Vec::new();
        let _ = poses.push(pose);
        for &[yaw, pitch] in angles.iter().take(MAX_JOINTS) {
            let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch);
            let anchor = pose.translation.vector - pose.rotation * half;
            let rotation = pose.rotation * turn;
            pose = Isometry3::from_parts(Translation3::from(anchor - rotation * half), rotation);
            let _ = poses.push(pose);
        }
        poses
    }

    /// A module's centre of mass in its own frame: the shell on the axis, the wheels at the axles.
    fn centre_of_mass(&self) -> Point3<f32> {
        Point3::new(0.0, 0.0, -4.0 * self.wheel_mass * self.axle_depth / self.module_mass)
    }

    /// The stability of running `moves` in order on a straight robot of `modules` modules.
    pub fn stability(&self, modules: u8, moves: &[Move]) -> Stability {
        self.settle(modules, moves).0
    }

    /// Where every module comes to rest after `moves` (as [`stability`](Self::stability) runs
    /// them): poses in a frame on the ground (z up, the ground at z = 0), x along the body as it lay
    /// straight, the head's start at the origin.
    pub fn rest_poses(&self, modules: u8, moves: &[Move]) -> Vec<Isometry3<f32>, MAX_BODY> {
        let (_, head, poses) = self.settle(modules, moves);
        poses.iter().map(|p| head * p).collect()
    }

    /// Runs `moves` quasi-statically: the least margin, the head's pose at the end and the
    /// modules' poses in the head's frame.
    fn settle(
        &self,
        modules: u8,
        moves: &[Move],
    ) -> (Stability, Isometry3<f32>, Vec<Isometry3<f32>, MAX_BODY>) {
        let joints = usize::from(modules.saturating_sub(1)).min(MAX_JOINTS);
        let mut angles: Vec<[f32; 2], MAX_JOINTS> = (0..joints).map(|_| [0.0, 0.0]).collect();
        let mut head = Isometry3::identity();
        let mut poses = self.module_poses(&angles);
        let mut worst = Stability { margin: self.shape(&head, &poses).margin(), step: 0, fall: 0.0 };
        for (k, m) in moves.iter().enumerate() {
            let j = usize::from(m.module.get()) - 1;
            let Some(angle) = angles.get_mut(j) else { continue };
            angle[1] = m.target;
            let next = self.module_poses(&angles);
            // The heavier side keeps its place: the module on that side of the joint stays put.
            let front = j + 1;
            let anchor = if front >= usize::from(modules) - front { j } else { j + 1 };
            if let (Some(old), Some(new)) = (poses.get(anchor), next.get(anchor)) {
                head = head * old * new.inverse();
            }
            poses = next;
            // The joint pushed the moved side into the ground, which lifts the body on it: the
            // first turn, if there is one, is the joint's doing; any after it is the body falling.
            let mut shape = self.shape(&head, &poses);
            let mut pushed = shape.lowest() < -TOUCH;
            let mut fall = 0.0;
            for _ in 0..2 * MAX_BODY {
                head = Isometry3::translation(0.0, 0.0, -shape.lowest()) * head;
                shape = self.shape(&head, &poses);
                let Some((turn, angle)) = shape.tip() else { break };
                head = turn * head;
                shape = self.shape(&head, &poses);
                if !core::mem::take(&mut pushed) {
                    fall += angle;
                }
            }
            let margin = shape.margin();
            if margin < worst.margin {
                worst.margin = margin;
                worst.step = k + 1;
            }
            worst.fall = worst.fall.max(fall);
        }
        (worst, head, poses)
    }

    /// The axles and centre of mass in the vertical plane (x along the ground, z up) of the modules
    /// at `poses` in the head's frame, the head at `head` in the world.
    fn shape(&self, head: &Isometry3<f32>, poses: &[Isometry3<f32>]) -> Shape {
        let mut shape = Shape::default();
        let (mut moment, mut mass) = (Vector3::zeros(), 0.0);
        for pose in poses {
            let pose = head * pose;
            for x in [self.axle_spacing / 2.0, -self.axle_spacing / 2.0] {
                let axle = pose * Point3::new(x, 0.0, -self.axle_depth);
                let _ = shape.axles.push([axle.x, axle.z - self.wheel_radius]);
            }
            moment += (pose * self.centre_of_mass()).coords * self.module_mass;
            mass += self.module_mass;
        }
        shape.com = moment.x / mass;
        shape
    }
}

/// The body in its vertical plane: where each axle's wheels would touch the ground `[x, z]` (the
/// ground is z = 0) and the centre of mass's x.
#[derive(Debug, Default)]
struct Shape {
    axles: Vec<[f32; 2], { 2 * MAX_BODY }>,
    com: f32,
}

impl Shape {
    /// The lowest wheel's height above the ground.
    fn lowest(&self) -> f32 {
        self.axles.iter().map(|a| a[1]).fold(f32::INFINITY, f32::min)
    }

    /// When the centre of mass is not over the wheels on the ground: the turn that pivots the body
    /// on the end of those wheels nearer it, towards it, until another axle touches, and its angle.
    fn tip(&self) -> Option<(Isometry3<f32>, f32)> {
        let lowest = self.lowest();
        let (first, last) = self.support();
        let (toward, end) = if self.com > last {
            (1.0, last)
        } else if self.com < first {
            (-1.0, first)
        } else {
            return None;
        };
        // The axle on the centre of mass's side that the least turn brings down: the one of
        // least slope above the pivot.
        let slope = |a: &[f32; 2]| (a[1] - lowest) / ((a[0] - end) * toward);
        let next = self
            .axles
            .iter()
            .filter(|a| (a[0] - end) * toward > TOUCH)
            .min_by(|a, b| slope(a).total_cmp(&slope(b)))?;
        let dx = next[0] - end;
        let turn = UnitQuaternion::rotation_between(
            &Vector3::new(dx, 0.0, next[1] - lowest),
            &Vector3::new(dx, 0.0, 0.0),
        )?;
        let pivot = Translation3::new(end, 0.0, lowest);
        Some((pivot * turn * pivot.inverse(), turn.angle()))
    }

    /// The span along x of the wheels on the ground (the lowest): its two ends.
    fn support(&self) -> (f32, f32) {
        let low = self.lowest();
        let touching = self.axles.iter().filter(|a| a[1] - low < TOUCH).map(|a| a[0]);
        touching.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
    }

    /// How far inside the span of the wheels on the ground the centre of mass lies, m.
    fn margin(&self) -> f32 {
        let (lo, hi) = self.support();
        (self.com - lo).min(hi - self.com)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snake_protocol::ModuleId;

    fn mv(module: u8, deg: f32) -> Move {
        Move { module: ModuleId::new(module).unwrap(), target: deg.to_radians(), speed: 0.2, accel: 0.5 }
    }

    #[test]
    fn a_straight_body_stands_on_its_end_axles() {
        let g = BodyGeometry::default();
        let s = g.stability(7, &[]);
        // The centre of mass halfway along, 3 links and half an axle spacing from either end axle.
        assert!((s.margin - (3.0 * 0.19 + 0.05)).abs() < 1e-4, "{s:?}");
        let poses = g.module_poses(&[[0.0, 0.0]; 6]);
        assert_eq!(poses.len(), 7);
        assert!((poses[6].translation.x + 6.0 * 0.19).abs() < 1e-5);
    }

    #[test]
    fn the_chain_hangs_each_module_off_the_rear_anchor() {
        let g = BodyGeometry::default();
        // A 90 deg yaw at joint 1: module 2's centre half a link behind the anchor, to the side.
        let poses = g.module_poses(&[[core::f32::consts::FRAC_PI_2, 0.0]]);
        let p = poses[1].translation.vector;
        assert!((p.x + 0.095).abs() < 1e-5 && (p.y + 0.095).abs() < 1e-5, "{p:?}");
        // Positive pitch turns the next module's nose down: its centre rises behind the joint.
        let poses = g.module_poses(&[[0.0, 0.3]]);
        assert!(poses[1].translation.z > g.axle_depth + g.wheel_radius);
    }

    #[test]
    fn raising_a_light_end_keeps_the_heavy_side_down() {
        let g = BodyGeometry::default();
        // Joint 1 of 7 lifts the head (positive pitch raises the front of the joint); the six
        // modules behind rest where they were, the centre of mass well inside them.
        let s = g.stability(7, &[mv(1, 30.0)]);
        assert!((0.4..0.45).contains(&s.margin), "{s:?}");
    }

    #[test]
    fn an_arch_pivots_its_ends_down_and_stands() {
        let g = BodyGeometry::default();
        // arch-7: the outer joints tip the ends up, then the crest joints fold down, which pushes
        // the ends back to the ground and lifts the middle.
        let arch = [mv(2, 20.0), mv(5, 20.0), mv(3, -20.0), mv(4, -20.0)];
        let s = g.stability(7, &arch);
        assert!(s.margin > 0.2 && s.fall == 0.0, "{s:?}");
    }

    #[test]
    fn a_robot_left_standing_on_one_module_falls() {
        let g = BodyGeometry::default();
        // Six modules: the front two lifted, then joint 3 lifts the rear three: the body stands on
        // module 3's axles with its centre of mass behind them.
        // It falls back 20 deg onto its rear wheels.
        let s = g.stability(6, &[mv(2, 40.0), mv(3, 40.0)]);
        assert!((s.fall.to_degrees() - 20.0).abs() < 0.1, "{s:?}");
        assert!(!s.holds(&g));
        // On five modules the same moves leave it on module 3 with the centre of mass between its
        // axles, 0.05 m from each: standing, without a fall.
        let s = g.stability(5, &[mv(2, 40.0), mv(3, 40.0)]);
        assert!((s.margin - 0.05).abs() < 1e-3 && s.fall == 0.0, "{s:?}");
        assert!(s.holds(&g));
    }
}
