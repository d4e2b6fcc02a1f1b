//! Reconfiguration (issue 19): a brain that finds its chain on the bus runs the modular policy on
//! whatever length it finds, drives a module whose node crashed as a passive link, takes the node
//! back when it returns, and grows the chain when a node beyond the tail boots.

use snake_protocol::{Axis, Mode};
use snake_sil::{Crash, Sil, SilConfig};
use snake_tests::assert_safe;

/// The shared actor of experiment 10, trained on 5, 7, 9 and 11 modules (docs/reconfiguration.md).
const MODULAR: &[u8] = include_bytes!("../experiments/modular-s3/policy.blob");

/// The same actor trained with lost nodes in the mix (`--faults lost:1`, docs/reconfiguration.md).
const MODULAR_LOST: &[u8] = include_bytes!("../experiments/modular-lost-s3/policy.blob");

/// An 8-module robot whose brain discovers its chain and runs the modular policy, with `crashes`.
fn robot(crashes: Vec<Crash>) -> Sil {
    robot_on(MODULAR, crashes)
}

fn robot_on(blob: &[u8], crashes: Vec<Crash>) -> Sil {
    let cfg = SilConfig { discover: true, crashes, ..SilConfig::with_policy(8, blob.to_vec()) };
    Sil::new(cfg).unwrap()
}

/// Runs `sil` for `seconds`: the forward speed of its centre of mass over them, m/s.
fn crawl(sil: &mut Sil, seconds: f64) -> f32 {
    let start = sil.sim().centre_of_mass().x;
    sil.run(seconds, |_| {}).unwrap();
    (sil.sim().centre_of_mass().x - start) / seconds as f32
}

fn passive(sil: &Sil) -> Vec<u8> {
    sil.brain().observed().chain.passive_modules().collect()
}

#[test]
fn a_robot_booted_with_eight_modules_crawls_on_the_modular_policy() {
    let mut sil = robot(Vec::new());
    crawl(&mut sil, 2.0);
    let speed = crawl(&mut sil, 4.0);
    let observed = sil.brain().observed();
    println!("{speed:.3} m/s on 8 modules");
    assert_eq!((observed.chain.modules, observed.chain.found_at_boot), (8, 8));
    assert!(speed >= 0.5, "{speed} m/s on 8 modules, a length the policy never saw");
    assert!(observed.fallbacks <= 2, "the policy ran from the first period with inputs: {observed:?}");
    assert_safe(&sil);
}

#[test]
fn a_crashed_node_is_a_passive_link_the_robot_crawls_on_and_it_rejoins() {
    let mut sil = robot(vec![Crash { module: 4, at_s: 4.0, restart_s: Some(10.0) }]);
    let before = crawl(&mut sil, 4.0);
    crawl(&mut sil, 0.5);
    let after = crawl(&mut sil, 5.0);
    println!("{before:.3} m/s before the crash, {after:.3} m/s after");
    assert_eq!(passive(&sil), [4]);
    assert!(after >= 0.15, "{after} m/s with module 4's node crashed ({before} m/s before)");
    assert_eq!(sil.brain().observed().lost, 1);
    crawl(&mut sil, 2.0);
    let chain = sil.brain().observed().chain;
    assert_eq!((passive(&sil), chain.rejoins, chain.modules), (vec![], 1, 8));
    let four = sil.nodes().nth(3).unwrap();
    assert_eq!(four.joint(Axis::Yaw).mode(), Mode::Torque, "the rebooted node is driven again");
    assert_safe(&sil);
}

#[test]
fn a_node_that_boots_beyond_the_tail_re_forms_the_chain() {
    let mut sil = robot(vec![Crash { module: 7, at_s: 0.0, restart_s: Some(2.0) }]);
    crawl(&mut sil, 1.5);
    let chain = sil.brain().observed().chain;
    assert_eq!((chain.modules, chain.found_at_boot, chain.reforms), (7, 7, 0));
    crawl(&mut sil, 1.5);
    let speed = crawl(&mut sil, 3.0);
    let chain = sil.brain().observed().chain;
    println!("{speed:.3} m/s on the re-formed chain");
    assert_eq!((chain.modules, chain.reforms), (8, 1));
    assert!(speed >= 0.3, "{speed} m/s on the re-formed chain");
    assert_safe(&sil);
}

#[test]
fn a_policy_trained_with_lost_nodes_gets_going_with_a_passive_link_from_boot() {
    // Module 3's node never boots: the brain forms the chain with module 3 a passive link. The
    // policy trained without lost nodes never gets going so (0.06 m/s); the one trained with them
    // crawls.
    let speeds: Vec<f32> = [MODULAR, MODULAR_LOST]
        .map(|blob| {
            let mut sil = robot_on(blob, vec![Crash { module: 3, at_s: 0.0, restart_s: None }]);
            let speed = crawl(&mut sil, 10.0);
            assert_eq!(passive(&sil), [3]);
            assert_safe(&sil);
            speed
        })
        .to_vec();
    println!(
        "module 3 passive from boot: {:.3} m/s trained without lost nodes, {:.3} m/s with",
        speeds[0], speeds[1]
    );
    assert!(speeds[1] >= 0.3, "{} m/s", speeds[1]);
    assert!(speeds[1] > 3.0 * speeds[0], "{speeds:?}");
}
