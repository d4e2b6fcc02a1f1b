//! Where the brain's policy comes from: a blob in flash, or one that arrives over the robot bus as a
//! `TransferKind::PolicyBlob` transfer.
//!
//! The caller owns the weight store and the [`Policy`] that borrows it, so the brain holds no
//! borrow and outlives any policy: to replace one, the caller drops it and loads the next into the
//! same store ([`Brain::load_policy`](crate::Brain::load_policy) for a blob in flash,
//! [`Brain::load_received`](crate::Brain::load_received) for one from the bus). Either must be
//! signed by the key in the brain's configuration (`snake_policy::signed`). A blob that fails any
//! check is refused, counted and reported in the brain's heartbeat (`rejected`), and the caller has
//! no policy to pass: the brain stays on the serpenoid.

use snake_policy::{BlobError, Policy, PolicyKey, signed};
use snake_protocol::transfer::{
    AckStatus, Reassembler, TransferAck, TransferControl, TransferData, TransferKind,
};
use snake_protocol::{Message, Source};

/// The policy loader and the bus inbox of `BLOB` bytes it reassembles transfers in.
#[derive(Debug)]
pub(crate) struct Loader<const BLOB: usize> {
    key: PolicyKey,
    modules: u8,
    inbox: Reassembler<BLOB>,
    /// A policy blob arrived complete and waits for [`Loader::load_received`].
    received: bool,
    /// Blobs refused.
    pub(crate) refused: u32,
    /// Why the last refused blob was refused.
    pub(crate) last_refusal: Option<BlobError>,
    /// Transfers ended with an error acknowledgement (CRC, length, sequence, size).
    pub(crate) transfers_failed: u32,
}

impl<const BLOB: usize> Loader<BLOB> {
    /// A loader of blobs signed by `key` for a robot of `modules` modules.
    pub(crate) fn new(key: PolicyKey, modules: u8) -> Self {
        Self {
            key,
            modules,
            inbox: Reassembler::new(Source::Brain, &[TransferKind::PolicyBlob]),
            received: false,
            refused: 0,
            last_refusal: None,
            transfers_failed: 0,
        }
    }

    /// The chain has `modules` modules now: blobs are checked for it.
    pub(crate) fn set_modules(&mut self, modules: u8) {
        self.modules = modules;
    }

    /// Checks `blob`: its signature first, then its format and module count; then unpacks it into
    /// `store` (`snake_policy::MAX_WEIGHTS` entries always do). A refusal is counted, and leaves
    /// `store` untouched when the signature is what fails.
    pub(crate) fn load<'w>(&mut self, blob: &[u8], store: &'w mut [i16]) -> Result<Policy<'w>, BlobError> {
        let loaded = Policy::load_signed(blob, &self.key, self.modules, store);
        self.count_refusal(loaded)
    }

    /// Whether a blob arrived complete and waits for [`Loader::load_received`].
    pub(crate) fn received(&self) -> bool {
        self.received
    }

    /// Loads the blob that arrived, as [`Loader::load`] does; `None` when none waits. Each arrival
    /// is loaded once.
    pub(crate) fn load_received<'w>(
        &mut self,
        store: &'w mut [i16],
    ) -> Option<Result<Policy<'w>, BlobError>> {
        if !core::mem::take(&mut self.received) {
            return None;
        }
        let Some((TransferKind::PolicyBlob, blob)) = self.inbox.completed() else { return None };
        let loaded = Policy::load_signed(blob, &self.key, self.modules, store);
        Some(self.count_refusal(loaded))
    }

    /// Checks the signature of the blob that arrived without loading it; a refused one is counted
    /// and dropped. `None` when none waits.
    pub(crate) fn check_received(&mut self) -> Option<Result<(), BlobError>> {
        if !self.received {
            return None;
        }
        let Some((TransferKind::PolicyBlob, blob)) = self.inbox.completed() else { return None };
        let checked = signed::open(blob, &self.key).map(|_| ());
        if let Err(e) = checked {
            self.received = false;
            self.refuse(e);
        }
        Some(checked)
    }

    fn count_refusal<'w>(&mut self, loaded: Result<Policy<'w>, BlobError>) -> Result<Policy<'w>, BlobError> {
        if let Err(e) = loaded {
            self.refuse(e);
        }
        loaded
    }

    fn refuse(&mut self, e: BlobError) {
        self.refused = self.refused.saturating_add(1);
        self.last_refusal = Some(e);
    }

    /// Takes a transfer's control frame, handing `send` its acknowledgement.
    pub(crate) fn on_control(&mut self, c: &TransferControl, send: &mut impl FnMut(Message)) {
        if matches!(c, TransferControl::Start { .. }) {
            // A new transfer replaces the reassembler's last payload.
            self.received = false;
        }
        if let Some(ack) = self.inbox.on_control(c) {
            self.received = ack.status == AckStatus::Complete;
            self.acknowledge(ack, send);
        }
    }

    /// Takes a transfer's data frame, handing `send` its acknowledgement.
    pub(crate) fn on_data(&mut self, d: &TransferData, send: &mut impl FnMut(Message)) {
        if let Some(ack) = self.inbox.on_data(d) {
            self.acknowledge(ack, send);
        }
    }

    fn acknowledge(&mut self, ack: TransferAck, send: &mut impl FnMut(Message)) {
        if !matches!(ack.status, AckStatus::Ready | AckStatus::Complete) {
            self.transfers_failed = self.transfers_failed.saturating_add(1);
        }
        send(Message::TransferAck(ack));
    }
}
