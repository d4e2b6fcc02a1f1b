//! Signed policy blobs: only the key holder changes what the robot runs.
//!
//! A signed blob is the blob followed by a trailer: `SNKS`, the signing key's id (the first 8 bytes
//! of its Ed25519 public key) and the Ed25519 signature of the blob's bytes. The blob's CRC catches
//! noise; the signature catches intent: a blob from anyone without the secret key, or changed after
//! signing, is refused. [`Policy::load_signed`] checks the trailer before it touches the weight
//! store, so a refused blob leaves the caller's running policy as it was.
//!
//! [`PolicyKey::DEVELOPMENT`] is the key the SIL, the tests and the shipped policies use. Its
//! secret seed is public ([`DEVELOPMENT_SEED`]): a real robot's brain is built with its own key
//! (`snake keygen`, docs/security.md).

/// The secret key of the signing side (the Ed25519 implementation's).
pub use ed25519_dalek::SigningKey;
use ed25519_dalek::{Signature, Signer, VerifyingKey};

use crate::blob::BlobError;
use crate::policy::Policy;

/// First bytes of the trailer.
pub const MAGIC: [u8; 4] = *b"SNKS";
/// Bytes of a key id.
pub const KEY_ID_BYTES: usize = 8;
/// Bytes the trailer adds to a blob.
pub const TRAILER_BYTES: usize = MAGIC.len() + KEY_ID_BYTES + Signature::BYTE_SIZE;

/// The public key a brain trusts to sign its policies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PolicyKey(pub [u8; 32]);

/// Seed of the development key pair. It is public: anything it signs is for simulators and tests.
pub const DEVELOPMENT_SEED: [u8; 32] = *b"snake-robot development key 0001";

impl PolicyKey {
    /// The public key of [`DEVELOPMENT_SEED`] (checked by a test).
    pub const DEVELOPMENT: Self = Self([
        0xf9, 0x61, 0x9a, 0x63, 0x43, 0xdb, 0x3c, 0x1a, 0x57, 0xcf, 0xd1, 0x09, 0xf8, 0xd1, 0x90, 0x1a, 0x76,
        0x06, 0xa5, 0x70, 0x38, 0x11, 0xd9, 0xdb, 0x69, 0x7a, 0xbd, 0xe5, 0x53, 0x5e, 0x4e, 0x90,
    ]);

    /// The development signing key ([`DEVELOPMENT_SEED`]).
    pub fn development_signer() -> SigningKey {
        SigningKey::from_bytes(&DEVELOPMENT_SEED)
    }

    /// The public key of `signer`.
    pub fn of(signer: &SigningKey) -> Self {
        Self(signer.verifying_key().to_bytes())
    }

    /// Its id: the first [`KEY_ID_BYTES`] bytes.
    pub fn id(&self) -> [u8; KEY_ID_BYTES] {
        let mut id = [0; KEY_ID_BYTES];
        id.iter_mut().zip(self.0).for_each(|(d, s)| *d = s);
        id
    }
}

/// The 32 bytes written as 64 hex digits (how key files hold keys, `snake keygen`'s), surrounding
/// whitespace ignored; `None` for anything else.
pub fn parse_hex32(text: &str) -> Option<[u8; 32]> {
    let digits = text.trim().as_bytes();
    if digits.len() != 64 {
        return None;
    }
    let mut out = [0u8; 32];
    for (b, pair) in out.iter_mut().zip(digits.chunks_exact(2)) {
        let &[high, low] = pair else { return None };
        let nibble = |c: u8| char::from(c).to_digit(16);
        *b = (nibble(high)? * 16 + nibble(low)?) as u8;
    }
    Some(out)
}

/// The trailer that signs `blob` with `signer`.
pub fn trailer(blob: &[u8], signer: &SigningKey) -> [u8; TRAILER_BYTES] {
    let signature = signer.sign(blob).to_bytes();
    let id = PolicyKey::of(signer).id();
    let mut out = [0; TRAILER_BYTES];
    let parts = MAGIC.iter().chain(&id).chain(signature.iter());
    out.iter_mut().zip(parts).for_each(|(d, s)| *d = *s);
    out
}

/// The blob inside `signed` if `key` signed it.
pub fn open<'a>(signed: &'a [u8], key: &PolicyKey) -> Result<&'a [u8], BlobError> {
    let split = signed.len().checked_sub(TRAILER_BYTES).ok_or(BlobError::Unsigned)?;
    let (blob, trailer) = signed.split_at(split);
    let (magic, rest) = trailer.split_at(MAGIC.len());
    let (id, signature) = rest.split_at(KEY_ID_BYTES);
    if magic != MAGIC {
        return Err(BlobError::Unsigned);
    }
    if id != key.id() {
        return Err(BlobError::WrongKey);
    }
    let signature = Signature::from_slice(signature).map_err(|_| BlobError::BadSignature)?;
    // Strict: no small-order key or non-canonical signature gets a blob past the check.
    let key = VerifyingKey::from_bytes(&key.0).map_err(|_| BlobError::BadSignature)?;
    key.verify_strict(blob, &signature).map_err(|_| BlobError::BadSignature)?;
    Ok(blob)
}

impl<'w> Policy<'w> {
    /// [`Policy::load`] of a signed blob: the signature is checked first, against `key`.
    pub fn load_signed(
        signed: &[u8],
        key: &PolicyKey,
        modules: u8,
        store: &'w mut [i16],
    ) -> Result<Self, BlobError> {
        Policy::load(open(signed, key)?, modules, store)
    }
}
