//! Stuck and unpowered joints found by the joint firmware in the loop (docs/faults.md): on any
//! module, at any stuck angle, for N = 5 to 11, under the serpenoid (Position mode) and under the
//! shipped 9-module policy (Torque mode), alone and combined; once flagged, the brain leaves them
//! alone.

use std::path::Path;

use snake_joint::JointConfig;
use snake_protocol::{Axis, Fault};
use snake_sil::{Sil, SilConfig};
use snake_sim::{FaultSpec, GroundModel, RobotSpec, SurfaceChoice};

/// When each yaw joint first latched a fault, by module, over `seconds`, and the torque it
/// applied in the period before.
fn flag_times(sil: &mut Sil, seconds: f64) -> Vec<Option<(f64, f32)>> {
    let mut flagged = vec![None; sil.nodes().count()];
    let mut applied = vec![0.0; flagged.len()];
    while sil.sim().time() < seconds {
        sil.step().unwrap();
        for ((n, at), torque) in sil.nodes().zip(&mut flagged).zip(&mut applied) {
            let joint = n.joint(Axis::Yaw);
            if at.is_none() && !joint.faults().is_empty() {
                *at = Some((sil.sim().time(), *torque));
            }
            *torque = joint.applied();
        }
    }
    flagged
}

fn stuck(module: usize, angle_deg: f32) -> FaultSpec {
    FaultSpec::Stuck { module, axis: Axis::Yaw, angle_deg, tolerance_deg: 0.02 }
}

/// Runs `cfg` with `faults` and checks that each faulty joint is flagged first, with its own fault,
/// within `within` s. Returns the healthy joints flagged after it: only one the body held at its
/// torque limit may be (a stall, which no joint-level detector tells from a jam: docs/faults.md).
fn check(mut cfg: SilConfig, faults: &[(FaultSpec, Fault)], within: f64) -> Vec<usize> {
    let label = format!("N {}, {:?}", cfg.spec.modules, faults.iter().map(|f| &f.0).collect::<Vec<_>>());
    cfg.spec.faults = faults.iter().map(|f| f.0.clone()).collect();
    let mut sil = Sil::new(cfg).unwrap();
    let flagged = flag_times(&mut sil, within + 0.05);
    let mut faulty_by = 0.0f64;
    let mut faulty = Vec::new();
    for (spec, fault) in faults {
        let (FaultSpec::Stuck { module, .. } | FaultSpec::Unpowered { module, .. }) = *spec else { continue };
        let node = sil.nodes().nth(module - 1).unwrap();
        let found = node.joint(Axis::Yaw).faults();
        assert!(found.contains(*fault), "{label}: module {module} {found:?}");
        let (at, _) = flagged[module - 1].unwrap();
        assert!(at <= within, "{label}: module {module} flagged at {at:.3} s");
        faulty_by = faulty_by.max(at);
        faulty.push(module);
    }
    let held: Vec<usize> =
        (1..=flagged.len()).filter(|m| !faulty.contains(m) && flagged[m - 1].is_some()).collect();
    let limit = JointConfig::robot().torque_limit;
    for m in &held {
        let (at, torque) = flagged[m - 1].unwrap();
        assert!(
            at > faulty_by - 0.05,
            "{label}: healthy module {m} flagged at {at:.3} s, before the faulty ones"
        );
        assert!(
            torque.abs() >= 0.999 * limit,
            "{label}: healthy module {m} flagged at {at:.3} s, pushing {torque:.2} N m, under its limit"
        );
    }
    held
}

/// The serpenoid: a yaw joint stuck at −35 to 35 deg on the first, a middle or the last joint, for
/// N = 5, 7, 9 and 11. Measured over 60 such runs (`--example tune`): every one flagged at
/// 0.18-0.21 s, and no healthy joint.
#[test]
fn a_stuck_joint_is_flagged_under_the_serpenoid_at_any_angle_on_any_module() {
    let mut stalled = 0;
    for n in [5, 7, 9, 11] {
        for angle in [-35.0, 0.0, 15.0] {
            for module in [1, n / 2, n - 1] {
                let held = check(SilConfig::new(n), &[(stuck(module, angle), Fault::Stuck)], 0.3);
                stalled += held.len();
            }
        }
    }
    // Measured: one of the 36 (N 7, module 1 at 15 deg: module 3, at 0.35 s).
    println!("{stalled} healthy joints stalled at their torque limit and were flagged");
}

/// The README's policy (9 modules, experiments/fast-n9-s1) in Torque mode, a yaw joint stuck at
/// −30 to 20 deg on the first, a middle or the last joint, and combined with an unpowered one,
/// flagged within 0.31 s (the thesis-settings policy td3-n9-zero: 0.12-0.30 s, `--example tune`). The 5-module policy is not covered: with a joint stuck straight on
/// module 2 it is flagged at 0.48 s, on module 4 not within 1.5 s, as that policy pushes the joint
/// under `stuck_torque` (docs/faults.md).
#[test]
fn a_stuck_joint_is_flagged_under_the_shipped_policy() {
    let blob = include_bytes!("../experiments/fast-n9-s1/policy.blob");
    for angle in [-30.0, 0.0, 20.0] {
        for module in [1, 4, 8] {
            let held = check(
                SilConfig::with_policy(9, blob.to_vec()),
                &[(stuck(module, angle), Fault::Stuck)],
                0.31,
            );
            assert!(held.is_empty(), "module {module} at {angle} deg: {held:?} flagged too");
        }
    }
    let faults = [
        (stuck(2, -20.0), Fault::Stuck),
        (FaultSpec::Unpowered { module: 6, axis: Axis::Yaw }, Fault::Unpowered),
    ];
    let held = check(SilConfig::with_policy(9, blob.to_vec()), &faults, 0.31);
    assert!(held.is_empty(), "{held:?}");
}

/// The thesis's defective robot (section 5.1.5) under the serpenoid: each faulty joint flagged,
/// with its own fault, and from then on the brain leaves it alone.
#[test]
fn the_defective_robots_faulty_joints_are_flagged_and_left_alone() {
    let spec = RobotSpec::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../host-sim/scenarios/defective-11.toml"
    )))
    .unwrap();
    let mut cfg = SilConfig::new(spec.modules);
    cfg.spec = spec;
    let mut sil = Sil::new(cfg).unwrap();
    let flagged: Vec<_> = flag_times(&mut sil, 1.0).into_iter().map(|f| f.map(|f| f.0)).collect();
    let report = sil.run(4.0, |_| {}).unwrap();
    let expected = [(3, Fault::Stuck, 0.3), (5, Fault::Unpowered, 0.1), (7, Fault::Stuck, 0.3)];
    for (n, at) in sil.nodes().zip(flagged) {
        let (id, faults) = (n.id().get(), n.joint(Axis::Yaw).faults());
        println!("module {id:>2}: {faults:?} at {at:?} s, {} frames refused", n.counters().rejected);
        match expected.iter().find(|(m, ..)| *m == id) {
            Some((_, fault, within)) => {
                assert!(faults.contains(*fault), "module {id}: {faults:?}");
                assert!(at.is_some_and(|t| t <= *within), "module {id} flagged at {at:?} s");
                // What was in flight while the fault latched, and nothing after.
                assert!(n.counters().rejected <= 3, "module {id}: {} refused", n.counters().rejected);
            }
            None => assert!(faults.is_empty(), "module {id}: {faults:?}"),
        }
    }
    assert!(report.robot_load < 0.5, "robot bus {:.1} %", report.robot_load * 100.0);
}

/// The start's stall on a grippy ground (docs/faults.md, The jam at the start): 9 modules on
/// wheels on unseen-1 (μ 5.5) latch Stuck on two healthy joints as the wave forms. The brain takes
/// them back once the body moves, and the robot crawls on with every joint; before, it went 1.18 m
/// in 20 s on the other six.
#[test]
fn joints_the_start_stalls_are_taken_back_and_the_robot_crawls_on() {
    let mut cfg = SilConfig::new(9);
    cfg.spec.ground = GroundModel::Wheels;
    cfg.spec.surface = SurfaceChoice::Named("unseen-1".into());
    let mut sil = Sil::new(cfg).unwrap();
    let flagged = flag_times(&mut sil, 1.0);
    let stalled: Vec<usize> = (1..=flagged.len()).filter(|m| flagged[m - 1].is_some()).collect();
    assert!(!stalled.is_empty(), "the start no longer stalls this robot: the test needs another");
    let report = sil.run(8.0, |_| {}).unwrap();
    let observed = sil.brain().observed();
    assert_eq!(observed.stall_clears as usize, stalled.len(), "modules {stalled:?}");
    snake_tests::assert_no_faults(&sil);
    // 9 s in all; the unstalled start sweep's robots do about 0.23 m/s.
    println!(
        "modules {stalled:?} stalled, taken back; {:.3} m in 8 s after the first second",
        report.summary.distance
    );
    assert!(report.summary.distance > 0.15 * 8.0, "{}", report.summary);
}

/// The residual actor of experiment 14 (docs/EXPERIMENTS.md), trained with faults drawn at random,
/// through the firmware on fault sets it never trained on: the thesis's defective robot and a
/// 9-module robot with a joint stuck far from straight. The brain flags the faulty joints, leaves them
/// alone and sends the others base + actor.
#[test]
fn the_residual_policy_crawls_robots_with_faults_it_never_saw() {
    let blob = include_bytes!("../experiments/modular-residual-s2/policy.blob");
    let defective = RobotSpec::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../host-sim/scenarios/defective-11.toml"
    )))
    .unwrap();
    let stuck_far = RobotSpec { modules: 9, faults: vec![stuck(8, 27.6)], ..RobotSpec::default() };
    // Measured over 20 s (`snake run --policy ... --spec ...`): 0.309 and 0.254 m/s.
    for (spec, faulty, bar) in [(defective, vec![3, 5, 7], 0.2), (stuck_far, vec![8], 0.15)] {
        let mut cfg = SilConfig::with_policy(spec.modules, blob.to_vec());
        cfg.spec = spec;
        let mut sil = Sil::new(cfg).unwrap();
        sil.run(2.0, |_| {}).unwrap();
        let start = sil.sim().centre_of_mass().x;
        sil.run(10.0, |_| {}).unwrap();
        let speed = (sil.sim().centre_of_mass().x - start) / 10.0;
        let flagged: Vec<u8> =
            sil.nodes().filter(|n| !n.joint(Axis::Yaw).faults().is_empty()).map(|n| n.id().get()).collect();
        let observed = sil.brain().observed();
        println!("modules {flagged:?} flagged; {speed:.3} m/s; {} fallbacks", observed.fallbacks);
        assert_eq!(flagged, faulty, "only the faulty joints latch a fault");
        assert!(speed >= bar, "{speed:.3} m/s, below {bar}");
        assert!(observed.fallbacks <= 2, "the policy ran from the first period with inputs: {observed:?}");
    }
}
