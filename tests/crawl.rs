//! The crawl: the firmware in the loop against the simulated robot on the in-process buses, the
//! serpenoid and the shipped policy, checked against the simulator's own PD gait, the environment and
//! the other ground model.

use snake_policy::PolicyKey;
use snake_policy::signed::trailer;
use snake_protocol::{Axis, Fault, Mode};
use snake_sil::{Sil, SilConfig};
use snake_sim::gait::GaitDriver;
use snake_sim::run::run_gait;
use snake_sim::{GroundModel, Sim};
use snake_tests::{assert_no_faults, assert_safe};

#[test]
fn nine_modules_crawl_against_the_firmware() {
    let cfg = SilConfig::new(9);
    let mut builtin = Sim::new(cfg.spec.clone()).unwrap();
    let (reference, _) = run_gait(&mut builtin, &GaitDriver::new(cfg.gait), 20.0, 1.0, |_| {});
    let mut sil = Sil::new(cfg).unwrap();
    let report = sil.run(20.0, |_| {}).unwrap();
    let ratio = report.summary.distance / reference.distance;
    println!(
        "built-in gait {:.3} m, firmware in the loop {:.3} m ({:.0} %), robot bus {:.1} %, max latency {:.2} ms",
        reference.distance,
        report.summary.distance,
        ratio * 100.0,
        report.robot_load * 100.0,
        report.robot.max_latency_s * 1e3,
    );
    assert_eq!(report.stats.late, 0, "every node answered every sensor frame in time");
    assert_no_faults(&sil);
    for n in sil.nodes() {
        assert_eq!(n.counters().rejected, 0);
    }
    assert_safe(&sil);
    assert!(ratio > 0.95, "SIL {} m vs built-in {} m", report.summary.distance, reference.distance);
    assert!(report.robot_load < 0.5);
}

/// The two ground models under the firmware, where the loops see the plant at 1 kHz: the same
/// distance within 5 % and energy within 15 %, for the serpenoid on 5, 9 and 11 modules and the
/// thesis-settings 9-module policy (experiment 1; docs/sim.md, At the joint scale: the fast model
/// once took 19 times the energy). The shipped fast-preset policy is 7 % apart (15.9 against 17.1 m):
/// not yet held to it.
#[test]
fn the_ground_models_agree_under_the_firmware() {
    let blob = include_bytes!("../experiments/td3-n9-zero/policy.blob").to_vec();
    let runs = [SilConfig::new(5), SilConfig::new(9), SilConfig::new(11), SilConfig::with_policy(9, blob)];
    for cfg in runs {
        let [fast, wheels] = [GroundModel::Fast, GroundModel::Wheels].map(|ground| {
            let mut cfg = cfg.clone();
            cfg.spec.ground = ground;
            let mut sil = Sil::new(cfg).unwrap();
            let report = sil.run(20.0, |_| {}).unwrap();
            assert_no_faults(&sil);
            report.summary
        });
        let (distance, energy) = (fast.distance / wheels.distance, fast.energy / wheels.energy);
        println!(
            "{} N {}: fast {:.3} m, {:.1} J; wheels {:.3} m, {:.1} J",
            if cfg.policy.is_some() { "policy" } else { "serpenoid" },
            cfg.spec.modules,
            fast.distance,
            fast.energy,
            wheels.distance,
            wheels.energy
        );
        let n = cfg.spec.modules;
        assert!((distance - 1.0).abs() < 0.05, "N {n}: distance fast / wheels {distance}");
        assert!((energy - 1.0).abs() < 0.15, "N {n}: energy fast / wheels {energy}");
    }
}

#[test]
fn a_policy_blob_drives_the_yaw_joints_with_torques() {
    let golden = include_bytes!("../firmware/policy/golden/n9_h32.blob");
    let blob = [&golden[..], &trailer(golden, &PolicyKey::development_signer())].concat();
    let mut sil = Sil::new(SilConfig::with_policy(9, blob.clone())).unwrap();
    sil.run(2.0, |_| {}).unwrap();
    assert!(
        sil.brain().observed().fallbacks <= 1,
        "only the first period, before any state: {:?}",
        sil.brain().observed()
    );
    for n in sil.nodes() {
        assert_eq!(n.joint(Axis::Yaw).mode(), Mode::Torque, "module {}", n.id().get());
        assert_eq!(n.joint(Axis::Pitch).mode(), Mode::Position);
        assert!(!n.joint(Axis::Yaw).faults().contains(Fault::CommandTimeout));
    }
    assert_safe(&sil);
    let refused = SilConfig::with_policy(5, blob);
    assert!(matches!(Sil::new(refused), Err(snake_sil::SilError::Policy(_))), "a 9-module blob on 5 modules");
}

/// The policy the README's main command runs, quantized, through the firmware: 15.9 m in 20 s, 0.80
/// m/s (1.19 in the environment: docs/EXPERIMENTS.md, experiment 6).
#[test]
fn the_shipped_policy_crawls_through_the_firmware() {
    let blob = include_bytes!("../experiments/fast-n9-s1/policy.blob").to_vec();
    let mut sil = Sil::new(SilConfig::with_policy(9, blob)).unwrap();
    let report = sil.run(20.0, |_| {}).unwrap();
    let s = &report.summary;
    println!("shipped policy through the firmware: {:.3} m in 20 s, {:.1} J", s.distance, s.energy);
    // In the environment the blob does 1.220 m/s on 265.7 J (`snake eval --policy
    // experiments/fast-n9-s1/policy.blob --randomise 0 --episodes 1`). Through the firmware, with the
    // joint states timed to the brain's next sync, 23.6 m and 287.8 J (docs/sil.md).
    assert!(s.distance > 0.9 * 1.220 * 20.0, "{s}");
    assert!((s.energy / 265.7 - 1.0).abs() < 0.2, "energy within 20 % of the environment's: {s}");
    assert_eq!(report.stats.late, 0);
    assert!(sil.brain().observed().fallbacks <= 1);
    assert_no_faults(&sil);
    assert_safe(&sil);
}
