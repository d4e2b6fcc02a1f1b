//! The node's side of a configuration session (`snake_protocol::auth`, docs/security.md): it
//! issues challenges, checks the brain's answer, and says whether a configuration change is
//! authorised now.

use snake_protocol::ModuleId;
use snake_protocol::auth::{AuthOp, AuthStatus, MAX_SESSION_S, ModuleSecret, NONCE_BYTES, tags_match};

/// Ticks a challenge stays answerable: an answer that comes later finds none (the brain answers
/// within a period or two).
const CHALLENGE_TICKS: u32 = 1000;

/// A module's session state, sans-IO: time is the node's tick count, which wraps (49 days at
/// 1 kHz); deadlines are compared by wrapped difference, and none is more than 30 s away.
#[derive(Clone, Debug)]
pub struct Session {
    module: ModuleId,
    secret: ModuleSecret,
    salt: u64,
    issued: u32,
    /// The outstanding challenge and the tick it expires at.
    challenge: Option<([u8; NONCE_BYTES], u32)>,
    /// The tick the open session ends at.
    open_until: Option<u32>,
    refused: u16,
}

impl Session {
    /// The session of `module` with its provisioned `secret`; `salt` must differ on every boot
    /// (the nonces are unique per salt and request).
    pub fn new(module: ModuleId, secret: ModuleSecret, salt: u64) -> Self {
        Self { module, secret, salt, issued: 0, challenge: None, open_until: None, refused: 0 }
    }

    /// Whether a configuration change is authorised at tick `now`.
    pub fn authorised(&self, now: u32) -> bool {
        self.open_until.is_some_and(|until| before(now, until))
    }

    /// Handshakes refused: bad tags, answers with no challenge, sessions asked of another length
    /// than the node grants.
    pub fn refused(&self) -> u16 {
        self.refused
    }

    /// Handles a handshake step from the brain at tick `now` (`dt` s per tick); returns the answer
    /// to send, if any.
    pub fn on_auth(&mut self, op: AuthOp, now: u32, dt: f32) -> Option<AuthOp> {
        match op {
            AuthOp::Request => {
                let nonce = self.secret.nonce(self.salt, self.issued);
                self.issued = self.issued.wrapping_add(1);
                self.challenge = Some((nonce, now.wrapping_add(CHALLENGE_TICKS)));
                Some(AuthOp::Challenge { nonce })
            }
            AuthOp::Open { seconds, tag } => {
                // One answer per challenge, right or wrong: a guess costs the guesser a round trip.
                let status = match self.challenge.take() {
                    Some((nonce, expires)) if before(now, expires) => {
                        let right = tags_match(&tag, &self.secret.tag(self.module, &nonce, seconds));
                        if right && (1..=MAX_SESSION_S).contains(&seconds) {
                            let ticks = (f32::from(seconds) / dt + 0.5) as u32;
                            self.open_until = Some(now.wrapping_add(ticks));
                            return Some(AuthOp::Status { status: AuthStatus::Opened, seconds });
                        }
                        AuthStatus::BadTag
                    }
                    _ => AuthStatus::NoChallenge,
                };
                self.refused = self.refused.saturating_add(1);
                Some(AuthOp::Status { status, seconds: 0 })
            }
            AuthOp::Close => {
                self.open_until = None;
                Some(AuthOp::Status { status: AuthStatus::Closed, seconds: 0 })
            }
            // The module's own messages, from elsewhere: not for it to answer.
            AuthOp::Challenge { .. } | AuthOp::Status { .. } => None,
        }
    }
}

/// Whether tick `now` comes before `deadline`, less than half the counter's range ahead.
fn before(now: u32, deadline: u32) -> bool {
    (deadline.wrapping_sub(now) as i32) > 0
}

#[cfg(test)]
mod tests {
    use snake_protocol::auth::RobotSecret;

    use super::*;

    const DT: f32 = 0.001;

    fn module() -> ModuleId {
        ModuleId::new(3).unwrap()
    }

    fn session(salt: u64) -> Session {
        Session::new(module(), RobotSecret::DEVELOPMENT.module(module()), salt)
    }

    /// The brain's answer to `challenge`, for `seconds`, with `robot`'s secret.
    fn answer(robot: &RobotSecret, challenge: Option<AuthOp>, seconds: u8) -> AuthOp {
        let Some(AuthOp::Challenge { nonce }) = challenge else { panic!("no challenge: {challenge:?}") };
        AuthOp::Open { seconds, tag: robot.module(module()).tag(module(), &nonce, seconds) }
    }

    #[test]
    fn the_right_answer_opens_a_session_for_its_seconds() {
        let mut s = session(1);
        assert!(!s.authorised(0));
        let challenge = s.on_auth(AuthOp::Request, 0, DT);
        let opened = s.on_auth(answer(&RobotSecret::DEVELOPMENT, challenge, 2), 10, DT);
        assert_eq!(opened, Some(AuthOp::Status { status: AuthStatus::Opened, seconds: 2 }));
        assert!(s.authorised(10) && s.authorised(2009) && !s.authorised(2010), "2 s from the answer");
        assert_eq!(
            s.on_auth(AuthOp::Close, 20, DT),
            Some(AuthOp::Status { status: AuthStatus::Closed, seconds: 0 })
        );
        assert!(!s.authorised(21));
    }

    #[test]
    fn a_replayed_answer_opens_nothing_in_this_boot_or_the_next() {
        let mut s = session(1);
        let challenge = s.on_auth(AuthOp::Request, 0, DT);
        let recorded = answer(&RobotSecret::DEVELOPMENT, challenge, 5);
        assert!(matches!(
            s.on_auth(recorded, 1, DT),
            Some(AuthOp::Status { status: AuthStatus::Opened, .. })
        ));
        let _ = s.on_auth(AuthOp::Close, 2, DT);
        // The same bytes again: the challenge they answer was used up.
        assert_eq!(
            s.on_auth(recorded, 3, DT),
            Some(AuthOp::Status { status: AuthStatus::NoChallenge, seconds: 0 })
        );
        // After a fresh request, the old answer does not answer the new nonce.
        let _ = s.on_auth(AuthOp::Request, 4, DT);
        assert_eq!(
            s.on_auth(recorded, 5, DT),
            Some(AuthOp::Status { status: AuthStatus::BadTag, seconds: 0 })
        );
        // A reboot (another salt) issues other nonces, so the log is no better there.
        let mut rebooted = session(2);
        let _ = rebooted.on_auth(AuthOp::Request, 0, DT);
        assert_eq!(
            rebooted.on_auth(recorded, 1, DT),
            Some(AuthOp::Status { status: AuthStatus::BadTag, seconds: 0 })
        );
        assert!(!s.authorised(6) && !rebooted.authorised(2));
        assert_eq!((s.refused(), rebooted.refused()), (2, 1));
    }

    #[test]
    fn a_wrong_secret_a_late_answer_or_a_bad_length_is_refused() {
        let mut s = session(1);
        let other = RobotSecret([9; 32]);
        let c = s.on_auth(AuthOp::Request, 0, DT);
        assert_eq!(
            s.on_auth(answer(&other, c, 5), 1, DT),
            Some(AuthOp::Status { status: AuthStatus::BadTag, seconds: 0 })
        );
        let c = s.on_auth(AuthOp::Request, 0, DT);
        let late = CHALLENGE_TICKS;
        let status = s.on_auth(answer(&RobotSecret::DEVELOPMENT, c, 5), late, DT);
        assert_eq!(status, Some(AuthOp::Status { status: AuthStatus::NoChallenge, seconds: 0 }));
        for seconds in [0, MAX_SESSION_S + 1] {
            let c = s.on_auth(AuthOp::Request, 0, DT);
            let status = s.on_auth(answer(&RobotSecret::DEVELOPMENT, c, seconds), 1, DT);
            assert_eq!(
                status,
                Some(AuthOp::Status { status: AuthStatus::BadTag, seconds: 0 }),
                "{seconds} s"
            );
        }
        assert!(!s.authorised(2));
    }

    #[test]
    fn a_session_ends_on_time_across_the_tick_counters_wrap() {
        let mut s = session(1);
        let start = u32::MAX - 500;
        let c = s.on_auth(AuthOp::Request, start, DT);
        let _ = s.on_auth(answer(&RobotSecret::DEVELOPMENT, c, 1), start, DT);
        assert!(s.authorised(start) && s.authorised(start.wrapping_add(999)));
        assert!(!s.authorised(start.wrapping_add(1000)) && !s.authorised(start.wrapping_add(2_000_000)));
    }
}
