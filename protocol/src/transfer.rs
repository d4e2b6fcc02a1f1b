//! Segmented transfers: payloads larger than a frame (policy blobs, parameter sets).
//!
//! A transfer is a `Start` (kind, session, length), the payload in data frames of up to seven bytes,
//! each with a wrapping sequence number, and an `End` with the CRC-32 (ISO-HDLC, as zlib) of the
//! payload. The receiver answers `Start` with `Ready` and `End` with `Complete` or the reason it
//! refused, and drops the session on any error. Typed payloads are encoded with postcard.
//!
//! The [`Reassembler`] is sans-IO: the node feeds it frames and sends the acks it returns.

use serde::{Deserialize, Serialize};

use crate::DecodeError;
use crate::enums::{Axis, wire_enum};
use crate::id::{Destination, Source};
use crate::message::ParamId;
use crate::wire::{Reader, Writer, exact_len};

/// Payload bytes carried by one data frame.
pub const SEGMENT_BYTES: usize = 7;

const CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// CRC-32 (ISO-HDLC, the zlib and Ethernet polynomial) of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    CRC32.checksum(bytes)
}

wire_enum!(
    /// What a transfer carries.
    TransferKind, "kind" {
        /// A policy blob for the brain (format of `snake-policy`).
        PolicyBlob = 1,
        /// A postcard-encoded [`ParamSet`] for a joint node.
        ParamSet = 2,
    }
);

wire_enum!(
    /// A receiver's answer.
    AckStatus, "status" {
        /// `Start` accepted; send the data.
        Ready = 0,
        /// Every byte arrived and the CRC matches.
        Complete = 1,
        /// The CRC of the received bytes differs from the one in `End`.
        CrcMismatch = 2,
        /// The announced length exceeds the receiver's buffer.
        TooLarge = 3,
        /// A data frame was missing or repeated.
        OutOfSequence = 4,
        /// The sender aborted.
        Aborted = 5,
        /// This receiver does not take this kind of payload.
        UnexpectedKind = 6,
        /// Data or `End` arrived for a session that is not open.
        NoSession = 7,
        /// `End` arrived before the announced length, or data ran past it.
        LengthMismatch = 8,
    }
);

/// Start, end or abort of a transfer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransferControl {
    /// Opens `session` for `len` bytes of `kind`. Layout: `[0, session, kind, len: u32]`.
    Start {
        /// Receiver.
        dest: Destination,
        /// Session number chosen by the sender.
        session: u8,
        /// What follows.
        kind: TransferKind,
        /// Payload length in bytes.
        len: u32,
    },
    /// Closes `session`. Layout: `[1, session, crc: u32]`.
    End {
        /// Receiver.
        dest: Destination,
        /// Session.
        session: u8,
        /// CRC-32 of the payload.
        crc: u32,
    },
    /// Abandons `session`. Layout: `[2, session]`.
    Abort {
        /// Receiver.
        dest: Destination,
        /// Session.
        session: u8,
    },
}

impl TransferControl {
    /// Receiver.
    pub fn dest(&self) -> Destination {
        match *self {
            TransferControl::Start { dest, .. }
            | TransferControl::End { dest, .. }
            | TransferControl::Abort { dest, .. } => dest,
        }
    }

    pub(crate) fn parse(dest: Destination, data: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(data, 2, 7)?;
        let op = r.u8()?;
        let session = r.u8()?;
        match op {
            0 => {
                exact_len(data, 7)?;
                let kind = TransferKind::from_code(r.u8()?)?;
                Ok(TransferControl::Start { dest, session, kind, len: r.u32()? })
            }
            1 => {
                exact_len(data, 6)?;
                Ok(TransferControl::End { dest, session, crc: r.u32()? })
            }
            2 => {
                exact_len(data, 2)?;
                Ok(TransferControl::Abort { dest, session })
            }
            other => Err(DecodeError::BadValue { field: "op", value: other.into() }),
        }
    }

    pub(crate) fn emit(&self, w: &mut Writer<8>) {
        match *self {
            TransferControl::Start { session, kind, len, .. } => {
                w.u8(0).u8(session).u8(kind as u8).u32(len);
            }
            TransferControl::End { session, crc, .. } => {
                w.u8(1).u8(session).u32(crc);
            }
            TransferControl::Abort { session, .. } => {
                w.u8(2).u8(session);
            }
        }
    }
}

/// One segment. Layout: `[seq, 1..=7 payload bytes]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TransferData {
    /// Receiver.
    pub dest: Destination,
    /// Segment number, starting at 0, wrapping.
    pub seq: u8,
    len: u8,
    bytes: [u8; SEGMENT_BYTES],
}

impl TransferData {
    /// A segment carrying `bytes` (1..=7 of them).
    pub fn new(dest: Destination, seq: u8, bytes: &[u8]) -> Option<Self> {
        if bytes.is_empty() || bytes.len() > SEGMENT_BYTES {
            return None;
        }
        let mut buf = [0; SEGMENT_BYTES];
        buf.get_mut(..bytes.len())?.copy_from_slice(bytes);
        Some(Self { dest, seq, len: bytes.len() as u8, bytes: buf })
    }

    /// The payload bytes.
    pub fn bytes(&self) -> &[u8] {
        self.bytes.get(..usize::from(self.len)).unwrap_or(&[])
    }

    pub(crate) fn parse(dest: Destination, data: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(data, 2, 8)?;
        let seq = r.u8()?;
        Self::new(dest, seq, r.rest()).ok_or(DecodeError::BadLength { min: 2, max: 8, got: data.len() })
    }

    pub(crate) fn emit(&self, w: &mut Writer<8>) {
        w.u8(self.seq).bytes(self.bytes());
    }
}

/// A receiver's answer. Layout: `[session, status, received: u32]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TransferAck {
    /// The receiver that answers.
    pub source: Source,
    /// Session.
    pub session: u8,
    /// Outcome.
    pub status: AckStatus,
    /// Payload bytes received so far.
    pub received: u32,
}

impl TransferAck {
    pub(crate) fn parse(source: Source, data: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(data, 6, 6)?;
        let session = r.u8()?;
        let status = AckStatus::from_code(r.u8()?)?;
        Ok(Self { source, session, status, received: r.u32()? })
    }

    pub(crate) fn emit(&self, w: &mut Writer<8>) {
        w.u8(self.session).u8(self.status as u8).u32(self.received);
    }
}

/// The frames of one transfer, in order: `Start`, the segments, `End`.
pub fn segments(
    dest: Destination,
    session: u8,
    kind: TransferKind,
    payload: &[u8],
) -> impl Iterator<Item = crate::Message> + '_ {
    use crate::Message;
    let start = TransferControl::Start { dest, session, kind, len: payload.len() as u32 };
    let end = TransferControl::End { dest, session, crc: crc32(payload) };
    let data = payload
        .chunks(SEGMENT_BYTES)
        .enumerate()
        .filter_map(move |(i, chunk)| TransferData::new(dest, i as u8, chunk).map(Message::TransferData));
    core::iter::once(Message::TransferControl(start))
        .chain(data)
        .chain(core::iter::once(Message::TransferControl(end)))
}

#[derive(Debug)]
enum Session {
    Idle,
    Open { session: u8, kind: TransferKind, len: u32, next_seq: u8 },
    Complete { kind: TransferKind },
}

/// Reassembles transfers into a buffer of `CAP` bytes.
#[derive(Debug)]
pub struct Reassembler<const CAP: usize> {
    me: Source,
    accepts: &'static [TransferKind],
    session: Session,
    buf: heapless::Vec<u8, CAP>,
}

impl<const CAP: usize> Reassembler<CAP> {
    /// A receiver answering as `me` that takes payloads of the kinds in `accepts`.
    pub const fn new(me: Source, accepts: &'static [TransferKind]) -> Self {
        Self { me, accepts, session: Session::Idle, buf: heapless::Vec::new() }
    }

    /// Handles a control frame; returns the ack to send, if any.
    pub fn on_control(&mut self, frame: &TransferControl) -> Option<TransferAck> {
        match *frame {
            TransferControl::Start { session, kind, len, .. } => {
                self.buf.clear();
                self.session = Session::Idle;
                let status = if !self.accepts.contains(&kind) {
                    AckStatus::UnexpectedKind
                } else if usize::try_from(len).map_or(true, |l| l > CAP) {
                    AckStatus::TooLarge
                } else {
                    self.session = Session::Open { session, kind, len, next_seq: 0 };
                    AckStatus::Ready
                };
                Some(self.ack(session, status))
            }
            TransferControl::End { session, crc, .. } => {
                let status = match self.session {
                    Session::Open { session: open, kind, len, .. } if open == session => {
                        if self.buf.len() as u32 != len {
                            AckStatus::LengthMismatch
                        } else if crc32(&self.buf) != crc {
                            AckStatus::CrcMismatch
                        } else {
                            self.session = Session::Complete { kind };
                            return Some(self.ack(session, AckStatus::Complete));
                        }
                    }
                    _ => AckStatus::NoSession,
                };
                Some(self.fail(session, status))
            }
            TransferControl::Abort { session, .. } => match self.session {
                Session::Open { session: open, .. } if open == session => {
                    Some(self.fail(session, AckStatus::Aborted))
                }
                _ => None,
            },
        }
    }

    /// Handles a data frame; returns an ack only when the frame ends the session with an error.
    pub fn on_data(&mut self, frame: &TransferData) -> Option<TransferAck> {
        let Session::Open { session, len, next_seq, .. } = &mut self.session else {
            return None;
        };
        let session = *session;
        if frame.seq != *next_seq {
            return Some(self.fail(session, AckStatus::OutOfSequence));
        }
        *next_seq = next_seq.wrapping_add(1);
        if self.buf.len() + frame.bytes().len() > *len as usize
            || self.buf.extend_from_slice(frame.bytes()).is_err()
        {
            return Some(self.fail(session, AckStatus::LengthMismatch));
        }
        None
    }

    /// The payload of the last completed transfer, until the next `Start`.
    pub fn completed(&self) -> Option<(TransferKind, &[u8])> {
        match self.session {
            Session::Complete { kind } => Some((kind, &self.buf)),
            _ => None,
        }
    }

    fn fail(&mut self, session: u8, status: AckStatus) -> TransferAck {
        let ack = self.ack(session, status);
        self.session = Session::Idle;
        self.buf.clear();
        ack
    }

    fn ack(&self, session: u8, status: AckStatus) -> TransferAck {
        TransferAck { source: self.me, session, status, received: self.buf.len() as u32 }
    }
}

/// Most parameters in one [`ParamSet`].
pub const PARAM_SET_MAX: usize = 48;

/// One parameter value of a [`ParamSet`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamEntry {
    /// The joint, as its wire code.
    pub axis: u8,
    /// The parameter.
    pub param: u8,
    /// The value.
    pub value: f32,
}

impl ParamEntry {
    /// The entry for `param` of `axis`.
    pub fn new(axis: Axis, param: ParamId, value: f32) -> Self {
        Self { axis: axis as u8, param: param.0, value }
    }
}

/// A configuration: many parameter writes applied together, as a [`TransferKind::ParamSet`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParamSet {
    /// The values, applied in order.
    pub entries: heapless::Vec<ParamEntry, PARAM_SET_MAX>,
}

/// Encodes `value` with postcard into `buf`, returning the bytes written.
pub fn encode_payload<'b, T: Serialize>(
    value: &T,
    buf: &'b mut [u8],
) -> Result<&'b mut [u8], postcard::Error> {
    postcard::to_slice(value, buf)
}

/// Decodes a postcard payload, refusing trailing bytes.
pub fn decode_payload<'de, T: Deserialize<'de>>(bytes: &'de [u8]) -> Result<T, postcard::Error> {
    match postcard::take_from_bytes(bytes)? {
        (value, []) => Ok(value),
        _ => Err(postcard::Error::DeserializeBadEncoding),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Message;
    use proptest::prelude::*;

    const ME: Source = Source::Brain;
    const KINDS: &[TransferKind] = &[TransferKind::PolicyBlob];

    /// Sends `frames` through the wire codec into `rx`, returning the acks.
    fn feed<const CAP: usize>(
        rx: &mut Reassembler<CAP>,
        frames: impl Iterator<Item = Message>,
    ) -> Vec<AckStatus> {
        frames
            .filter_map(|m| {
                let f = m.encode();
                match Message::decode(f.id().raw(), f.data()).unwrap() {
                    Message::TransferControl(c) => rx.on_control(&c),
                    Message::TransferData(d) => rx.on_data(&d),
                    other => panic!("unexpected {other:?}"),
                }
            })
            .map(|a| a.status)
            .collect()
    }

    #[test]
    fn crc_is_the_zlib_crc() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    proptest! {
        #[test]
        fn any_payload_reassembles(payload in proptest::collection::vec(any::<u8>(), 0..3000), session in any::<u8>()) {
            let mut rx = Reassembler::<4096>::new(ME, KINDS);
            let acks = feed(&mut rx, segments(Destination::All, session, TransferKind::PolicyBlob, &payload));
            prop_assert_eq!(acks, vec![AckStatus::Ready, AckStatus::Complete]);
            prop_assert_eq!(rx.completed(), Some((TransferKind::PolicyBlob, &payload[..])));
        }

        #[test]
        fn a_lost_or_corrupted_segment_is_refused(
            payload in proptest::collection::vec(any::<u8>(), 8..500),
            victim in any::<prop::sample::Index>(),
            corrupt in any::<bool>(),
        ) {
            let mut rx = Reassembler::<4096>::new(ME, KINDS);
            let frames: Vec<Message> = segments(Destination::All, 1, TransferKind::PolicyBlob, &payload).collect();
            let victim = 1 + victim.index(frames.len() - 2);
            let last_segment = victim == frames.len() - 2;
            let frames = frames.into_iter().enumerate().filter_map(|(i, m)| match (i == victim, m) {
                (false, m) => Some(m),
                (true, Message::TransferData(d)) if corrupt => {
                    let mut bytes = d.bytes().to_vec();
                    bytes[0] ^= 0x80;
                    Some(Message::TransferData(TransferData::new(d.dest, d.seq, &bytes).unwrap()))
                }
                (true, _) => None,
            });
            let acks = feed(&mut rx, frames);
            let expected = match (corrupt, last_segment) {
                (true, _) => AckStatus::CrcMismatch,
                (false, true) => AckStatus::LengthMismatch,
                (false, false) => AckStatus::OutOfSequence,
            };
            prop_assert_eq!(acks.get(1), Some(&expected));
            prop_assert_eq!(rx.completed(), None);
        }
    }

    #[test]
    fn wrong_kind_and_oversize_are_refused() {
        let mut rx = Reassembler::<16>::new(ME, KINDS);
        let acks = feed(&mut rx, segments(Destination::All, 0, TransferKind::ParamSet, &[1, 2, 3]));
        assert_eq!(acks, [AckStatus::UnexpectedKind, AckStatus::NoSession]);
        let acks = feed(&mut rx, segments(Destination::All, 0, TransferKind::PolicyBlob, &[0; 17]));
        assert_eq!(acks, [AckStatus::TooLarge, AckStatus::NoSession]);
    }

    #[test]
    fn data_past_the_announced_length_is_refused() {
        let mut rx = Reassembler::<64>::new(ME, KINDS);
        let start = TransferControl::Start {
            dest: Destination::All,
            session: 4,
            kind: TransferKind::PolicyBlob,
            len: 3,
        };
        assert_eq!(rx.on_control(&start).unwrap().status, AckStatus::Ready);
        let data = TransferData::new(Destination::All, 0, &[1, 2, 3, 4]).unwrap();
        assert_eq!(rx.on_data(&data).unwrap().status, AckStatus::LengthMismatch);
    }

    #[test]
    fn param_set_round_trips_through_postcard() {
        let mut set = ParamSet::default();
        set.entries.push(ParamEntry::new(Axis::Pitch, ParamId(3), 12.5)).unwrap();
        set.entries.push(ParamEntry::new(Axis::Yaw, ParamId(200), -0.25)).unwrap();
        let mut buf = [0u8; 128];
        let bytes = encode_payload(&set, &mut buf).unwrap().to_vec();
        assert_eq!(decode_payload::<ParamSet>(&bytes).unwrap(), set);
        let mut long = bytes.clone();
        long.push(0);
        assert!(decode_payload::<ParamSet>(&long).is_err());
        assert!(decode_payload::<ParamSet>(&bytes[..bytes.len() - 1]).is_err());
    }
}
