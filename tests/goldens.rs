//! Bit-exact: the same seed gives the same robot-bus log, and the x86 build of the policy gives the
//! golden bits that the Cortex-M4 image must print under QEMU (`.ci/qemu-test.sh` runs this file
//! first, then the image, and compares both with the same files; the joint tick's goldens are checked
//! beside it, in `snake-joint`). `SNAKE_BLESS=1` rewrites the golden files after a deliberate change
//! of the arithmetic.

use snake_policy::modular::{Context, Flagged};
use snake_policy::{MAX_WEIGHTS, Policy, Scratch};
use snake_sil::hub::LinkFaults;
use snake_sil::record::write_candump;
use snake_sil::{Sil, SilConfig};

fn log(seed: u64) -> Vec<u8> {
    let mut cfg = SilConfig::new(5);
    cfg.spec.seed = seed;
    cfg.record = true;
    cfg.robot_faults = LinkFaults { drop: 0.01, corrupt: 0.01, ..LinkFaults::default() };
    let mut sil = Sil::new(cfg).unwrap();
    sil.run(1.0, |_| {}).unwrap();
    let mut out = Vec::new();
    write_candump(&mut out, "vcan0", sil.robot_bus().recording()).unwrap();
    out
}

#[test]
fn same_seed_gives_byte_identical_candump_logs() {
    let (a, b) = (log(1), log(1));
    assert!(a.len() > 10_000);
    assert_eq!(a, b);
    assert_ne!(a, log(2), "the seed reaches the bus faults");
}

/// Writes `lines` to the golden file `path` under `SNAKE_BLESS`, else checks them against it.
fn check_golden(path: &str, lines: &[String]) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../").to_string() + path;
    if std::env::var_os("SNAKE_BLESS").is_some() {
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap();
    assert_eq!(lines, expected.lines().collect::<Vec<_>>(), "{path}");
}

#[test]
fn the_policy_goldens_give_the_expected_bits() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../firmware/policy/golden/");
    let mut lines = Vec::new();
    // s8_h64 is a shared actor (its blob's N is 0), run on 8 modules; f8_h64 a fault-aware one and
    // c8_h64 one with the clock too, with each observation's context (flags, tick) in `.context`.
    for (name, modules) in [("n5_h16", 5), ("n9_h32", 9), ("s8_h64", 8), ("f8_h64", 8), ("c8_h64", 8)] {
        let blob = std::fs::read(format!("{dir}{name}.blob")).unwrap();
        let obs = std::fs::read(format!("{dir}{name}.obs")).unwrap();
        let contexts = std::fs::read(format!("{dir}{name}.context")).unwrap_or_default();
        let context = |i: usize| {
            contexts.get(6 * i..6 * i + 6).map_or(Context::NONE, |b| Context {
                flagged: Flagged(u16::from_le_bytes([b[0], b[1]])),
                tick: u32::from_le_bytes([b[2], b[3], b[4], b[5]]),
            })
        };
        let mut store = vec![0; MAX_WEIGHTS];
        let policy = Policy::load(&blob, modules, &mut store).unwrap();
        let values: Vec<i16> = obs.chunks_exact(2).map(|b| i16::from_le_bytes([b[0], b[1]])).collect();
        for (i, o) in values.chunks_exact(policy.layout().observation_len()).enumerate() {
            let actions = policy.act_in(o, context(i), &mut Scratch::new()).unwrap();
            let hex: Vec<String> = actions.iter().map(|a| format!("{:04x}", *a as u16)).collect();
            lines.push(format!("golden {name} {i} {}", hex.join(" ")));
        }
    }
    check_golden("firmware/policy/golden/expected.txt", &lines);
}
