//! Authorised configuration through the firmware (docs/security.md): the brain opens the joint
//! nodes' configuration sessions by challenge-response when a posture needs them, and what a
//! candump of that run holds opens nothing when it is played back onto the bus later.

use snake_brain::Status;
use snake_protocol::auth::{Auth, AuthOp, AuthStatus};
use snake_protocol::{Axis, ClassicFrame, Message, ModuleId, ParamOp, ParamRequest, ParamStatus};
use snake_sil::BusFrame;
use snake_sil::Sil;
use snake_sil::posture::{PostureFile, run_posture};

fn decode(f: &ClassicFrame) -> Option<Message> {
    Message::decode(f.id().raw(), f.data()).ok()
}

fn classic(sil: &Sil) -> Vec<ClassicFrame> {
    sil.robot_bus()
        .recording()
        .iter()
        .filter_map(|d| match d.frame {
            BusFrame::Classic(f) => Some(f),
            BusFrame::Fd(_) => None,
        })
        .collect()
}

#[test]
fn a_posture_opens_its_sessions_and_its_replayed_log_opens_none() {
    let file = PostureFile::find("l-shape-7").unwrap();
    let mut cfg = file.sil_config();
    cfg.record = true;
    let mut sil = Sil::new(cfg).unwrap();
    run_posture(&mut sil, &file, 7.0, 1).unwrap();
    assert_eq!(sil.brain().planner().status(), Status::Done);
    let counts = sil.brain().observed().sessions;
    assert!(counts.opened >= 1 && counts.refused == 0 && counts.dropped == 0, "{counts:?}");
    assert!(sil.nodes().all(|n| n.counters().rejected == 0), "every write of the posture was taken");

    // What a log of the run holds of its configuration: the brain's answers to the challenges,
    // and the writes.
    let recorded: Vec<ClassicFrame> = classic(&sil)
        .into_iter()
        .filter(|f| {
            matches!(
                decode(f),
                Some(Message::Auth(Auth { op: AuthOp::Open { .. }, .. }))
                    | Some(Message::ParamRequest(ParamRequest { op: ParamOp::Write(_), .. }))
            )
        })
        .collect();
    let writes = recorded.iter().filter(|f| matches!(decode(f), Some(Message::ParamRequest(_)))).count();
    assert!(writes > 0 && recorded.len() > writes, "{} frames, {writes} writes", recorded.len());

    // Later, once the sessions have ended: an attacker asks every module for a challenge (so that
    // one is outstanding), then plays the log back.
    sil.run(6.0, |_| {}).unwrap();
    let seen = classic(&sil).len();
    let before: Vec<_> =
        sil.nodes().map(|n| (*n.joint(Axis::Pitch).config(), *n.joint(Axis::Yaw).config())).collect();
    let modules: Vec<ModuleId> = sil.nodes().map(|n| n.id()).collect();
    for &module in &modules {
        sil.inject(&Message::Auth(Auth { module, op: AuthOp::Request }).encode()).unwrap();
    }
    sil.run(0.01, |_| {}).unwrap();
    for f in &recorded {
        sil.inject(f).unwrap();
    }
    sil.run(0.2, |_| {}).unwrap();

    let after: Vec<_> =
        sil.nodes().map(|n| (*n.joint(Axis::Pitch).config(), *n.joint(Axis::Yaw).config())).collect();
    assert_eq!(before, after, "no parameter changed");
    let answers: Vec<Message> = classic(&sil)[seen..].iter().filter_map(decode).collect();
    let opened = answers
        .iter()
        .filter(|m| {
            matches!(m, Message::Auth(Auth { op: AuthOp::Status { status: AuthStatus::Opened, .. }, .. }))
        })
        .count();
    let bad = answers
        .iter()
        .filter(|m| {
            matches!(
                m,
                Message::Auth(Auth {
                    op: AuthOp::Status { status: AuthStatus::BadTag | AuthStatus::NoChallenge, .. },
                    ..
                })
            )
        })
        .count();
    let refused_writes = answers
        .iter()
        .filter(|m| matches!(m, Message::ParamResponse(r) if r.status == ParamStatus::Unauthorized))
        .count();
    assert_eq!(opened, 0, "a replayed session opens nothing");
    assert_eq!(bad, recorded.len() - writes, "every replayed answer refused");
    assert_eq!(refused_writes, writes, "every replayed write refused as unauthorised");
    let rejected: u32 = sil.nodes().map(|n| u32::from(n.counters().rejected)).sum();
    assert_eq!(rejected as usize, writes, "and counted");
}
