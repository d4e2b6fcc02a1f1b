//! Signed policies through the firmware (docs/security.md): the brain runs a blob from flash only if
//! the key it trusts signed it, and a blob that arrives over the robot bus mid-crawl replaces the
//! running policy only then; a refused one leaves the robot crawling on what it had.

use snake_policy::signed::{SigningKey, trailer};
use snake_policy::{BlobError, PolicyKey};
use snake_protocol::transfer::{TransferKind, segments};
use snake_protocol::{Axis, Destination, Mode};
use snake_sil::{Sil, SilConfig, SilError};

const SHIPPED: &[u8] = include_bytes!("../experiments/fast-n9-s1/policy.blob");
const GOLDEN: &[u8] = include_bytes!("../firmware/policy/golden/n9_h32.blob");

fn signed(blob: &[u8], signer: &SigningKey) -> Vec<u8> {
    [blob, &trailer(blob, signer)[..]].concat()
}

fn refusal(cfg: SilConfig) -> Option<BlobError> {
    match Sil::new(cfg) {
        Err(SilError::Policy(e)) => Some(e),
        _ => None,
    }
}

#[test]
fn the_brain_boots_only_a_policy_its_key_signed() {
    let other = SigningKey::from_bytes(&[3; 32]);
    assert_eq!(refusal(SilConfig::with_policy(9, GOLDEN.to_vec())), Some(BlobError::Unsigned));
    assert_eq!(refusal(SilConfig::with_policy(9, signed(GOLDEN, &other))), Some(BlobError::WrongKey));
    let mut forged = signed(GOLDEN, &PolicyKey::development_signer());
    forged[GOLDEN.len() / 3] ^= 0x10;
    assert_eq!(refusal(SilConfig::with_policy(9, forged)), Some(BlobError::BadSignature));
    let message = SilError::Policy(BlobError::Unsigned).to_string();
    assert!(message.contains("snake sign"), "the error says what to do: {message}");

    assert!(Sil::new(SilConfig::with_policy(9, signed(GOLDEN, &PolicyKey::development_signer()))).is_ok());
    let own_key =
        SilConfig { policy_key: PolicyKey::of(&other), ..SilConfig::with_policy(9, signed(GOLDEN, &other)) };
    assert!(Sil::new(own_key).is_ok(), "a brain built with another key runs what that key signed");
}

/// Sends `blob` to the brain as a tool on the bus would: a segmented transfer.
fn upload(sil: &mut Sil, session: u8, blob: &[u8]) {
    for m in segments(Destination::All, session, TransferKind::PolicyBlob, blob) {
        sil.brain_mut().on_frame(&m.encode());
    }
}

fn crawling_on_a_policy(sil: &Sil) -> bool {
    sil.has_policy() && sil.nodes().all(|n| n.joint(Axis::Yaw).mode() == Mode::Torque)
}

#[test]
fn a_forged_upload_mid_crawl_is_refused_and_the_robot_keeps_its_policy() {
    let mut sil = Sil::new(SilConfig::with_policy(9, SHIPPED.to_vec())).unwrap();
    sil.run(1.0, |_| {}).unwrap();
    let before = sil.sim().centre_of_mass();

    let mut forged = SHIPPED.to_vec();
    forged[100] ^= 0x01;
    upload(&mut sil, 1, &forged);
    sil.run(1.0, |_| {}).unwrap();
    let observed = sil.brain().observed();
    assert_eq!((observed.policy_refused, observed.last_refusal), (1, Some(BlobError::BadSignature)));
    assert!(crawling_on_a_policy(&sil), "the refused blob left the running policy");
    let moved = (sil.sim().centre_of_mass() - before).length();
    assert!(moved > 0.5, "still crawling: {moved:.3} m in 1 s");

    upload(&mut sil, 2, &signed(GOLDEN, &PolicyKey::development_signer()));
    sil.run(0.5, |_| {}).unwrap();
    assert_eq!(sil.brain().observed().policy_refused, 1, "the signed upload was accepted");
    assert!(!sil.brain().policy_received(), "and loaded");
    assert!(crawling_on_a_policy(&sil));
}
