//! The golden blobs and observations: what they hold and how the kernels read them. The bits they give
//! are checked against `golden/expected.txt` in `tests/goldens.rs`, the x86 side of the Cortex-M4 check.

use crate::blob::{SHARED, decode, encode};
use crate::modular::{CLOCK_TICKS, Context, Flagged, Window};
use crate::{
    BlobError, Layout, MAX_MODULES, MAX_WEIGHTS, MIN_MODULES, ObservationLength, Policy, Scratch, Shape,
    Signal,
};

pub(super) const N5: &[u8] = include_bytes!("../../golden/n5_h16.blob");
const N9: &[u8] = include_bytes!("../../golden/n9_h32.blob");
const N9_OBS: &[u8] = include_bytes!("../../golden/n9_h32.obs");
/// A shared actor, 64x64 hidden: its goldens run it on 8 modules.
const S8: &[u8] = include_bytes!("../../golden/s8_h64.blob");
/// A fault-aware shared actor, 64x64 hidden.
const F8: &[u8] = include_bytes!("../../golden/f8_h64.blob");
/// A shared actor that reads the fault flags and the clock, 64x64 hidden.
const C8: &[u8] = include_bytes!("../../golden/c8_h64.blob");

#[test]
fn encode_reproduces_the_blob() {
    let (modules, layers, _) = decode(N9).unwrap();
    let mut buf = [0u8; 8192];
    let len = encode(modules, &layers, None, &mut buf).unwrap();
    assert_eq!(&buf[..len], N9);
    assert!(encode(modules, &layers, None, &mut buf[..len - 1]).is_err());
}

/// A kernel that skips alignment and pairs must give the same bits as the portable one.
#[test]
fn any_exact_kernel_gives_the_golden_bits() {
    struct Naive;
    impl crate::Kernel for Naive {
        fn accumulate(&self, w: &[i16], stride: usize, x: &[i16], acc: &mut [i64]) {
            for (j, a) in acc.iter_mut().enumerate() {
                *a += (0..stride).map(|i| i64::from(w[j * stride + i]) * i64::from(x[i])).sum::<i64>();
            }
        }
    }
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = Policy::load(N9, 9, &mut store).unwrap();
    let obs: Vec<i16> = N9_OBS[..2 * 51].chunks_exact(2).map(|b| i16::from_le_bytes([b[0], b[1]])).collect();
    let mut scratch = Scratch::new();
    assert_eq!(policy.act_with(&Naive, &obs, Context::NONE, &mut scratch), policy.act(&obs, &mut scratch));
    let shared = Policy::load(S8, 9, &mut store).unwrap();
    assert_eq!(shared.act_with(&Naive, &obs, Context::NONE, &mut scratch), shared.act(&obs, &mut scratch));
}

/// An observation whose values are spread over the whole Q15 range.
fn spread(layout: Layout) -> Vec<i16> {
    (0..layout.observation_len()).map(|i| ((i as i32 * 7919) % 60_000 - 30_000) as i16).collect()
}

#[test]
fn a_shared_blob_runs_on_any_length_and_a_dense_one_on_its_own() {
    assert_eq!(decode(S8).unwrap().0, SHARED);
    let mut store = vec![0; MAX_WEIGHTS];
    let mut scratch = Scratch::new();
    for n in [MIN_MODULES, 5, 8, 13, MAX_MODULES] {
        let policy = Policy::load(S8, n, &mut store).unwrap();
        assert_eq!((policy.shape(), policy.layout().modules()), (Shape::Shared(Window::SNAKE), n));
        assert_eq!(policy.macs(), usize::from(n - 1) * (43 * 64 + 64 * 64 + 64));
        let actions = policy.act(&spread(policy.layout()), &mut scratch).unwrap();
        assert_eq!(actions.len(), usize::from(n - 1));
    }
    assert_eq!(Policy::load(S8, MAX_MODULES + 1, &mut store), Err(BlobError::ModulesOutOfRange));
    // Loaded for 8, it acts on 13 modules as loaded for 13, and on no length that is not 6N-3.
    let mut other = vec![0; MAX_WEIGHTS];
    let eight = Policy::load(S8, 8, &mut other).unwrap();
    let thirteen = Policy::load(S8, 13, &mut store).unwrap();
    let obs = spread(thirteen.layout());
    let mut scratch2 = Scratch::new();
    assert_eq!(eight.act(&obs, &mut scratch).unwrap(), thirteen.act(&obs, &mut scratch2).unwrap());
    for len in [0, 8, 10, 6 * usize::from(MAX_MODULES + 1) - 3] {
        assert_eq!(eight.act(&vec![0; len], &mut scratch), Err(ObservationLength), "{len}");
    }
    let dense = Policy::load(N5, 5, &mut other).unwrap();
    assert!(dense.act(&spread(Layout::new(5).unwrap()), &mut scratch).is_ok());
    assert_eq!(dense.act(&spread(Layout::new(7).unwrap()), &mut scratch), Err(ObservationLength));
}

/// The first layer's width tells the window, and a flag reaches the joints whose window holds it.
#[test]
fn a_fault_aware_blob_reads_the_flags_of_the_joints_in_its_window() {
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = Policy::load(F8, 8, &mut store).unwrap();
    assert_eq!(policy.shape(), Shape::Shared(Window::FAULTS));
    assert_eq!(policy.macs(), 7 * (48 * 64 + 64 * 64 + 64));
    let obs = spread(policy.layout());
    let mut scratch = Scratch::new();
    let unflagged = policy.act(&obs, &mut scratch).unwrap();
    assert_eq!(policy.act_in(&obs, Context::NONE, &mut scratch).unwrap(), unflagged);
    let flagged = policy.act_in(&obs, Context::flagged(Flagged(1 << 5)), &mut scratch).unwrap();
    for j in 0..7 {
        assert_eq!(unflagged[j] != flagged[j], (3..=6).contains(&j), "joint {j}");
    }
    // The shared actor without flags ignores them.
    let shared = Policy::load(S8, 8, &mut store).unwrap();
    assert_eq!(
        shared.act_in(&obs, Context::flagged(Flagged(0x7f)), &mut scratch),
        shared.act(&obs, &mut scratch)
    );
}

/// The clock moves every joint's action, and a whole cycle later gives the same bits.
#[test]
fn a_clocked_blob_reads_the_clock() {
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = Policy::load(C8, 8, &mut store).unwrap();
    assert_eq!(policy.shape(), Shape::Shared(Window::CLOCK));
    let obs = spread(policy.layout());
    let mut scratch = Scratch::new();
    let at = |tick, scratch: &mut Scratch| {
        policy.act_in(&obs, Context { flagged: Flagged::NONE, tick }, scratch).unwrap()
    };
    let (start, quarter) = (at(3, &mut scratch), at(28, &mut scratch));
    assert!(start.iter().zip(&quarter).all(|(a, b)| a != b), "{start:?} {quarter:?}");
    assert_eq!(at(3 + CLOCK_TICKS, &mut scratch), start);
}

/// A joint's action reads its own window only: a change two joints beyond its reach leaves it.
#[test]
fn a_shared_actors_joint_reads_its_window_only() {
    let layout = Layout::new(13).unwrap();
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = Policy::load(S8, 13, &mut store).unwrap();
    let mut obs = spread(layout);
    let before = policy.act(&obs, &mut Scratch::new()).unwrap();
    let angle = layout.entries().position(|e| e == (Signal::JointAngle, 10)).unwrap();
    obs[angle] = obs[angle].wrapping_add(20_000);
    let after = policy.act(&obs, &mut Scratch::new()).unwrap();
    for j in 0..12 {
        let near = (8..=12).contains(&j);
        assert!(near || before[j] == after[j], "joint {j} changed with joint 10's angle");
    }
    assert_ne!(&before[8..], &after[8..], "the joints that see joint 10");
}

#[test]
fn a_short_observation_is_refused() {
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = Policy::load(N5, 5, &mut store).unwrap();
    assert!(policy.act(&[0; 26], &mut Scratch::new()).is_err());
    assert!(policy.act(&[0; 28], &mut Scratch::new()).is_err());
}

#[test]
fn the_store_must_hold_the_weights() {
    let (_, layers, _) = decode(N5).unwrap();
    let macs: usize = layers.iter().map(|l| l.weights.len() / 2).sum();
    // 16 rows of 27 observations are padded to 32; the hidden rows are whole blocks already.
    let needed = macs + 16 * 5;
    let mut store = vec![0; needed];
    let policy = Policy::load(N5, 5, &mut store).unwrap();
    assert_eq!((policy.macs(), policy.store_len()), (macs, needed));
    assert_eq!(Policy::load(N5, 5, &mut store[..needed - 1]), Err(crate::BlobError::NoRoom));
}
