//! A blob sent over the robot bus with the protocol's segmented transfer loads on the other side.

use snake_protocol::transfer::{AckStatus, Reassembler, TransferKind, segments};
use snake_protocol::{Destination, Message, Source};

use super::golden::N5;
use crate::{MAX_WEIGHTS, Policy};

#[test]
fn a_blob_crosses_the_bus_and_loads() {
    let mut brain = Reassembler::<4096>::new(Source::Brain, &[TransferKind::PolicyBlob]);
    let mut acks = Vec::new();
    for message in segments(Destination::All, 3, TransferKind::PolicyBlob, N5) {
        // Through the wire codec, as a node would see the frames.
        let frame = message.encode();
        match Message::decode(frame.id().raw(), frame.data()).unwrap() {
            Message::TransferControl(c) => acks.extend(brain.on_control(&c).map(|a| a.status)),
            Message::TransferData(d) => acks.extend(brain.on_data(&d).map(|a| a.status)),
            other => panic!("not a transfer frame: {other:?}"),
        }
    }
    assert_eq!(acks, [AckStatus::Ready, AckStatus::Complete]);
    let (kind, blob) = brain.completed().unwrap();
    assert_eq!(kind, TransferKind::PolicyBlob);
    let mut store = vec![0; MAX_WEIGHTS];
    assert!(Policy::load(blob, 5, &mut store).is_ok());
}
