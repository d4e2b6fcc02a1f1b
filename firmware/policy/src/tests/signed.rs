//! Signed blobs: the development key is what its seed gives, and every kind of unsigned, forged or
//! mis-keyed blob is refused before the weight store is touched.

use proptest::prelude::*;

use super::golden::N5;
use crate::signed::{self, SigningKey, TRAILER_BYTES};
use crate::{BlobError, MAX_WEIGHTS, Policy, PolicyKey};

fn signed_by(signer: &SigningKey, blob: &[u8]) -> Vec<u8> {
    [blob, &signed::trailer(blob, signer)[..]].concat()
}

/// Loads `signed` into a fresh store; the store comes back too, to see what the refusal left.
fn load(signed: &[u8]) -> (Result<(), BlobError>, Vec<i16>) {
    let mut store = vec![0; MAX_WEIGHTS];
    let result = Policy::load_signed(signed, &PolicyKey::DEVELOPMENT, 5, &mut store).map(|_| ());
    (result, store)
}

#[test]
fn the_development_key_is_its_seeds() {
    assert_eq!(PolicyKey::of(&PolicyKey::development_signer()), PolicyKey::DEVELOPMENT);
}

#[test]
fn a_blob_signed_with_the_trusted_key_loads_as_the_unsigned_one_would() {
    let blob = signed_by(&PolicyKey::development_signer(), N5);
    assert_eq!(blob.len(), N5.len() + TRAILER_BYTES);
    let (mut a, mut b) = (vec![0; MAX_WEIGHTS], vec![0; MAX_WEIGHTS]);
    let signed = Policy::load_signed(&blob, &PolicyKey::DEVELOPMENT, 5, &mut a).unwrap();
    assert_eq!(signed, Policy::load(N5, 5, &mut b).unwrap());
}

#[test]
fn unsigned_forged_and_mis_keyed_blobs_are_refused_and_leave_the_store_alone() {
    let good = signed_by(&PolicyKey::development_signer(), N5);
    let other = SigningKey::from_bytes(&[7; 32]);
    let mut changed = good.clone();
    changed[40] ^= 1; // a weight byte, CRC left as it was: the signature still covers it
    let mut bad_signature = good.clone();
    *bad_signature.last_mut().unwrap() ^= 0x80;
    // Signed by another key under the trusted key's id: a forgery that names the right key.
    let mut impostor = signed_by(&other, N5);
    let id_at = N5.len() + signed::MAGIC.len();
    impostor[id_at..id_at + signed::KEY_ID_BYTES].copy_from_slice(&PolicyKey::DEVELOPMENT.id());
    let cases: [(&str, &[u8], BlobError); 6] = [
        ("unsigned", N5, BlobError::Unsigned),
        ("shorter than a trailer", &good[..TRAILER_BYTES - 1], BlobError::Unsigned),
        ("signed by another key", &signed_by(&other, N5), BlobError::WrongKey),
        ("a byte changed after signing", &changed, BlobError::BadSignature),
        ("the signature changed", &bad_signature, BlobError::BadSignature),
        ("another key's signature under the trusted id", &impostor, BlobError::BadSignature),
    ];
    for (what, blob, want) in cases {
        let (result, store) = load(blob);
        assert_eq!(result, Err(want), "{what}");
        assert!(store.iter().all(|&w| w == 0), "{what}: the store was written");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// No byte of a signed blob can change without the signature refusing it.
    #[test]
    fn any_changed_byte_is_refused(at in 0..N5.len() + TRAILER_BYTES, flip in 1u8..=255) {
        let mut blob = signed_by(&PolicyKey::development_signer(), N5);
        blob[at] ^= flip;
        prop_assert!(load(&blob).0.is_err());
    }

    /// A key file's text is the key's bytes, whatever the case of its digits and the whitespace
    /// around them; one digit more, less or other is no key.
    #[test]
    fn key_text_reads_back_as_its_bytes(key in any::<[u8; 32]>(), upper in any::<bool>(), at in 0usize..64) {
        let hex: String = key.iter().map(|b| if upper { format!("{b:02X}") } else { format!("{b:02x}") }).collect();
        prop_assert_eq!(signed::parse_hex32(&format!(" {hex}\n")), Some(key));
        prop_assert_eq!(signed::parse_hex32(&hex[1..]), None);
        prop_assert_eq!(signed::parse_hex32(&format!("{hex}0")), None);
        let mut bad = hex.into_bytes();
        bad[at] = b'g';
        prop_assert_eq!(signed::parse_hex32(core::str::from_utf8(&bad).unwrap()), None);
    }

    #[test]
    fn arbitrary_bytes_are_refused_without_panicking(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        prop_assert!(load(&bytes).0.is_err());
    }
}
