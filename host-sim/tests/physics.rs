//! The simulator checked against physics: chapter 2's controllability, agreement of the two ground
//! models, determinism, and the plant faults.

use snake_protocol::Axis;
use snake_sim::gait::{GaitDriver, Serpenoid};
use snake_sim::run::run_gait;
use snake_sim::{FaultSpec, GroundModel, RobotSpec, Sim, Surface, SurfaceChoice};

fn spec(modules: usize, ground: GroundModel) -> RobotSpec {
    RobotSpec { modules, ground, ..RobotSpec::default() }
}

/// Centre-of-mass speed along x between `from` and `to` seconds of the default gait.
fn steady_speed(spec: RobotSpec, from: f64, to: f64) -> f32 {
    let mut sim = Sim::new(spec).unwrap();
    let driver = GaitDriver::new(Serpenoid::default());
    let (_, samples) = run_gait(&mut sim, &driver, to, 0.1, |_| {});
    let com = |t: f64| {
        let s = samples.iter().min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs())).unwrap();
        s.modules.iter().map(|m| m.position.x).sum::<f32>() / s.modules.len() as f32
    };
    (com(to) - com(from)) / (to - from) as f32
}

#[test]
fn isotropic_friction_cannot_move_the_centre_of_mass() {
    // Chapter 2, eq. 2.3: with equal friction along and across, the centre of mass of a snake
    // starting from rest does not accelerate, whatever the joints do.
    let aniso = spec(9, GroundModel::Fast);
    let iso = RobotSpec { rolling_resistance: Surface::TRAINING.mu_dynamic, ..aniso.clone() };
    let travel = |spec: RobotSpec| {
        let mut sim = Sim::new(spec).unwrap();
        let start = sim.centre_of_mass();
        run_gait(&mut sim, &GaitDriver::new(Serpenoid::default()), 6.0, 1.0, |_| {});
        (sim.centre_of_mass() - start).truncate().length()
    };
    let (moved_aniso, moved_iso) = (travel(aniso), travel(iso));
    println!("centre of mass moved {moved_aniso:.3} m anisotropic, {moved_iso:.5} m isotropic");
    assert!(moved_aniso > 0.5);
    // Eq. 2.3 holds for constant normal forces; this robot's vary as its modules pitch and roll
    // (5.8 % measured with the motors' armature, 3 % without it; 0.25 % while the PD's damping acted
    // on the solver's velocity rather than the angle's rate, docs/sim.md).
    assert!(moved_iso < 0.08 * moved_aniso, "isotropic {moved_iso} vs anisotropic {moved_aniso}");
}

#[test]
fn fast_and_wheeled_ground_models_agree_within_5_percent() {
    for n in [5, 9, 11] {
        let fast = steady_speed(spec(n, GroundModel::Fast), 4.0, 12.0);
        let wheels = steady_speed(spec(n, GroundModel::Wheels), 4.0, 12.0);
        let diff = (fast - wheels) / wheels;
        println!("{n} modules: fast {fast:.4} m/s, wheels {wheels:.4} m/s, {:+.1} %", diff * 100.0);
        assert!(fast > 0.15, "{n} modules crawl at {fast} m/s");
        assert!(diff.abs() < 0.05, "{n} modules: fast {fast} vs wheels {wheels}");
    }
}

#[test]
fn same_spec_and_seed_give_bit_identical_trajectories() {
    let noisy = RobotSpec {
        seed: 7,
        faults: vec![FaultSpec::EncoderNoise { module: 2, axis: Axis::Yaw, std_deg: 0.5 }],
        ..spec(7, GroundModel::Fast)
    };
    let run = |spec: RobotSpec| {
        let mut sim = Sim::new(spec).unwrap();
        let mut trace = Vec::new();
        for _ in 0..1500 {
            let readings: Vec<_> = (0..sim.spec().joints()).map(|j| sim.read_joint(j)).collect();
            let torques: Vec<[f32; 2]> = readings
                .iter()
                .enumerate()
                .map(|(j, r)| {
                    let angle = r[0].map_or(0.0, |r| r.angle);
                    let target = 0.5 * (sim.time() as f32 * 2.0 - j as f32).sin();
                    [20.0 * (target - angle), 0.0]
                })
                .collect();
            sim.step(&torques);
            trace.extend(sim.modules().iter().flat_map(|m| m.position.to_array()).map(f32::to_bits));
        }
        trace
    };
    assert_eq!(run(noisy.clone()), run(noisy.clone()));
    let other = RobotSpec { seed: 8, ..noisy.clone() };
    assert_ne!(run(noisy), run(other), "the seed reaches the noise");
}

fn defective_11() -> RobotSpec {
    RobotSpec {
        modules: 11,
        faults: vec![
            FaultSpec::Stuck { module: 3, axis: Axis::Yaw, angle_deg: 0.0, tolerance_deg: 0.05 },
            FaultSpec::Unpowered { module: 5, axis: Axis::Yaw },
            FaultSpec::Stuck { module: 7, axis: Axis::Yaw, angle_deg: 6.8, tolerance_deg: 0.02 },
        ],
        ..RobotSpec::default()
    }
}

#[test]
fn stuck_joints_stay_within_their_tolerance_under_full_torque() {
    let mut sim = Sim::new(defective_11()).unwrap();
    let limit = sim.spec().torque_limit;
    let mut worst = [0.0f32; 2];
    for i in 0..3000 {
        // Full torque on every joint, flipping every 0.25 s, while the gait shakes the body.
        let sign = if (i / 250) % 2 == 0 { 1.0 } else { -1.0 };
        sim.step(&[[sign * limit, 0.0]; 10]);
        let at3 = sim.joint_state(2).0[0].to_degrees();
        let at7 = sim.joint_state(6).0[0].to_degrees();
        worst[0] = worst[0].max(at3.abs());
        worst[1] = worst[1].max((at7 - 6.8).abs());
    }
    println!(
        "stuck joints: module 3 within {:.4} deg of 0, module 7 within {:.4} deg of 6.8",
        worst[0], worst[1]
    );
    assert!(worst[0] <= 0.05, "module 3 strayed {} deg", worst[0]);
    assert!(worst[1] <= 0.02, "module 7 strayed {} deg", worst[1]);
}

#[test]
fn an_unpowered_joint_moves_only_under_external_forces() {
    // Torque commanded on the unpowered joint alone: nothing moves.
    let mut sim = Sim::new(defective_11()).unwrap();
    for _ in 0..1000 {
        let mut torques = vec![[0.0; 2]; 10];
        torques[4] = [6.5, 0.0];
        sim.step(&torques);
    }
    assert_eq!(sim.applied()[4], [0.0, 0.0]);
    assert!(sim.joint_state(4).0[0].abs() < 1e-3, "moved by itself: {}", sim.joint_state(4).0[0]);
    assert_eq!(sim.read_joint(4)[0].unwrap().current, 0.0);
    // Its neighbours driving the body move it passively.
    let driver = GaitDriver::new(Serpenoid::default());
    let mut swing = 0.0f32;
    for _ in 0..3000 {
        let states: Vec<_> = (0..10).map(|j| sim.joint_state(j)).collect();
        sim.step(&driver.torques(sim.time(), &states));
        swing = swing.max(sim.joint_state(4).0[0].abs());
    }
    assert!(swing > 0.02, "the free joint swung only {swing} rad");
}

#[test]
fn every_surface_runs_and_penetration_is_small() {
    for (name, surface) in Surface::NAMED {
        for ground in [GroundModel::Fast, GroundModel::Wheels] {
            let spec = RobotSpec {
                modules: 7,
                ground,
                surface: SurfaceChoice::Named(name.into()),
                ..RobotSpec::default()
            };
            let mut sim = Sim::new(spec).unwrap();
            let (summary, _) = run_gait(&mut sim, &GaitDriver::new(Serpenoid::default()), 3.0, 1.0, |_| {});
            println!(
                "{name:>9} {ground:?}: {:.3} m/s, max penetration {:.2} mm (static estimate {:.2} mm)",
                summary.mean_speed,
                summary.max_penetration * 1e3,
                0.7 * 9.81 / 4.0 / surface.stiffness * 1e3
            );
            assert!(sim.is_finite());
            assert!(summary.max_penetration < 0.01, "{name}: {} m", summary.max_penetration);
            assert!(summary.joint_separation < 1e-3);
        }
    }
}

#[test]
fn the_shipped_scenarios_load() {
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios")).unwrap() {
        let path = entry.unwrap().path();
        let spec = RobotSpec::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Sim::new(spec).unwrap();
    }
}

#[test]
fn a_robot_rolled_onto_its_side_lies_on_its_shell_and_cannot_crawl() {
    // On its side the wheels are off the ground and the shells slide with one coefficient in every
    // direction: the isotropic case of chapter 2, whichever joints undulate in the ground plane.
    let travel = |roll: f32, axis: Axis| {
        let mut sim = Sim::new(spec(7, GroundModel::Wheels)).unwrap();
        sim.roll_over(roll).unwrap();
        let driver = GaitDriver { axis, ..GaitDriver::new(Serpenoid::default()) };
        run_gait(
            &mut sim,
            &GaitDriver { gait: Serpenoid { amplitude_deg: 0.0, ..driver.gait }, ..driver },
            0.5,
            1.0,
            |_| {},
        );
        let modules = sim.modules();
        let start = sim.centre_of_mass();
        let mut bent = 0.0f32;
        let mut rolls = (f32::MAX, f32::MIN);
        let (mut heights, mut touching) = ((f32::MAX, f32::MIN), true);
        for _ in 0..6 {
            run_gait(&mut sim, &driver, 1.0, 1.0, |_| {});
            let heading = |i: usize| {
                let m = sim.modules();
                let d = m[i].position - m[i + 1].position;
                d.y.atan2(d.x)
            };
            bent = bent.max((heading(0) - heading(5)).abs());
            for m in sim.modules() {
                rolls = (rolls.0.min(m.roll), rolls.1.max(m.roll));
                heights = (heights.0.min(m.position.z), heights.1.max(m.position.z));
                touching &= m.contact;
            }
        }
        let moved = (sim.centre_of_mass() - start).truncate().length();
        (
            moved,
            bent.to_degrees(),
            rolls.0.to_degrees(),
            rolls.1.to_degrees(),
            touching && modules.iter().all(|m| m.contact),
            heights,
        )
    };
    let upright = travel(0.0, Axis::Yaw);
    let side = travel(core::f32::consts::FRAC_PI_2, Axis::Pitch);
    println!("upright, yaw undulating: {upright:?}\non its side, pitch undulating: {side:?}");
    assert!(upright.0 > 0.3, "upright it crawls: {upright:?}");
    assert!(side.4, "every module lies on the ground on its side");
    // On its wheels a module's axis rides 90 mm up; lying on its shell, half the 130 mm section.
    let spec = spec(7, GroundModel::Wheels);
    let (half, ride) = (spec.diameter / 2.0, spec.diameter / 2.0 + spec.wheel_radius);
    assert!(upright.5.0 > ride - 0.01, "upright on its wheels: {upright:?}");
    assert!((side.5.0 - half).abs() < 0.005 && (side.5.1 - half).abs() < 0.005, "on its shells: {side:?}");
    assert!((side.2 - 90.0).abs() < 10.0 && (side.3 - 90.0).abs() < 10.0, "it stays on its side: {side:?}");
    assert!(side.1 > 10.0, "the pitch joints bend it in the ground plane: {side:?}");
    assert!(side.0 < 0.1 * upright.0, "on its side it cannot crawl: {side:?} against {upright:?}");
}

/// The motors' reflected rotor inertia (`RobotSpec::armature`) adds to what a joint's torque
/// accelerates: four modules on a frictionless floor, the outer joints locked, so two rigid pairs
/// turn about the middle joint, no joint damping, 1 N m on its yaw axis for 50 ms from rest.
/// Without armature that measures the pairs' own inertia about the joint; with it, the rate
/// reached says the inertia grew by the armature (within the per-step scheme's error, docs/sim.md).
#[test]
fn the_armature_adds_to_the_inertia_a_joint_accelerates() {
    let inertia = |armature: f32| {
        let floor = Surface { mu_static: 0.0, mu_dynamic: 0.0, ..Surface::TRAINING };
        let lock = |module, axis| FaultSpec::Stuck { module, axis, angle_deg: 0.0, tolerance_deg: 0.01 };
        let spec = RobotSpec {
            armature,
            joint_damping: 0.0,
            rolling_resistance: 0.0,
            surface: SurfaceChoice::Custom(floor),
            faults: vec![lock(1, Axis::Yaw), lock(1, Axis::Pitch), lock(3, Axis::Yaw), lock(3, Axis::Pitch)],
            ..spec(4, GroundModel::Fast)
        };
        let mut sim = Sim::new(spec).unwrap();
        let steps = 50;
        for _ in 0..steps {
            sim.step(&[[0.0; 2], [1.0, 0.0], [0.0; 2]]);
        }
        let rate = sim.joint_state(1).1[0];
        steps as f32 * sim.dt() / rate
    };
    let (bare, geared) = (inertia(0.0), inertia(0.005));
    println!("inertia about the middle yaw joint: {bare:.5} kg m², with 0.005 of armature {geared:.5} kg m²");
    assert!(bare > 0.0 && bare < 0.1, "{bare}");
    let added = geared - bare;
    assert!((added - 0.005).abs() < 0.001, "the armature added {added:.5} kg m²");
}
