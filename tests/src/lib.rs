//! System tests: each file at the top of `tests/` runs the joint and brain firmware against the
//! simulated robot (host-sim) on the in-process bus, the way `snake run` does. Unit tests stay beside
//! their code; the SocketCAN runs are `firmware/ports/sil/tests/vcan.rs`, in the VM.
//!
//! | file | what it shows |
//! |---|---|
//! | `crawl.rs` | the serpenoid and the shipped policy crawl through the firmware, as far as the simulator's PD and the environment, alike on both ground models |
//! | `faults.rs` | stuck and unpowered joints flagged in time at any angle, on any module, for N = 5 to 11, and left alone |
//! | `bus_faults.rs` | lost, repeated, late and corrupted frames, a babbling node, a crashed one |
//! | `postures.rs` | the planner's postures reach their angles within the limits |
//! | `reconfiguration.rs` | a brain that finds its chain on the bus runs the modular policy on it, crawls on past a crashed node, takes it back, and grows the chain |
//! | `roll.rs` | knocked onto its side, the robot swaps its axes and crawls on |
//! | `steering.rs` | the serpenoid keeps to the commanded line and arc |
//! | `signed.rs`, `sessions.rs` | signed policies and authorised configuration |
//! | `goldens.rs` | bit-exact logs and the golden bits the Cortex-M4 must reproduce |

use snake_protocol::Axis;
use snake_sil::Sil;

/// No joint of any node has a fault latched.
pub fn assert_no_faults(sil: &Sil) {
    for n in sil.nodes() {
        for axis in Axis::ALL {
            let faults = n.joint(*axis).faults();
            assert!(faults.is_empty(), "module {} {axis:?}: {faults:?}", n.id().get());
        }
    }
}

/// The robot's limits with the margins its own transients need (the built-in gait shows them too).
pub fn assert_safe(sil: &Sil) {
    let spec = sil.sim().spec();
    let stats = sil.stats();
    assert!(stats.max_angle <= spec.range() + 0.01, "angle {} beyond the range", stats.max_angle);
    assert!(stats.max_torque <= spec.torque_limit, "torque {}", stats.max_torque);
    assert!(sil.sim().is_finite());
}
