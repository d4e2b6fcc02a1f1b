//! The signature check (`snake_policy::signed`) on arbitrary bytes and on a signed blob changed by
//! the input: only the unchanged blob is accepted, and nothing panics.
#![no_main]

use std::sync::LazyLock;

use libfuzzer_sys::fuzz_target;
use snake_policy::PolicyKey;
use snake_policy::signed::{open, trailer};

static SIGNED: LazyLock<Vec<u8>> = LazyLock::new(|| {
    let blob: &[u8] = include_bytes!("../../golden/n5_h16.blob");
    [blob, &trailer(blob, &PolicyKey::development_signer())[..]].concat()
});

fuzz_target!(|data: &[u8]| {
    let key = PolicyKey::DEVELOPMENT;
    assert!(open(data, &key).is_err() || data == SIGNED.as_slice());
    // The input as an XOR mask over the signed blob, from a position its first two bytes give.
    let Some((at, mask)) = data.split_first_chunk::<2>() else { return };
    let mut changed = SIGNED.clone();
    let start = usize::from(u16::from_le_bytes(*at)) % changed.len();
    for (b, m) in changed[start..].iter_mut().zip(mask) {
        *b ^= m;
    }
    assert_eq!(open(&changed, &key).is_ok(), changed == *SIGNED);
});
