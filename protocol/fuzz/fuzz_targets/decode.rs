//! Any identifier and bytes decode to a message or an error, and accepted frames re-encode exactly.
#![no_main]

use libfuzzer_sys::fuzz_target;
use snake_protocol::Message;
use snake_protocol::plant::PlantMessage;

fuzz_target!(|input: &[u8]| {
    let Some((id, data)) = input.split_first_chunk::<2>() else { return };
    let id = u16::from_le_bytes(*id) & 0xFFF;
    if data.len() <= 8 {
        if let Ok(msg) = Message::decode(id, data) {
            let frame = msg.encode();
            assert_eq!((frame.id().raw(), frame.data()), (id, data));
        }
    }
    if let Ok(msg) = PlantMessage::decode(id, data) {
        let frame = msg.encode();
        assert_eq!((frame.id().raw(), frame.data()), (id, data));
    }
});
