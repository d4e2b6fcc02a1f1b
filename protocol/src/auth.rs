//! Authorised configuration (docs/security.md): a joint node takes parameter writes, parameter
//! sets and `LoadDefaults` only inside a time-limited session, which the brain opens by
//! challenge-response.
//!
//! 1. The brain asks the module for a challenge ([`AuthOp::Request`]).
//! 2. The module answers with a fresh nonce ([`AuthOp::Challenge`]): unique per boot salt and
//!    request, and good for one answer.
//! 3. The brain answers with `seconds` and the tag HMAC-SHA256(module secret, `snake-auth-v1` ‖
//!    module ‖ nonce ‖ seconds), truncated to [`TAG_BYTES`] ([`AuthOp::Open`]).
//! 4. The module checks the tag, opens the session for `seconds` (at most [`MAX_SESSION_S`]) and
//!    says so ([`AuthOp::Status`]); [`AuthOp::Close`] ends it early.
//!
//! A recorded `Open` answers a nonce that will never be issued again, so replaying a log opens
//! nothing. Each module has its own secret, derived from the robot's ([`RobotSecret::module`]):
//! a module that gives its secret away gives away no other module's.
//!
//! Layout (function 15, node field = the module, either direction): `[op, ...]`, op 0 request
//! `[0]`, 1 challenge `[1, nonce: 6]`, 2 open `[2, seconds, tag: 6]`, 3 status `[3, status,
//! seconds]`, 4 close `[4]`.

use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

use crate::DecodeError;
use crate::enums::wire_enum;
use crate::id::ModuleId;
use crate::wire::{Reader, Writer, exact_len};

/// Bytes of a challenge's nonce.
pub const NONCE_BYTES: usize = 6;
/// Bytes of the truncated tag that answers it.
pub const TAG_BYTES: usize = 6;
/// The longest session a module opens, s.
pub const MAX_SESSION_S: u8 = 30;

wire_enum!(
    /// A module's answer to an `Open` or a `Close`.
    AuthStatus, "status" {
        /// The session is open for the seconds given.
        Opened = 0,
        /// The tag does not answer the challenge: the session stays closed.
        BadTag = 1,
        /// No challenge was outstanding (never asked, already answered, or replaced).
        NoChallenge = 2,
        /// The session is closed.
        Closed = 3,
    }
);

/// One step of a session's handshake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AuthOp {
    /// Brain to module: send a challenge.
    Request,
    /// Module to brain: the challenge to answer.
    Challenge {
        /// Never issued before by this module.
        nonce: [u8; NONCE_BYTES],
    },
    /// Brain to module: open a session for `seconds`.
    Open {
        /// Session length asked for.
        seconds: u8,
        /// The truncated HMAC of the challenge ([`ModuleSecret::tag`]).
        tag: [u8; TAG_BYTES],
    },
    /// Module to brain: what became of an `Open` or `Close`.
    Status {
        /// The outcome.
        status: AuthStatus,
        /// Seconds the session stays open (0 unless opened).
        seconds: u8,
    },
    /// Brain to module: close the session now.
    Close,
}

/// A session handshake frame about `module`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Auth {
    /// The module whose session it is.
    pub module: ModuleId,
    /// The step.
    pub op: AuthOp,
}

impl Auth {
    pub(crate) fn parse(module: ModuleId, data: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(data, 1, 8)?;
        let op = match r.u8()? {
            0 => exact_len(data, 1).map(|()| AuthOp::Request)?,
            1 => {
                exact_len(data, 7)?;
                AuthOp::Challenge { nonce: r.array()? }
            }
            2 => {
                exact_len(data, 8)?;
                AuthOp::Open { seconds: r.u8()?, tag: r.array()? }
            }
            3 => {
                exact_len(data, 3)?;
                AuthOp::Status { status: AuthStatus::from_code(r.u8()?)?, seconds: r.u8()? }
            }
            4 => exact_len(data, 1).map(|()| AuthOp::Close)?,
            other => return Err(DecodeError::BadValue { field: "op", value: other.into() }),
        };
        Ok(Self { module, op })
    }

    pub(crate) fn emit(&self, w: &mut Writer<8>) {
        match self.op {
            AuthOp::Request => w.u8(0),
            AuthOp::Challenge { nonce } => w.u8(1).bytes(&nonce),
            AuthOp::Open { seconds, tag } => w.u8(2).u8(seconds).bytes(&tag),
            AuthOp::Status { status, seconds } => w.u8(3).u8(status as u8).u8(seconds),
            AuthOp::Close => w.u8(4),
        };
    }
}

type HmacSha256 = Hmac<Sha256>;

pub(crate) fn hmac(key: &[u8; 32], parts: &[&[u8]]) -> [u8; 32] {
    // HMAC takes a key of any length: this never fails.
    let Ok(mut mac) = HmacSha256::new_from_slice(key) else { return [0; 32] };
    parts.iter().for_each(|p| mac.update(p));
    mac.finalize().into_bytes().into()
}

/// The robot's configuration secret, which the brain holds (provisioned once, like a node id).
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct RobotSecret(pub [u8; 32]);

impl RobotSecret {
    /// The development secret of the SIL and the tests: public, so for simulators only.
    pub const DEVELOPMENT: Self = Self(*b"snake-robot development secret 1");

    /// The secret module `module` is provisioned with.
    pub fn module(&self, module: ModuleId) -> ModuleSecret {
        ModuleSecret(hmac(&self.0, &[b"snake-module-v1", &[module.get()]]))
    }
}

impl core::fmt::Debug for RobotSecret {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("RobotSecret(..)")
    }
}

/// One module's configuration secret.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ModuleSecret(pub [u8; 32]);

impl ModuleSecret {
    /// The tag that opens `module`'s session for `seconds` against `nonce`.
    pub fn tag(&self, module: ModuleId, nonce: &[u8; NONCE_BYTES], seconds: u8) -> [u8; TAG_BYTES] {
        let full = hmac(&self.0, &[b"snake-auth-v1", &[module.get()], nonce, &[seconds]]);
        let mut tag = [0; TAG_BYTES];
        tag.iter_mut().zip(full).for_each(|(t, f)| *t = f);
        tag
    }

    /// The `counter`th nonce of a boot with `salt`: distinct for distinct (salt, counter), and
    /// unpredictable without the secret.
    pub fn nonce(&self, salt: u64, counter: u32) -> [u8; NONCE_BYTES] {
        let full = hmac(&self.0, &[b"snake-nonce-v1", &salt.to_le_bytes(), &counter.to_le_bytes()]);
        let mut nonce = [0; NONCE_BYTES];
        nonce.iter_mut().zip(full).for_each(|(n, f)| *n = f);
        nonce
    }
}

impl core::fmt::Debug for ModuleSecret {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("ModuleSecret(..)")
    }
}

/// Tags compared in time independent of where they differ.
pub fn tags_match(a: &[u8; TAG_BYTES], b: &[u8; TAG_BYTES]) -> bool {
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}
