//! The blob loader on arbitrary bytes. Each input is tried as it is (so the CRC check itself is
//! fuzzed) and sealed with a fresh CRC (so mutations reach the decoder and the shape and range checks
//! behind it). The first byte is the expected N. A blob that loads must run without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use snake_policy::{MAX_WEIGHTS, Policy, Scratch};
use snake_protocol::transfer::crc32;

fuzz_target!(|data: &[u8]| {
    let Some((&modules, body)) = data.split_first() else { return };
    let mut sealed = body.to_vec();
    sealed.extend(crc32(body).to_le_bytes());
    let mut store = vec![0i16; MAX_WEIGHTS];
    for blob in [body, &sealed[..]] {
        if let Ok(policy) = Policy::load(blob, modules, &mut store) {
            for fill in [i16::MIN, 0, i16::MAX] {
                let observation = vec![fill; policy.layout().observation_len()];
                assert!(policy.act(&observation, &mut Scratch::new()).is_ok());
            }
        }
    }
});
