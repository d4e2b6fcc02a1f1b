//! The policy blob: what the quantizer writes, the bus carries (`TransferKind::PolicyBlob`) and the
//! brain loads.
//!
//! Layout: the postcard encoding of `(magic, version, N, [layer; 3])`, N being [`SHARED`] for an
//! actor of any length (shared across joints, [`Shape::Shared`], its window told by the first
//! layer's width), each layer as
//! [`Layer`] (widths, weight bytes, biases, requantisation scales), followed by the CRC-32 of those
//! bytes, little-endian (the protocol's CRC, the one the segmented transfer also checks). A residual
//! actor's blob has its [`Base`] after the layers, before the CRC: a blob without one loads as
//! before, and firmware older than the residual actor refuses one with it as
//! [`BlobError::Malformed`]. Loading
//! checks, in order: the magic, the version, the CRC, the encoding (no trailing bytes) ([`decode`]),
//! every shape and range ([`Policy::new`]) and N. Anything else is refused; the brain then stays in its safe mode.

use serde::{Deserialize, Serialize};
use snake_protocol::transfer::crc32;

use crate::layer::Layer;
use crate::modular::Window;
use crate::policy::{LAYERS, Policy, Shape};
use crate::residual::Base;

/// First bytes of every blob.
pub const MAGIC: [u8; 4] = *b"SNKP";
/// Format version this firmware reads; bumped whenever the layout, the arithmetic or the observation
/// normalisation changes meaning.
pub const VERSION: u16 = 2;

/// The N of a shared actor's blob, which runs on any N. Firmware older than the shared actor
/// refuses it as [`BlobError::ModulesOutOfRange`].
pub const SHARED: u8 = 0;

const CRC_BYTES: usize = 4;

/// Why a blob was refused. Numbers are stable (they go in logs and on the bus).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum BlobError {
    /// Shorter than its header and CRC, or than the lengths it announces.
    Truncated = 1,
    /// Does not start with [`MAGIC`].
    BadMagic = 2,
    /// A format version other than [`VERSION`].
    UnsupportedVersion = 3,
    /// The CRC-32 does not match the bytes.
    BadCrc = 4,
    /// Not a postcard encoding of a policy, or bytes after it.
    Malformed = 5,
    /// N outside `MIN_MODULES..=MAX_MODULES` (and not [`SHARED`]).
    ModulesOutOfRange = 6,
    /// A valid policy, but for a snake with another number of modules.
    WrongModules = 7,
    /// Layer widths that do not chain from 6N-3 to N-1, exceed `MAX_HIDDEN`, or disagree with the
    /// lengths of their weights, biases or scales.
    BadShape = 8,
    /// A requantisation mantissa not normalised or a shift out of range.
    BadScale = 9,
    /// A bias beyond `BIAS_LIMIT`.
    BadBias = 10,
    /// The caller's weight store is smaller than the policy's weights.
    NoRoom = 11,
    /// No signature trailer ([`signed`](crate::signed)): the brain takes signed blobs only.
    Unsigned = 12,
    /// Signed, but with another key than the one the brain trusts.
    WrongKey = 13,
    /// The signature does not match the blob: forged, or changed after signing.
    BadSignature = 14,
    /// A residual base out of range ([`Base::validate`]).
    BadBase = 15,
}

/// The buffer cannot hold the blob.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BufferTooSmall;

#[derive(Serialize, Deserialize)]
struct Header {
    magic: [u8; 4],
    version: u16,
}

/// What a blob holds.
pub type Decoded<'b> = (u8, [Layer<'b>; LAYERS], Option<Base>);

/// The N, layers and residual base of a blob whose magic, version, CRC and encoding are right, and
/// whose base is in range; the layers are not yet checked against each other ([`Policy::new`] does
/// that).
pub fn decode(blob: &[u8]) -> Result<Decoded<'_>, BlobError> {
    let body_len = blob.len().checked_sub(CRC_BYTES).ok_or(BlobError::Truncated)?;
    let (body, crc) = blob.split_at(body_len);
    let (header, _) = postcard::take_from_bytes::<Header>(body).map_err(decode_error)?;
    if header.magic != MAGIC {
        return Err(BlobError::BadMagic);
    }
    if header.version != VERSION {
        return Err(BlobError::UnsupportedVersion);
    }
    if crc32(body).to_le_bytes() != crc {
        return Err(BlobError::BadCrc);
    }
    let ((_, modules, layers), rest): ((Header, u8, [Layer<'_>; LAYERS]), _) =
        postcard::take_from_bytes(body).map_err(decode_error)?;
    if rest.is_empty() {
        return Ok((modules, layers, None));
    }
    let (base, rest) = postcard::take_from_bytes::<Base>(rest).map_err(|_| BlobError::Malformed)?;
    if !rest.is_empty() {
        return Err(BlobError::Malformed);
    }
    base.validate().map_err(|_| BlobError::BadBase)?;
    Ok((modules, layers, Some(base)))
}

/// Writes the blob of an N-module actor, with a residual actor's base, into `buf`, returning its
/// length. The layers are written as given; [`Policy::new`] tells whether they would load.
pub fn encode(
    modules: u8,
    layers: &[Layer<'_>; LAYERS],
    base: Option<Base>,
    buf: &mut [u8],
) -> Result<usize, BufferTooSmall> {
    let header = Header { magic: MAGIC, version: VERSION };
    let mut len = postcard::to_slice(&(&header, modules, layers), buf).map_err(|_| BufferTooSmall)?.len();
    if let Some(base) = base {
        let rest = buf.get_mut(len..).ok_or(BufferTooSmall)?;
        len += postcard::to_slice(&base, rest).map_err(|_| BufferTooSmall)?.len();
    }
    let crc = crc32(buf.get(..len).ok_or(BufferTooSmall)?).to_le_bytes();
    buf.get_mut(len..len + CRC_BYTES).ok_or(BufferTooSmall)?.copy_from_slice(&crc);
    Ok(len + CRC_BYTES)
}

impl<'w> Policy<'w> {
    /// Checks `blob` and returns the policy it holds, if it is for a snake of `modules` modules (a
    /// shared actor's is for any), with its weights unpacked into `store` (see [`Policy::new`]).
    pub fn load(blob: &[u8], modules: u8, store: &'w mut [i16]) -> Result<Self, BlobError> {
        let (n, layers, base) = decode(blob)?;
        Self::load_layers(n, &layers, modules, store).map(|p| p.with_base(base))
    }

    fn load_layers(
        n: u8,
        layers: &[Layer<'_>; LAYERS],
        modules: u8,
        store: &'w mut [i16],
    ) -> Result<Self, BlobError> {
        if n == SHARED {
            // The first layer's width says which window it reads: a blob has no field for it, so
            // the blobs written before the fault-aware window load as they did.
            let [first, ..] = layers;
            let window = Window::for_inputs(usize::from(first.inputs)).ok_or(BlobError::BadShape)?;
            return Policy::new(modules, Shape::Shared(window), layers, store);
        }
        let policy = Policy::new(n, Shape::Dense, layers, store)?;
        if n != modules {
            return Err(BlobError::WrongModules);
        }
        Ok(policy)
    }
}

fn decode_error(e: postcard::Error) -> BlobError {
    match e {
        postcard::Error::DeserializeUnexpectedEnd => BlobError::Truncated,
        _ => BlobError::Malformed,
    }
}
