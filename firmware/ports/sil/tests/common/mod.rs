//! What every posture run must show, in-process (`tests/posture.rs`) or over vcan (`tests/vcan.rs`).

use snake_sil::posture::{PostureFigures, PostureFile, PostureSample};
use snake_sim::RobotSpec;

/// The samples from the posture's start: before it the robot settles onto its wheels.
pub fn from_start(file: &PostureFile, samples: Vec<PostureSample>) -> Vec<PostureSample> {
    samples.into_iter().filter(|s| s.time >= file.start_s).collect()
}

/// Every commanded angle reached within 1 deg without overshooting it by 1 deg, the straight
/// joints straight, no joint over the speed or torque limit, the ground kept by every module
/// neither lifted nor in transit, and the lifted ones off it at the end.
pub fn assert_reached(name: &str, file: &PostureFile, f: &PostureFigures, spec: &RobotSpec) {
    let one_deg = 1f32.to_radians();
    for j in 0..f.final_error.len() {
        assert!(
            f.final_error[j] <= one_deg,
            "{name} joint {}: {} deg off",
            j + 1,
            f.final_error[j].to_degrees()
        );
        assert!(
            f.overshoot[j] < one_deg,
            "{name} joint {}: overshoot {}",
            j + 1,
            f.overshoot[j].to_degrees()
        );
        assert!(f.drift[j] <= one_deg, "{name} joint {}: a straight joint moved", j + 1);
        // The yaw joints hold the body straight but give a little while it is lifted and come
        // back: at most 2.9 deg (arch-11), 0.8 deg at the end.
        assert!(f.yaw[j] <= 4.0 * one_deg, "{name} yaw {}: {} deg", j + 1, f.yaw[j].to_degrees());
        // The angle's own rate: the speed the simulator reports runs above it in the arches
        // (docs/planner.md), up to 70 deg/s on arch-11 while no angle moves faster than 17.
        assert!(
            f.max_rate[j] <= spec.speed_limit(),
            "{name} joint {}: {} deg/s",
            j + 1,
            f.max_rate[j].to_degrees()
        );
        assert!(f.max_torque[j] <= spec.torque_limit, "{name} joint {}", j + 1);
    }
    assert!(f.lost_contact.is_empty(), "{name}: modules {:?} lost the ground", f.lost_contact);
    for m in &file.lifted {
        assert!(!f.final_contact[m - 1], "{name}: module {m} should be off the ground");
    }
}
