//! The golden vectors of `firmware/policy/golden/`, regenerated from their seeds: this test is their
//! provenance. `SNAKE_BLESS=1 cargo test -p snake-tools golden` rewrites them; the QEMU check
//! (`.ci/qemu-test.sh`) and `snake-policy`'s own tests compare against them.

use std::path::PathBuf;

use snake_policy::modular::{Context, Flagged, Window};
use snake_policy::{Layout, MAX_WEIGHTS, Scratch};

use super::actor::{FloatActor, Input};
use super::quantizer::{quantize, to_q15};
use super::random_observations;

/// One golden: a random actor and the robot it runs on.
struct Golden {
    name: &'static str,
    modules: u8,
    /// A shared actor's window (its blob for any N), else a dense one for `modules`.
    window: Option<Window>,
    hidden: [usize; 2],
    seed: u64,
    /// Gain on the output layer: a large one drives tanh into saturation.
    gain: f32,
}

const GOLDENS: [Golden; 5] = [
    Golden { name: "n5_h16", modules: 5, window: None, hidden: [16, 16], seed: 5, gain: 1.0 },
    Golden { name: "n9_h32", modules: 9, window: None, hidden: [32, 32], seed: 9, gain: 20.0 },
    Golden { name: "s8_h64", modules: 8, window: Some(Window::SNAKE), hidden: [64, 64], seed: 8, gain: 4.0 },
    Golden {
        name: "f8_h64",
        modules: 8,
        window: Some(Window::FAULTS),
        hidden: [64, 64],
        seed: 11,
        gain: 4.0,
    },
    Golden { name: "c8_h64", modules: 8, window: Some(Window::CLOCK), hidden: [64, 64], seed: 12, gain: 4.0 },
];

/// A fault-aware golden's observation `i`'s context (`NAME.context`: the flags as a little-endian
/// u16, then the tick as a little-endian u32, each): three of the 7 joints flagged, a different
/// three each time, and the clock anywhere in its cycle.
fn context(i: usize) -> Context {
    let three = 0b010_0101u16;
    let flagged = Flagged(((three << (i % 7)) | (three >> (7 - i % 7))) & 0x7f);
    Context { flagged, tick: 13 * i as u32 + 5 }
}
/// Observations per golden: all -1, all +1, all 0, then random ones.
const OBSERVATIONS: usize = 8;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../firmware/policy/golden")
}

/// The files of every golden and the expected lines, as the generator makes them.
fn generate() -> (Vec<(String, Vec<u8>)>, String) {
    let mut files = Vec::new();
    let mut expected = String::new();
    for Golden { name, modules, window, hidden, seed, gain } in GOLDENS {
        let layout = Layout::new(modules).unwrap();
        let input = window.map_or(Input::Dense(layout), Input::Shared);
        let mut actor = FloatActor::random(input, hidden, seed);
        actor.layers[2].weight.iter_mut().for_each(|w| *w *= gain);
        let q = quantize(&actor, &[random_observations(layout, 256, seed + 100)]).unwrap();
        let n = layout.observation_len();
        let mut observations = vec![vec![-1.0; n], vec![1.0; n], vec![0.0; n]];
        observations.extend(
            random_observations(layout, OBSERVATIONS - 3, seed + 200).values.into_iter().map(|o| o.0),
        );
        let mut store = vec![0; MAX_WEIGHTS];
        let policy = q.policy(modules, &mut store).unwrap();
        let mut scratch = Scratch::new();
        let (mut obs_bytes, mut context_bytes) = (Vec::new(), Vec::new());
        for (i, obs) in observations.iter().enumerate() {
            let fixed: Vec<i16> = obs.iter().map(|&x| to_q15(x)).collect();
            obs_bytes.extend(fixed.iter().flat_map(|v| v.to_le_bytes()));
            let aware = window.is_some_and(|w| w != Window::SNAKE);
            let context = if aware { context(i) } else { Context::NONE };
            context_bytes.extend(context.flagged.0.to_le_bytes());
            context_bytes.extend(context.tick.to_le_bytes());
            let actions = policy.act_in(&fixed, context, &mut scratch).unwrap();
            let hex: Vec<String> = actions.iter().map(|a| format!("{:04x}", *a as u16)).collect();
            expected.push_str(&format!("golden {name} {i} {}\n", hex.join(" ")));
        }
        files.push((format!("{name}.blob"), q.blob().unwrap()));
        files.push((format!("{name}.obs"), obs_bytes));
        if window.is_some_and(|w| w != Window::SNAKE) {
            files.push((format!("{name}.context"), context_bytes));
        }
    }
    (files, expected)
}

#[test]
fn golden_vectors_are_reproducible() {
    let (mut files, expected) = generate();
    files.push(("expected.txt".into(), expected.into_bytes()));
    let bless = std::env::var_os("SNAKE_BLESS").is_some();
    for (file, bytes) in files {
        let path = dir().join(&file);
        if bless {
            std::fs::write(&path, &bytes).unwrap();
        }
        let stored = std::fs::read(&path).unwrap_or_default();
        assert!(stored == bytes, "{file} differs from its generator (SNAKE_BLESS=1 to rewrite)");
    }
}
