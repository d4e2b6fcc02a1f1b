//! Builds the robot in a rapier world: modules in a line along -x from the head at the origin, a
//! two-axis joint (yaw about z, pitch about y, roll locked) between consecutive modules, and for
//! the reference ground model four wheels per module on free axles.

use rapier3d::prelude::*;

use crate::spec::{GroundModel, RobotSpec};
use crate::surface::Surface;

/// Where a module's wheels touch the ground, in the module frame: front left, front right, rear
/// left, rear right.
pub fn wheel_contacts(spec: &RobotSpec) -> [Vector; 4] {
    let (a, w, z) =
        (spec.axle_spacing / 2.0, spec.wheel_track / 2.0, -spec.diameter / 2.0 - spec.wheel_radius);
    [Vector::new(a, w, z), Vector::new(a, -w, z), Vector::new(-a, w, z), Vector::new(-a, -w, z)]
}

/// The middle of each axle's two contact points (front, rear), in the module frame: where the fast
/// model's friction acts on the pair.
pub fn axle_contacts(spec: &RobotSpec) -> [Vector; 2] {
    let (a, z) = (spec.axle_spacing / 2.0, -spec.diameter / 2.0 - spec.wheel_radius);
    [Vector::new(a, 0.0, z), Vector::new(-a, 0.0, z)]
}

/// Handles of the built robot.
#[derive(Debug)]
pub struct Body {
    /// Module bodies, head first.
    pub modules: Vec<RigidBodyHandle>,
    /// The joint between module `j` and `j + 1`.
    pub joints: Vec<ImpulseJointHandle>,
    /// Wheel colliders of each module (reference model only).
    pub wheels: Vec<Vec<ColliderHandle>>,
    /// Each module's shell collider (reference model only): what a robot rolled onto its side
    /// lies on.
    pub shells: Vec<ColliderHandle>,
    /// The ground collider (reference model only).
    pub ground: Option<ColliderHandle>,
}

/// Height of a module's axis above the ground when it rests on its wheels.
pub fn ride_height(spec: &RobotSpec) -> f32 {
    spec.diameter / 2.0 + spec.wheel_radius
}

/// The pose of every module, head at the origin heading +x, for joint angles `angles`
/// (`[yaw, pitch]` per joint, rad): each module hangs off the rear anchor of the one in front.
pub fn chain_poses(spec: &RobotSpec, angles: &[[f32; 2]]) -> Vec<Pose> {
    let half = Vector::new(spec.link_length / 2.0, 0.0, 0.0);
    let mut pose = Pose::from_translation(Vector::new(0.0, 0.0, ride_height(spec)));
    let mut poses = vec![pose];
    for [yaw, pitch] in angles.iter().copied().take(spec.modules - 1) {
        let turn = Rotation::from_rotation_z(yaw) * Rotation::from_rotation_y(pitch);
        let anchor = pose.translation + pose.rotation * -half;
        let rotation = pose.rotation * turn;
        pose = Pose::from_parts(anchor + rotation * -half, rotation);
        poses.push(pose);
    }
    poses
}

/// A module's body without its wheels: a solid cylinder along x.
fn module_body(spec: &RobotSpec) -> MassProperties {
    let mass = spec.module_mass - 4.0 * spec.wheel_mass;
    let (r, l) = (spec.diameter / 2.0, spec.link_length * 0.9);
    let ixx = 0.5 * mass * r * r;
    let iyy = mass * (3.0 * r * r + l * l) / 12.0;
    MassProperties::new(Vector::ZERO, mass, Vector::new(ixx, iyy, iyy))
}

/// The body with its four wheels' mass where the wheels are (the fast model has no wheel bodies).
/// Lumped into the cylinder instead, the wheels' 0.08 kg lowered the module's pitch inertia by a
/// fifth (2.4e-3 against 3.0e-3 kg m²), and the pitch joints' 1 kHz speed loop rang on the
/// fast model at gains that hold on the wheeled one.
fn module_with_wheels(spec: &RobotSpec) -> MassProperties {
    let (rw, width) = (spec.wheel_radius, 0.01);
    // A wheel: a thin disc about its axle (y).
    let disc = Vector::new(
        spec.wheel_mass * (3.0 * rw * rw + width * width) / 12.0,
        0.5 * spec.wheel_mass * rw * rw,
        spec.wheel_mass * (3.0 * rw * rw + width * width) / 12.0,
    );
    wheel_contacts(spec).iter().fold(module_body(spec), |props, contact| {
        let axle = Vector::new(contact.x, contact.y, contact.z + rw);
        props + MassProperties::new(axle, spec.wheel_mass, disc)
    })
}

/// How one joint axis is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisSetup {
    /// Free within ±range.
    Free,
    /// Locked at this angle, rad (a stuck joint).
    Stuck(f32),
}

/// Builds the robot into `world` for `surface`, with the joints at `angles` and their axes set up
/// as `axes` (`[yaw, pitch]` per joint).
pub fn build(
    world: &mut PhysicsWorld,
    spec: &RobotSpec,
    surface: &Surface,
    angles: &[[f32; 2]],
    axes: &[[AxisSetup; 2]],
) -> Body {
    let n = spec.modules;
    let props = match spec.ground {
        GroundModel::Fast => module_with_wheels(spec),
        GroundModel::Wheels => module_body(spec),
    };
    let modules: Vec<RigidBodyHandle> = chain_poses(spec, angles)
        .into_iter()
        .take(n)
        .map(|pose| {
            world.insert_body(
                RigidBodyBuilder::dynamic().pose(pose).additional_mass_properties(props).can_sleep(false),
            )
        })
        .collect();
    let range = spec.range();
    let mut joints = Vec::with_capacity(n.saturating_sub(1));
    for (pair, [yaw, pitch]) in modules.windows(2).zip(axes) {
        let [front, back] = pair else { continue };
        // A stuck axis is locked in a joint frame turned to its angle; yaw turns first, then pitch,
        // as the angles are measured.
        let mut locked =
            JointAxesMask::LIN_X | JointAxesMask::LIN_Y | JointAxesMask::LIN_Z | JointAxesMask::ANG_X;
        let mut turn = Rotation::IDENTITY;
        if let AxisSetup::Stuck(a) = yaw {
            locked |= JointAxesMask::ANG_Z;
            turn *= Rotation::from_rotation_z(*a);
        }
        if let AxisSetup::Stuck(a) = pitch {
            locked |= JointAxesMask::ANG_Y;
            turn *= Rotation::from_rotation_y(*a);
        }
        let mut joint = GenericJointBuilder::new(locked)
            .local_frame1(Pose::from_parts(Vector::new(-spec.link_length / 2.0, 0.0, 0.0), turn))
            .local_anchor2(Vector::new(spec.link_length / 2.0, 0.0, 0.0))
            .limits(JointAxis::AngZ, [-range, range])
            .limits(JointAxis::AngY, [-range, range])
            .contacts_enabled(false)
            .build();
        // The joint's viscous damping (and the armature, `Sim::step`) as a velocity motor: implicit,
        // so stable at any dt. Without either there is no motor: rapier's coefficients would be 0/0.
        if spec.joint_damping > 0.0 || spec.armature > 0.0 {
            for axis in [JointAxis::AngZ, JointAxis::AngY] {
                joint.set_motor_model(axis, MotorModel::ForceBased);
                joint.set_motor_velocity(axis, 0.0, spec.joint_damping + spec.armature / spec.dt);
            }
        }
        joints.push(world.insert_impulse_joint(*front, *back, joint));
    }
    let (wheels, shells, ground) = match spec.ground {
        GroundModel::Fast => (vec![Vec::new(); n], Vec::new(), None),
        GroundModel::Wheels => {
            let ground = world.insert_collider(
                ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z))
                    .friction(surface.mu_dynamic)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .collision_groups(InteractionGroups::new(GROUND, Group::ALL, InteractionTestMode::And)),
                None,
            );
            let wheels = modules.iter().map(|&m| add_wheels(world, spec, surface, m)).collect();
            let shells = modules.iter().map(|&m| add_shell(world, spec, surface, m)).collect();
            (wheels, shells, Some(ground))
        }
    };
    Body { modules, joints, wheels, shells, ground }
}

/// Collision groups: the shells touch only the ground, so they change nothing while the robot
/// rides its wheels, and adjacent modules' shells, which overlap at a bent joint, never collide.
const GROUND: Group = Group::GROUP_1;
const SHELL: Group = Group::GROUP_2;
const WHEEL: Group = Group::GROUP_3;

/// A module's shell: a box of the module's diameter in section (flat sides, so a robot rolled onto
/// one rests on it, as a square-section module does), with rounded edges, massless (the module's
/// mass properties are its own).
fn add_shell(
    world: &mut PhysicsWorld,
    spec: &RobotSpec,
    surface: &Surface,
    module: RigidBodyHandle,
) -> ColliderHandle {
    let edge = 0.01;
    let (hx, hr) = (spec.link_length * 0.45 - edge, spec.diameter / 2.0 - edge);
    world.insert_collider(
        ColliderBuilder::round_cuboid(hx, hr, hr, edge)
            .density(0.0)
            .friction(surface.mu_dynamic)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(InteractionGroups::new(SHELL, GROUND, InteractionTestMode::And)),
        Some(module),
    )
}

/// Four wheels on free axles (revolute about the module's y axis).
fn add_wheels(
    world: &mut PhysicsWorld,
    spec: &RobotSpec,
    surface: &Surface,
    module: RigidBodyHandle,
) -> Vec<ColliderHandle> {
    let pose = world.bodies.get(module).map_or(Pose::IDENTITY, |b| *b.position());
    let rw = spec.wheel_radius;
    let width = 0.01;
    wheel_contacts(spec)
        .iter()
        .map(|contact| {
            let axle = Vector::new(contact.x, contact.y, contact.z + rw);
            let (body, collider) = world.insert(
                RigidBodyBuilder::dynamic().pose(pose * Pose::from_translation(axle)).can_sleep(false),
                ColliderBuilder::cylinder(width / 2.0, rw)
                    .mass(spec.wheel_mass)
                    .collision_groups(InteractionGroups::new(WHEEL, Group::ALL, InteractionTestMode::And))
                    .friction(surface.mu_dynamic)
                    .friction_combine_rule(CoefficientCombineRule::Min),
            );
            let axle_joint = RevoluteJointBuilder::new(Vector::Y)
                .local_anchor1(axle)
                .local_anchor2(Vector::ZERO)
                .contacts_enabled(false);
            world.insert_impulse_joint(module, body, axle_joint);
            collider
        })
        .collect()
}
