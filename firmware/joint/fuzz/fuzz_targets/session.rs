//! A joint node's configuration session (`snake_joint::Session`) under any sequence of handshake
//! frames and time: it is open only after it said so to a correct answer, never longer than the
//! seconds it granted, and an answer the fuzzer makes up (not computed from the secret) never
//! opens it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use snake_joint::Session;
use snake_protocol::ModuleId;
use snake_protocol::auth::{AuthOp, AuthStatus, RobotSecret};

const DT: f32 = 0.001;

fuzz_target!(|data: &[u8]| {
    let Some(module) = ModuleId::new(5) else { return };
    let secret = RobotSecret::DEVELOPMENT.module(module);
    let mut session = Session::new(module, secret, 42);
    let (mut now, mut nonce, mut open_until) = (0u32, None, None::<u32>);
    for step in data.chunks(8) {
        let Some((&kind, rest)) = step.split_first() else { continue };
        let op = match kind % 6 {
            0 => AuthOp::Request,
            1 => {
                // An honest brain's answer to the last challenge, for the seconds the input says.
                let seconds = rest.first().copied().unwrap_or(1);
                let Some(n) = nonce else { continue };
                AuthOp::Open { seconds, tag: secret.tag(module, &n, seconds) }
            }
            2 => {
                let mut tag = [0u8; 6];
                tag.iter_mut().zip(rest.iter().skip(1)).for_each(|(t, r)| *t = *r);
                AuthOp::Open { seconds: rest.first().copied().unwrap_or(1), tag }
            }
            3 => AuthOp::Close,
            4 => {
                now = now.wrapping_add(u32::from(rest.first().copied().unwrap_or(0)) * 100);
                continue;
            }
            _ => AuthOp::Status { status: AuthStatus::Opened, seconds: 30 },
        };
        let made_up = kind % 6 == 2;
        match session.on_auth(op, now, DT) {
            Some(AuthOp::Challenge { nonce: n }) => nonce = Some(n),
            Some(AuthOp::Status { status: AuthStatus::Opened, seconds }) => {
                assert!(!made_up, "a made-up answer opened the session");
                assert!((1..=30).contains(&seconds));
                open_until = Some(now.wrapping_add((f32::from(seconds) / DT + 0.5) as u32));
                nonce = None;
            }
            Some(AuthOp::Status { status: AuthStatus::Closed, .. }) => open_until = None,
            Some(AuthOp::Status { .. }) => nonce = None,
            _ => {}
        }
        let expected = open_until.is_some_and(|u| (u.wrapping_sub(now) as i32) > 0);
        assert_eq!(session.authorised(now), expected);
    }
});
