//! Faults of the robot bus: lost, repeated, late and corrupted frames, a babbling node and a crashed
//! one. The robot stays within its limits, and the joints stop when their commands stop.

use snake_protocol::{Axis, Fault, Mode};
use snake_sil::hub::LinkFaults;
use snake_sil::{Babbler, Crash, Sil, SilConfig};
use snake_tests::assert_safe;

/// Runs 5 modules for `seconds` with `f` applied to the config.
fn faulty(seconds: f64, f: impl FnOnce(&mut SilConfig)) -> Sil {
    let mut cfg = SilConfig::new(5);
    f(&mut cfg);
    let mut sil = Sil::new(cfg).unwrap();
    sil.run(seconds, |_| {}).unwrap();
    sil
}

#[test]
fn dropped_duplicated_delayed_and_corrupted_frames_leave_the_robot_safe() {
    for faults in [
        LinkFaults { drop: 0.05, ..LinkFaults::default() },
        LinkFaults { duplicate: 0.05, ..LinkFaults::default() },
        LinkFaults { delay: 0.05, delay_s: 0.004, ..LinkFaults::default() },
        LinkFaults { corrupt: 0.05, ..LinkFaults::default() },
    ] {
        let sil = faulty(3.0, |c| c.robot_faults = faults);
        assert_safe(&sil);
        let bus = sil.robot_bus().stats();
        assert!(
            bus.dropped + bus.duplicated + bus.delayed + bus.error_frames > 0,
            "{faults:?} injected nothing"
        );
        // A frame lost now and then never starves a joint for the watchdog's three periods.
        for n in sil.nodes() {
            assert!(!n.joint(Axis::Yaw).faults().contains(Fault::CommandTimeout), "{faults:?}");
        }
    }
}

#[test]
fn a_babbling_node_starves_the_bus_and_every_joint_stops() {
    let sil = faulty(2.0, |c| c.babbler = Some(Babbler { id: 0x07F, from_s: 1.0, until_s: 2.0 }));
    assert_safe(&sil);
    for n in sil.nodes() {
        for axis in [Axis::Yaw, Axis::Pitch] {
            let j = n.joint(axis);
            assert_eq!(j.mode(), Mode::Off, "module {} {axis:?} still on", n.id().get());
            assert!(j.faults().contains(Fault::CommandTimeout));
        }
    }
}

#[test]
fn a_crashed_node_gets_zero_torque_and_a_restarted_one_follows_again() {
    let sil = faulty(3.0, |c| c.crashes = vec![Crash { module: 2, at_s: 1.0, restart_s: Some(1.5) }]);
    assert_safe(&sil);
    let stats = sil.stats();
    assert_eq!(stats.dead, 500, "0.5 s of a dead node at 1 kHz");
    let n = sil.nodes().nth(1).unwrap();
    assert_eq!(n.joint(Axis::Yaw).mode(), Mode::Position, "the brain's next setpoint re-engaged it");
}
