//! The fast ground model: no rapier contacts; each wheel's contact point gets a normal force and
//! each axle a friction constraint.
//!
//! Normal force: the thesis's spring-damper (eq. 3.1), `f_n = s(d) (k d + b d')`, with `s` a smooth
//! ramp over the 1e-4 m transition width of table 3.3. The spring is explicit, per wheel: stable
//! while `sqrt(k/m) dt < 2` for the contact mass `m`, so stiffness is capped at `m / dt²` (at dt
//! 1 ms the thesis surfaces are below the cap, at 5 ms the contact is softer than the thesis's and
//! penetration is reported). The damper is implicit, per axle: a vertical velocity motor of gain
//! `2b` in the axle's friction joint, its force capped at the springs' so the ground never pulls
//! a wheel down. Explicit, the damper had to be capped at `m / (2 dt)`, and a module's pitch
//! joint, which presses its wheels into the ground, saw a lighter load at the control rate than on
//! rapier's implicit contacts: its 1 kHz speed loop rang at a gain that holds on the wheeled model
//! (docs/sim.md, joint scale).
//!
//! Friction is anisotropic, as passive wheels make it: the coefficient is `rolling_resistance` along
//! the module axis, where the wheel rolls, and `mu` across it, where it slides; in between the
//! friction limit is the ellipse with those half-axes. Each axle's contact is tied to the ground by
//! a rapier joint with no locked axis and two zero-speed velocity motors, whose forces are capped at
//! the ellipse's radius times the normal load. The motors' frame turns each step to the direction of
//! maximum dissipation for the current sliding velocity (`-(μt² vt, μn² vn)`), so the friction is
//! that of the elliptic cone: opposite to the velocity when the coefficients are equal, almost purely
//! sideways for a wheel. The solver then does what Coulomb friction does: it holds the point still
//! while that takes less than the cap and slides at the cap beyond. An explicit friction force with
//! the thesis's 1e-3 m/s stick-slip velocity would be far too stiff for a millisecond step; the
//! constraint is implicit and stable at any step.

use rapier3d::prelude::*;

use crate::surface::Surface;

/// Transition width of the normal-force ramp, m (table 3.3).
const TRANSITION: f32 = 1e-4;
/// Damping gain of the friction motors, N s/m: large enough to act as a velocity constraint, the
/// force cap does the rest.
const FRICTION_GAIN: f32 = 1e6;

/// The contact model for one robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FastGround {
    stiffness: f32,
    damping: f32,
    mu: f32,
    rolling: f32,
}

impl FastGround {
    /// The model for `surface` with `points` contacts sharing `module_mass`, stepped every `dt`.
    /// Sliding uses the dynamic coefficient: the static one matters only below the thesis's 1e-3 m/s
    /// critical velocity, and rapier's own contacts (the reference model) have a single coefficient.
    pub fn new(surface: &Surface, rolling: f32, module_mass: f32, points: usize, dt: f32) -> Self {
        let contact_mass = module_mass / points as f32;
        Self {
            stiffness: surface.stiffness.min(contact_mass / (dt * dt)),
            damping: surface.damping,
            mu: surface.mu_dynamic,
            rolling,
        }
    }

    /// The spring's normal force (N) and the penetration (m) of a contact point at `point`; the
    /// ground is the plane z = 0.
    pub fn normal(&self, point: Vector) -> (f32, f32) {
        let depth = -point.z;
        if depth <= 0.0 {
            return (0.0, 0.0);
        }
        (smoothstep(depth / TRANSITION) * self.stiffness * depth, depth)
    }

    /// A friction joint for the contact point `local` of a module (`body1` = module, `body2` =
    /// ground).
    pub fn friction_joint(local: Vector) -> GenericJoint {
        GenericJointBuilder::new(JointAxesMask::empty())
            .local_anchor1(local)
            .motor_model(JointAxis::LinX, MotorModel::ForceBased)
            .motor_velocity(JointAxis::LinX, 0.0, FRICTION_GAIN)
            .motor_max_force(JointAxis::LinX, 0.0)
            .motor_model(JointAxis::LinY, MotorModel::ForceBased)
            .motor_velocity(JointAxis::LinY, 0.0, FRICTION_GAIN)
            .motor_max_force(JointAxis::LinY, 0.0)
            .motor_model(JointAxis::LinZ, MotorModel::ForceBased)
            .motor_max_force(JointAxis::LinZ, 0.0)
            .contacts_enabled(false)
            .build()
    }

    /// Sets the friction joint of the contact point `local` of a module at `pose`, for its wheels'
    /// spring force `normal`, where the contact moves at `velocity` given in the module's frame.
    /// The joint's axes are the world's: friction in the ground plane, the damper vertical (along
    /// a tilted module's own axes they would push it sideways as it bounces).
    pub fn update_friction(
        &self,
        joint: &mut GenericJoint,
        local: Vector,
        normal: f32,
        pose: &Pose,
        velocity: Vector,
    ) {
        let (mt, mn) = (self.rolling, self.mu);
        let dissipation = Vector::new(mt * mt * velocity.x, mn * mn * velocity.y, 0.0);
        let d = if velocity.truncate().length() < SLIDING || dissipation.length() == 0.0 {
            Vector::X
        } else {
            dissipation.normalize()
        };
        let across = Vector::new(-d.y, d.x, 0.0);
        let world = pose.rotation * d;
        let frame = pose.rotation.inverse() * Rotation::from_rotation_z(world.y.atan2(world.x));
        joint.set_local_frame1(Pose::from_parts(local, frame));
        joint.set_local_anchor2(*pose * local);
        // Friction holds to the whole normal force: the springs' and what the damper will add at
        // the contact's present vertical speed.
        let damper = (-2.0 * self.damping * (pose.rotation * velocity).z).clamp(-normal, normal);
        let pressed = normal + damper;
        joint.set_motor_max_force(JointAxis::LinX, self.radius(d) * pressed);
        joint.set_motor_max_force(JointAxis::LinY, self.radius(across) * pressed);
        // Both wheels' dampers, pulling no harder than their springs push.
        joint.set_motor_velocity(JointAxis::LinZ, 0.0, 2.0 * self.damping);
        joint.set_motor_max_force(JointAxis::LinZ, normal);
    }

    /// Radius of the friction ellipse in the horizontal direction `d` (module frame).
    fn radius(&self, d: Vector) -> f32 {
        // 1 / sqrt((dt/μt)² + (dn/μn)²), with a zero coefficient giving no friction along its axis.
        let part = |c: f32, mu: f32| if c == 0.0 { 0.0 } else { c / mu };
        let inv = part(d.x, self.rolling).hypot(part(d.y, self.mu));
        if inv.is_finite() && inv > 0.0 { 1.0 / inv } else { 0.0 }
    }
}

/// Below this contact speed, m/s, the contact is taken as sticking and the friction frame stays on
/// the module axes.
const SLIDING: f32 = 1e-4;

fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_force_is_the_spring() {
        let g = FastGround::new(&Surface::TRAINING, 0.01, 0.7, 4, 0.001);
        assert_eq!(g.normal(Vector::new(0.0, 0.0, 0.01)), (0.0, 0.0));
        let (f, d) = g.normal(Vector::new(0.0, 0.0, -0.001));
        assert!((f - 10.0).abs() < 1e-3 && d == 0.001);
        // Within the transition width the force ramps in: half way at half the width.
        assert!((g.normal(Vector::new(0.0, 0.0, -0.5e-4)).0 - 0.5 * 1e4 * 0.5e-4).abs() < 1e-5);
    }

    #[test]
    fn the_damper_is_capped_at_the_springs() {
        let g = FastGround::new(&Surface::TRAINING, 0.01, 0.7, 4, 0.001);
        let mut joint = FastGround::friction_joint(Vector::ZERO);
        g.update_friction(&mut joint, Vector::ZERO, 3.0, &Pose::IDENTITY, Vector::ZERO);
        let z = joint.motor(JointAxis::LinZ).map(|m| (m.damping, m.max_force));
        assert_eq!(z, Some((80.0, 3.0)), "both wheels' 40 N s/m, no pull beyond the springs' 3 N");
        g.update_friction(&mut joint, Vector::ZERO, 0.0, &Pose::IDENTITY, Vector::ZERO);
        assert_eq!(joint.motor(JointAxis::LinZ).map(|m| m.max_force), Some(0.0), "off the ground");
    }

    #[test]
    fn the_friction_ellipse() {
        let g = FastGround::new(&Surface::TRAINING, 0.01, 0.7, 4, 0.001);
        assert!((g.radius(Vector::X) - 0.01).abs() < 1e-6);
        assert!((g.radius(Vector::Y) - 3.0).abs() < 1e-5);
        let iso = FastGround::new(&Surface::TRAINING, 3.0, 0.7, 4, 0.001);
        assert!((iso.radius(Vector::new(0.6, 0.8, 0.0)) - 3.0).abs() < 1e-5);
        let none = FastGround::new(&Surface::TRAINING, 0.0, 0.7, 4, 0.001);
        assert_eq!(none.radius(Vector::X), 0.0);
        assert!((none.radius(Vector::Y) - 3.0).abs() < 1e-6);
    }

    #[test]
    fn large_steps_cap_the_stiffness() {
        let g = FastGround::new(&Surface::UNSEEN_2, 0.0, 0.7, 4, 0.005);
        let (f, _) = g.normal(Vector::new(0.0, 0.0, -0.001));
        assert!((f - 0.175 / 25e-6 * 0.001).abs() < 1e-2, "capped at m/dt²: {f}");
    }
}
