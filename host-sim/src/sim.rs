//! The simulator: the robot in a rapier world, stepped with joint torques, read through sensors.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rapier3d::prelude::*;

use crate::ground::FastGround;
use crate::robot::{self, AxisSetup, Body, axle_contacts, wheel_contacts};
use crate::spec::{FaultSpec, GroundModel, RobotSpec, SpecError};
use crate::surface::Surface;

/// One joint's encoder and motor-current reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointReading {
    /// Angle, rad.
    pub angle: f32,
    /// Speed, rad/s.
    pub speed: f32,
    /// Motor current, A.
    pub current: f32,
}

/// One module's motion in the commanded frame (x along the commanded direction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModuleState {
    /// Position, m.
    pub position: Vector,
    /// Orientation: the module's x along its axis, head-wards; y its pitch joints' axis.
    pub rotation: Rotation,
    /// Velocity, m/s.
    pub velocity: Vector,
    /// Whether any of its wheels (or, rolled over, its shell) touches the ground.
    pub contact: bool,
    /// Roll about its own long axis, rad: 0 upright, +π/2 lying on its right side (its y axis,
    /// the pitch joints' axis, pointing up).
    pub roll: f32,
}

/// The frame the commanded direction defines: x along it, through `origin`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandedFrame {
    /// A point on the commanded line, world frame.
    pub origin: Vector,
    /// Heading of the commanded direction, rad from world x.
    pub heading: f32,
}

impl CommandedFrame {
    fn to_local(self, v: Vector) -> Vector {
        Rotation::from_rotation_z(-self.heading) * v
    }
}

/// Faults acting on one joint axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct AxisFaults {
    unpowered: bool,
    torque_scale: f32,
    noise_rad: f32,
    dropout: f32,
}

/// The simulated robot.
pub struct Sim {
    spec: RobotSpec,
    surface: Surface,
    world: PhysicsWorld,
    body: Body,
    fast: Option<FastGround>,
    /// Fast model: one friction joint per wheel contact point, per module.
    friction: Vec<Vec<ImpulseJointHandle>>,
    contacts: Vec<bool>,
    faults: Vec<[AxisFaults; 2]>,
    applied: Vec<[f32; 2]>,
    commanded: Vec<[f32; 2]>,
    /// Each joint's `[yaw, pitch]` angles after the last step, and their rates over it.
    angles: Vec<[f32; 2]>,
    rates: Vec<[f32; 2]>,
    frame: CommandedFrame,
    rng: ChaCha8Rng,
    steps: u64,
    energy: f64,
    clamped: u64,
    max_depth: f32,
}

impl std::fmt::Debug for Sim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sim")
            .field("modules", &self.spec.modules)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl Sim {
    /// Builds the robot of `spec` straight, at rest, heading +x.
    pub fn new(spec: RobotSpec) -> Result<Self, SpecError> {
        let zero = vec![[0.0; 2]; spec.modules.saturating_sub(1)];
        Self::with_joint_angles(spec, &zero)
    }

    /// Builds the robot with its joints at `angles` (`[yaw, pitch]` per joint, rad); a stuck joint
    /// starts at its stuck angle whatever `angles` says.
    pub fn with_joint_angles(spec: RobotSpec, angles: &[[f32; 2]]) -> Result<Self, SpecError> {
        spec.validate()?;
        let surface = spec.surface()?;
        let joints = spec.joints();
        if angles.len() != joints {
            return Err(SpecError::Invalid(format!(
                "{} joint angles given for {joints} joints",
                angles.len()
            )));
        }
        let range = spec.range();
        let mut angles = angles.to_vec();
        let mut axes = vec![[AxisSetup::Free; 2]; joints];
        let mut faults = vec![[AxisFaults { torque_scale: 1.0, ..AxisFaults::default() }; 2]; joints];
        for f in &spec.faults {
            let (module, axis) = f.joint();
            let (j, a) = (module - 1, axis.index());
            let (Some(fault), Some(setup), Some(angle)) = (
                faults.get_mut(j).and_then(|x| x.get_mut(a)),
                axes.get_mut(j).and_then(|x| x.get_mut(a)),
                angles.get_mut(j).and_then(|x| x.get_mut(a)),
            ) else {
                continue;
            };
            match *f {
                // Locked exactly at the angle: within any tolerance the spec gives.
                FaultSpec::Stuck { angle_deg, .. } => {
                    *setup = AxisSetup::Stuck(angle_deg.to_radians());
                    *angle = angle_deg.to_radians();
                }
                FaultSpec::Unpowered { .. } => fault.unpowered = true,
                FaultSpec::Weak { scale, .. } => fault.torque_scale = scale,
                FaultSpec::EncoderNoise { std_deg, .. } => fault.noise_rad = std_deg.to_radians(),
                FaultSpec::EncoderDropout { probability, .. } => fault.dropout = probability,
            }
        }
        if angles.iter().flatten().any(|a| !(a.is_finite() && a.abs() <= range)) {
            return Err(SpecError::Invalid("initial joint angles must be within the joint range".into()));
        }
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = spec.dt;
        // A locked (stuck) joint under full torque needs more iterations to stay within hundredths
        // of a degree: 4 give 0.07 deg, 8 give 0.025 deg.
        let stuck = axes.iter().flatten().any(|a| matches!(a, AxisSetup::Stuck(_)));
        world.integration_parameters.num_solver_iterations = if stuck { 8 } else { 4 };
        let contact = contact_softness(&surface, &spec);
        world.integration_parameters.contact_softness = contact;
        world.integration_parameters.static_contact_softness = contact;
        let body = robot::build(&mut world, &spec, &surface, &angles, &axes);
        let fast = (spec.ground == GroundModel::Fast).then(|| {
            FastGround::new(
                &surface,
                spec.rolling_resistance,
                spec.module_mass,
                wheel_contacts(&spec).len(),
                spec.dt,
            )
        });
        let friction = match fast {
            Some(_) => {
                let ground = world.insert_body(RigidBodyBuilder::fixed());
                body.modules
                    .iter()
                    .map(|&m| {
                        axle_contacts(&spec)
                            .iter()
                            .map(|p| world.insert_impulse_joint(m, ground, FastGround::friction_joint(*p)))
                            .collect()
                    })
                    .collect()
            }
            None => Vec::new(),
        };
        let head = world.bodies.get(body.modules[0]).map_or(Vector::ZERO, |b| b.translation());
        let mut sim = Self {
            rng: ChaCha8Rng::seed_from_u64(spec.seed),
            contacts: vec![false; spec.modules],
            applied: vec![[0.0; 2]; joints],
            commanded: vec![[0.0; 2]; joints],
            angles: vec![[0.0; 2]; joints],
            rates: vec![[0.0; 2]; joints],
            frame: CommandedFrame { origin: Vector::new(head.x, head.y, 0.0), heading: 0.0 },
            faults,
            surface,
            world,
            body,
            fast,
            friction,
            spec,
            steps: 0,
            energy: 0.0,
            clamped: 0,
            max_depth: 0.0,
        };
        sim.angles = (0..joints).map(|j| sim.measure_angles(j)).collect();
        Ok(sim)
    }

    /// Sets the yaw joint speeds (rad/s, one per joint) by spinning each module about the vertical,
    /// the head at minus the mean so the chain starts with no net spin; linear velocities stay as
    /// they are, and the joints' constraints reconcile them in the first step.
    pub fn set_yaw_speeds(&mut self, speeds: &[f32]) {
        let mut spins = vec![0.0f32];
        for s in speeds.iter().take(self.body.modules.len().saturating_sub(1)) {
            spins.push(spins.last().copied().unwrap_or(0.0) + s);
        }
        let mean = spins.iter().sum::<f32>() / spins.len() as f32;
        for (h, w) in self.body.modules.iter().zip(&spins) {
            if let Some(b) = self.world.bodies.get_mut(*h) {
                b.set_angvel(Vector::new(0.0, 0.0, w - mean), true);
            }
        }
        for (rate, s) in self.rates.iter_mut().zip(speeds) {
            rate[0] = *s;
        }
    }

    /// The spec the robot was built from.
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// The surface in use.
    pub fn surface(&self) -> &Surface {
        &self.surface
    }

    /// Physics step, s.
    pub fn dt(&self) -> f32 {
        self.spec.dt
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.steps as f64 * f64::from(self.spec.dt)
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Mechanical energy the motors delivered so far, `∫ Σ |τ ω| dt`, J.
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// Torque commands that exceeded the torque limit and were clamped.
    pub fn clamped(&self) -> u64 {
        self.clamped
    }

    /// Whether each module touched the ground in the last step, head first ([`ModuleState::contact`]
    /// without the rest of the state).
    pub fn contacts(&self) -> &[bool] {
        &self.contacts
    }

    /// Deepest wheel penetration seen so far, m.
    pub fn max_penetration(&self) -> f32 {
        self.max_depth
    }

    /// Torques applied in the last step, `[yaw, pitch]` per joint, after the torque limit and faults.
    pub fn applied(&self) -> &[[f32; 2]] {
        &self.applied
    }

    /// Sets the commanded direction: x of the commanded frame points along `heading` through
    /// `origin`.
    pub fn set_commanded_frame(&mut self, frame: CommandedFrame) {
        self.frame = frame;
    }

    /// The commanded frame.
    pub fn commanded_frame(&self) -> CommandedFrame {
        self.frame
    }

    fn module(&self, i: usize) -> Option<&RigidBody> {
        self.body.modules.get(i).and_then(|h| self.world.bodies.get(*h))
    }

    /// True `[yaw, pitch]` angles of joint `j` after the last step, and their rates over that
    /// step (the angle's change over dt), rad and rad/s.
    ///
    /// The rate is what an encoder measures, not the relative velocity the solver ends the step
    /// with: the two part wherever position correction works against the joints or contacts, and
    /// a 1 kHz speed loop fed the solver's velocity sees up to twice the motion there is (a pitch
    /// joint on the fast ground model then limit-cycles at full torque, docs/sim.md).
    pub fn joint_state(&self, j: usize) -> ([f32; 2], [f32; 2]) {
        (self.angles.get(j).copied().unwrap_or([0.0; 2]), self.rates.get(j).copied().unwrap_or([0.0; 2]))
    }

    fn measure_angles(&self, j: usize) -> [f32; 2] {
        let (Some(front), Some(back)) = (self.module(j), self.module(j + 1)) else { return [0.0; 2] };
        let (yaw, pitch, _) = relative_angles(front, back);
        [yaw, pitch]
    }

    /// Steps the physics once with `torques` (`[yaw, pitch]` motor torque per joint, N m). Each is
    /// clamped to the torque limit (and counted when it had to be), then the plant faults act.
    pub fn step(&mut self, torques: &[[f32; 2]]) {
        let limit = self.spec.torque_limit;
        for j in 0..self.applied.len() {
            let cmd = torques.get(j).copied().unwrap_or([0.0; 2]);
            let faults = self.faults.get(j).copied().unwrap_or_default();
            let mut applied = [0.0; 2];
            for a in 0..2 {
                let c = if cmd[a].is_finite() { cmd[a] } else { 0.0 };
                let c2 = c.clamp(-limit, limit);
                if c2 != cmd[a] {
                    self.clamped += 1;
                }
                applied[a] = if faults[a].unpowered { 0.0 } else { c2 * faults[a].torque_scale };
                self.commanded[j][a] = c2;
            }
            self.applied[j] = applied;
            let yaw = self.angles.get(j).map_or(0.0, |a| a[0]);
            self.apply_joint_torque(j, yaw, applied);
        }
        if let Some(ground) = self.fast {
            self.apply_ground(&ground);
        }
        self.apply_armature();
        self.world.step();
        // Rapier keeps user forces until reset; each step applies its own.
        for h in &self.body.modules {
            if let Some(b) = self.world.bodies.get_mut(*h) {
                b.reset_forces(false);
                b.reset_torques(false);
            }
        }
        if self.fast.is_none() {
            self.update_wheel_contacts();
        }
        self.update_joints();
        self.steps += 1;
    }

    /// New angles and rates, and the work the motors did over the step: with the torque held
    /// through the step, `|τ Δθ|` per axis.
    fn update_joints(&mut self) {
        let dt = self.spec.dt;
        for j in 0..self.angles.len() {
            let now = self.measure_angles(j);
            let (Some(before), Some(rate), Some(torque)) =
                (self.angles.get(j).copied(), self.rates.get_mut(j), self.applied.get(j))
            else {
                continue;
            };
            let moved = [now[0] - before[0], now[1] - before[1]];
            *rate = [moved[0] / dt, moved[1] / dt];
            self.energy += f64::from((torque[0] * moved[0]).abs() + (torque[1] * moved[1]).abs());
            if let Some(a) = self.angles.get_mut(j) {
                *a = now;
            }
        }
    }

    /// The motors' reflected rotor inertia `J`, implicit like MuJoCo's `armature`: each axis's
    /// velocity motor, which also carries the joint's damping `b` towards rest, pulls towards the
    /// rate the axis had after the last step with a gain `c` of about `J / dt`. Its torque is then
    /// `(b + c)(target - ω) = -b ω - c (ω - ω₀)`. `ω₀` is the bodies' relative angular
    /// velocity about the axis, the solver's: the angle's rate over the step also holds the
    /// solver's position corrections, and pulling towards those at `J / dt` drove a loaded joint
    /// along with them (a posture's yaw joint drifted 4.7 deg at its torque limit, docs/sim.md).
    ///
    /// The motor acts on each of the step's `n` substeps' velocities. Under a constant
    /// acceleration `a` their mean runs `(n + 1) / 2n · a dt` ahead of the step's start, so the
    /// gain that makes the torque `J a` is `2n / (n + 1) · J / dt`.
    fn apply_armature(&mut self) {
        let n = self.world.integration_parameters.num_solver_iterations as f32;
        let c = 2.0 * n / (n + 1.0) * self.spec.armature / self.spec.dt;
        let b = self.spec.joint_damping;
        if c == 0.0 {
            return;
        }
        for j in 0..self.body.joints.len() {
            let rate = self.axis_velocities(j);
            if let Some(joint) = self.world.impulse_joints.get_mut(self.body.joints[j], false) {
                for (axis, r) in [JointAxis::AngZ, JointAxis::AngY].into_iter().zip(rate) {
                    joint.data.set_motor_velocity(axis, c * r / (b + c), b + c);
                }
            }
        }
    }

    /// Joint `j`'s yaw and pitch rates as the solver has them: the relative angular velocity of
    /// its two modules about the axes the motor torques act on (`apply_joint_torque`).
    fn axis_velocities(&self, j: usize) -> [f32; 2] {
        let (Some(f), Some(b)) = (
            self.body.modules.get(j).and_then(|h| self.world.bodies.get(*h)),
            self.body.modules.get(j + 1).and_then(|h| self.world.bodies.get(*h)),
        ) else {
            return [0.0; 2];
        };
        let yaw = self.angles.get(j).map_or(0.0, |a| a[0]);
        let w = b.angvel() - f.angvel();
        let rot = *f.rotation();
        [w.dot(rot * Vector::Z), w.dot(rot * (Rotation::from_rotation_z(yaw) * Vector::Y))]
    }

    fn apply_joint_torque(&mut self, j: usize, yaw: f32, [t_yaw, t_pitch]: [f32; 2]) {
        let (Some(&fh), Some(&bh)) = (self.body.modules.get(j), self.body.modules.get(j + 1)) else { return };
        let Some(front_rot) = self.world.bodies.get(fh).map(|b| *b.rotation()) else { return };
        let torque = front_rot * (Vector::Z * t_yaw + Rotation::from_rotation_z(yaw) * Vector::Y * t_pitch);
        if let Some(b) = self.world.bodies.get_mut(bh) {
            b.add_torque(torque, true);
        }
        if let Some(f) = self.world.bodies.get_mut(fh) {
            f.add_torque(-torque, true);
        }
    }

    /// Normal forces at each wheel, friction at each axle from its two wheels' load.
    fn apply_ground(&mut self, ground: &FastGround) {
        let (wheels, axles) = (wheel_contacts(&self.spec), axle_contacts(&self.spec));
        for (i, (h, joints)) in self.body.modules.iter().zip(&self.friction).enumerate() {
            let Some(b) = self.world.bodies.get_mut(*h) else { continue };
            let pose = *b.position();
            let mut touching = false;
            let mut load = [0.0f32; 2];
            for (k, p) in wheels.iter().enumerate() {
                let world_point = pose * *p;
                let (normal, depth) = ground.normal(world_point);
                if normal > 0.0 {
                    touching = true;
                    self.max_depth = self.max_depth.max(depth);
                    b.add_force_at_point(Vector::Z * normal, world_point, true);
                    if let Some(l) = load.get_mut(k / 2) {
                        *l += normal;
                    }
                }
            }
            let velocities = axles.map(|p| pose.rotation.inverse() * b.velocity_at_point(pose * p));
            for (((p, joint), normal), v) in axles.iter().zip(joints).zip(load).zip(velocities) {
                if let Some(j) = self.world.impulse_joints.get_mut(*joint, false) {
                    ground.update_friction(&mut j.data, *p, normal, &pose, v);
                }
            }
            if let Some(slot) = self.contacts.get_mut(i) {
                *slot = touching;
            }
        }
    }

    fn update_wheel_contacts(&mut self) {
        let Some(ground) = self.body.ground else { return };
        for (i, wheels) in self.body.wheels.iter().enumerate() {
            let touching = wheels.iter().chain(self.body.shells.get(i)).any(|c| {
                self.world.narrow_phase.contact_pair(*c, ground).is_some_and(|p| p.has_any_active_contact())
            });
            if let Some(slot) = self.contacts.get_mut(i) {
                *slot = touching;
            }
            for w in wheels {
                let depth = self.world.colliders.get(*w).map_or(0.0, |c| {
                    let lowest = c.compute_aabb().mins.z;
                    (-lowest).max(0.0)
                });
                self.max_depth = self.max_depth.max(depth);
            }
        }
    }

    /// Rolls the whole robot by `angle` (rad) about its long axis, as if knocked over: every body
    /// turns about the line along the robot's mean heading through its centre of mass, the robot
    /// is set down with its lowest module's shell just above the ground, and every body is left at
    /// rest. Only the wheeled model has shells to lie on; the fast model's contacts are its wheels.
    pub fn roll_over(&mut self, angle: f32) -> Result<(), SpecError> {
        if self.spec.ground != GroundModel::Wheels {
            return Err(SpecError::Invalid("only the wheeled ground model can lie on its side".into()));
        }
        let modules: Vec<Pose> = self
            .body
            .modules
            .iter()
            .filter_map(|h| self.world.bodies.get(*h))
            .map(|b| *b.position())
            .collect();
        let n = modules.len().max(1) as f32;
        let centre = modules.iter().map(|p| p.translation).fold(Vector::ZERO, |a, t| a + t) / n;
        let heading = modules.iter().map(|p| p.rotation * Vector::X).fold(Vector::ZERO, |a, d| a + d);
        let heading = Vector::new(heading.x, heading.y, 0.0).normalize_or(Vector::X);
        let turn = Rotation::from_axis_angle(heading, angle);
        let lowest = modules.iter().map(|p| (turn * (p.translation - centre)).z).fold(f32::MAX, f32::min);
        // A square section rolled by `angle` stands on a corner: half its diagonal, projected.
        let (s, c) = angle.sin_cos();
        let half = self.spec.diameter / 2.0 * (s.abs() + c.abs());
        let lift = Vector::Z * (half + 1e-3 - lowest - centre.z);
        for (_, b) in self.world.bodies.iter_mut().filter(|(_, b)| b.is_dynamic()) {
            let pose = *b.position();
            let translation = centre + turn * (pose.translation - centre) + lift;
            b.set_position(Pose::from_parts(translation, turn * pose.rotation), true);
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(Vector::ZERO, true);
        }
        self.rates.iter_mut().for_each(|r| *r = [0.0; 2]);
        Ok(())
    }

    /// Every module's state in the commanded frame, head first.
    pub fn modules(&self) -> Vec<ModuleState> {
        self.body
            .modules
            .iter()
            .zip(&self.contacts)
            .filter_map(|(h, contact)| {
                let b = self.world.bodies.get(*h)?;
                let (side, up) = (*b.rotation() * Vector::Y, *b.rotation() * Vector::Z);
                Some(ModuleState {
                    position: self.frame.to_local(b.translation() - self.frame.origin),
                    rotation: Rotation::from_rotation_z(-self.frame.heading) * *b.rotation(),
                    velocity: self.frame.to_local(b.linvel()),
                    contact: *contact,
                    roll: side.z.atan2(up.z),
                })
            })
            .collect()
    }

    /// Centre of mass in the commanded frame, m.
    pub fn centre_of_mass(&self) -> Vector {
        let modules = self.modules();
        modules.iter().map(|m| m.position).sum::<Vector>() / modules.len().max(1) as f32
    }

    /// The sensor readings of joint `j`: encoder angle (quantised, noisy) and speed, and motor
    /// current; `None` where the encoder drops out. Draws from the seeded generator.
    pub fn read_joint(&mut self, j: usize) -> [Option<JointReading>; 2] {
        let (angles, speeds) = self.joint_state(j);
        let faults = self.faults.get(j).copied().unwrap_or_default();
        let s = self.spec.sensors;
        let mut out = [None; 2];
        for a in 0..2 {
            let f = faults[a];
            if f.dropout > 0.0 && self.rng.random::<f32>() < f.dropout {
                continue;
            }
            let angle_noise = gaussian(&mut self.rng, s.angle_noise_deg.to_radians().hypot(f.noise_rad));
            let speed_noise = gaussian(&mut self.rng, s.speed_noise_deg_s.to_radians());
            let resolution = s.angle_resolution_deg.to_radians();
            let mut angle = angles[a] + angle_noise;
            if resolution > 0.0 {
                angle = (angle / resolution).round() * resolution;
            }
            let current = if f.unpowered {
                0.0
            } else {
                self.commanded.get(j).map_or(0.0, |c| c[a]) / s.torque_constant
            };
            out[a] = Some(JointReading { angle, speed: speeds[a] + speed_noise, current });
        }
        out
    }

    /// Separation at each joint between the two modules' anchor points, m (0 for a perfect joint).
    pub fn joint_separation(&self) -> f32 {
        let half = Vector::new(self.spec.link_length / 2.0, 0.0, 0.0);
        (0..self.spec.joints())
            .filter_map(|j| {
                let (f, b) = (self.module(j)?, self.module(j + 1)?);
                Some((*f.position() * -half - *b.position() * half).length())
            })
            .fold(0.0, f32::max)
    }

    /// Whether every body's state is finite.
    pub fn is_finite(&self) -> bool {
        self.world
            .bodies
            .iter()
            .all(|(_, b)| b.translation().is_finite() && b.linvel().is_finite() && b.angvel().is_finite())
    }

    /// Lowest point of any module body below the ground, m (0 when none is).
    pub fn lowest_body_point(&self) -> f32 {
        self.body
            .modules
            .iter()
            .filter_map(|h| self.world.bodies.get(*h))
            .map(|b| b.translation().z)
            .fold(f32::MAX, f32::min)
    }
}

/// Yaw and pitch of `back` relative to `front` (intrinsic z then y), and the roll left over.
fn relative_angles(front: &RigidBody, back: &RigidBody) -> (f32, f32, f32) {
    let rel = front.rotation().inverse() * *back.rotation();
    let d = rel * Vector::X;
    let yaw = d.y.atan2(d.x);
    let pitch = (-d.z).atan2(d.x.hypot(d.y));
    let undo = Rotation::from_rotation_y(-pitch) * Rotation::from_rotation_z(-yaw) * rel;
    let side = undo * Vector::Y;
    (yaw, pitch, side.z.atan2(side.y))
}

fn gaussian(rng: &mut ChaCha8Rng, std: f32) -> f32 {
    if std > 0.0 { Normal::new(0.0, std).map_or(0.0, |n| n.sample(rng)) } else { 0.0 }
}

/// Rapier's contacts are constraints with a softness, not springs. The closest match to the thesis's
/// spring-damper is the softness with the same natural frequency and damping ratio for the mass one
/// wheel carries: `f = sqrt(k/m) / 2π`, `ζ = b / (2 sqrt(k m))`.
fn contact_softness(surface: &Surface, spec: &RobotSpec) -> SpringCoefficients<f32> {
    let m = spec.module_mass / 4.0;
    let omega = (surface.stiffness / m).sqrt();
    SpringCoefficients::new(
        omega / std::f32::consts::TAU,
        surface.damping / (2.0 * (surface.stiffness * m).sqrt()),
    )
}
