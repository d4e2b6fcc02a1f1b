//! Every damaged blob is refused: each single-bit flip, each truncation, a wrong N, a wrong version,
//! and layers that do not fit the checks even under a valid CRC.

use snake_protocol::transfer::crc32;

use super::golden::N5;
use crate::blob::decode;
use crate::{BlobError, Layer, MAX_WEIGHTS, Policy, Requant};

/// `body` with a fresh CRC, so the checks after the CRC are the ones tested.
fn sealed(body: &[u8]) -> Vec<u8> {
    let mut blob = body.to_vec();
    blob.extend(crc32(body).to_le_bytes());
    blob
}

fn body(blob: &[u8]) -> &[u8] {
    &blob[..blob.len() - 4]
}

fn load(blob: &[u8], modules: u8) -> Result<(), BlobError> {
    Policy::load(blob, modules, &mut vec![0; MAX_WEIGHTS]).map(|_| ())
}

#[test]
fn every_bit_flip_is_refused() {
    let mut blob = N5.to_vec();
    for bit in 0..blob.len() * 8 {
        blob[bit / 8] ^= 1 << (bit % 8);
        assert!(load(&blob, 5).is_err(), "bit {bit}");
        blob[bit / 8] ^= 1 << (bit % 8);
    }
    assert!(load(&blob, 5).is_ok());
}

#[test]
fn every_truncation_is_refused() {
    for len in 0..N5.len() {
        assert!(load(&N5[..len], 5).is_err(), "length {len}");
    }
    assert_eq!(load(&N5[..3], 5), Err(BlobError::Truncated));
    assert_eq!(load(&sealed(&N5[..200]), 5), Err(BlobError::Truncated));
    let mut long = body(N5).to_vec();
    long.push(0);
    assert_eq!(load(&sealed(&long), 5), Err(BlobError::Malformed));
}

#[test]
fn wrong_n_version_and_magic_are_refused() {
    assert_eq!(load(N5, 7), Err(BlobError::WrongModules));
    let mut b = body(N5).to_vec();
    assert_eq!(b[4], 2, "version 2 is one varint byte after the magic");
    b[4] = 1;
    assert_eq!(load(&sealed(&b), 5), Err(BlobError::UnsupportedVersion), "the int8 format of version 1");
    b[4] = 2;
    b[0] = b'X';
    assert_eq!(load(&sealed(&b), 5), Err(BlobError::BadMagic));
    b[0] = b'S';
    assert_eq!(b[5], 5, "N follows the version");
    b[5] = 7;
    assert_eq!(load(&sealed(&b), 7), Err(BlobError::BadShape));
    b[5] = 1;
    assert_eq!(load(&sealed(&b), 1), Err(BlobError::ModulesOutOfRange));
    b[5] = crate::blob::SHARED;
    assert_eq!(load(&sealed(&b), 5), Err(BlobError::BadShape), "dense layers are not a shared network");
    let mut crc = N5.to_vec();
    *crc.last_mut().unwrap() ^= 1;
    assert_eq!(load(&crc, 5), Err(BlobError::BadCrc));
}

/// Re-encodes the golden policy with its middle layer changed by `f`, then loads it.
fn with_layer(f: impl FnOnce(&mut Layer<'_>)) -> Result<(), BlobError> {
    let (modules, mut layers, _) = decode(N5).unwrap();
    f(&mut layers[1]);
    let mut buf = vec![0u8; 4096];
    let len = crate::blob::encode(modules, &layers, None, &mut buf).unwrap();
    load(&buf[..len], 5)
}

#[test]
fn out_of_range_layers_are_refused() {
    assert!(with_layer(|_| ()).is_ok());
    assert_eq!(
        with_layer(|l| l.scale[3] = Requant { multiplier: 5, shift: 0 }).err(),
        Some(BlobError::BadScale)
    );
    assert_eq!(with_layer(|l| l.scale[0].shift = -32).err(), Some(BlobError::BadScale));
    assert_eq!(with_layer(|l| l.bias[2] = crate::BIAS_LIMIT + 1).err(), Some(BlobError::BadBias));
    assert_eq!(with_layer(|l| l.weights = &l.weights[1..]).err(), Some(BlobError::BadShape));
    assert_eq!(with_layer(|l| l.inputs += 1).err(), Some(BlobError::BadShape));
    assert_eq!(
        with_layer(|l| {
            l.bias.pop();
        })
        .err(),
        Some(BlobError::BadShape)
    );
}

proptest::proptest! {
    /// Arbitrary bytes, and valid blobs with arbitrary bytes overwritten, load or fail but never panic.
    #[test]
    fn arbitrary_bytes_never_panic(
        bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..2000),
        at in 0usize..1128,
        patch in proptest::collection::vec(proptest::prelude::any::<u8>(), 1..8),
    ) {
        let _ = load(&bytes, 5);
        let mut blob = N5.to_vec();
        let end = (at + patch.len()).min(blob.len());
        blob[at..end].copy_from_slice(&patch[..end - at]);
        proptest::prop_assert!(load(&blob, 5).is_err() || blob == N5);
    }
}

#[test]
fn a_residual_blob_carries_its_base_and_an_out_of_range_one_is_refused() {
    use crate::residual::Base;
    let (modules, layers, none) = decode(N5).unwrap();
    assert_eq!(none, None);
    let encoded = |base| {
        let mut buf = vec![0u8; 4096];
        let len = crate::blob::encode(modules, &layers, Some(base), &mut buf).unwrap();
        buf.truncate(len);
        buf
    };
    let blob = encoded(Base::SERPENOID);
    assert_eq!(blob.len(), N5.len() + 12, "three f32 after the layers");
    let mut store = vec![0; MAX_WEIGHTS];
    assert_eq!(Policy::load(&blob, 5, &mut store).unwrap().base(), Some(Base::SERPENOID));
    assert_eq!(Policy::load(N5, 5, &mut store).unwrap().base(), None);
    assert_eq!(load(&encoded(Base { kp: -1.0, ..Base::SERPENOID }), 5), Err(BlobError::BadBase));
    assert_eq!(
        load(&encoded(Base { amplitude_deg: f32::NAN, ..Base::SERPENOID }), 5),
        Err(BlobError::BadBase)
    );
    // A base cut short, or bytes after it, under a valid CRC.
    assert_eq!(load(&sealed(&body(&blob)[..body(&blob).len() - 1]), 5), Err(BlobError::Malformed));
    let mut longer = body(&blob).to_vec();
    longer.push(0);
    assert_eq!(load(&sealed(&longer), 5), Err(BlobError::Malformed));
}
