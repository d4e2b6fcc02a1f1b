//! The golden blobs and observations: what they hold and how the kernels read them. The bits they give
//! are checked against `golden/expected.txt` in `tests/goldens.rs`, the x86 side of the Cortex-M4 check.

use crate::blob::{decode, encode};
use crate::{MAX_WEIGHTS, Policy, Scratch};

pub(super) const N5: &[u8] = include_bytes!("../../golden/n5_h16.blob");
const N9: &[u8] = include_bytes!("../../golden/n9_h32.blob");
const N9_OBS: &[u8] = include_bytes!("../../golden/n9_h32.obs");

#[test]
fn encode_reproduces_the_blob() {
    let (modules, layers) = decode(N9).unwrap();
    let mut buf = [0u8; 8192];
    let len = encode(modules, &layers, &mut buf).unwrap();
    assert_eq!(&buf[..len], N9);
    assert!(encode(modules, &layers, &mut buf[..len - 1]).is_err());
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
    assert_eq!(policy.act_with(&Naive, &obs, &mut scratch), policy.act(&obs, &mut scratch));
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
    let (_, layers) = decode(N5).unwrap();
    let macs: usize = layers.iter().map(|l| l.weights.len() / 2).sum();
    // 16 rows of 27 observations are padded to 32; the hidden rows are whole blocks already.
    let needed = macs + 16 * 5;
    let mut store = vec![0; needed];
    let policy = Policy::load(N5, 5, &mut store).unwrap();
    assert_eq!((policy.macs(), policy.store_len()), (macs, needed));
    assert_eq!(Policy::load(N5, 5, &mut store[..needed - 1]), Err(crate::BlobError::NoRoom));
}
