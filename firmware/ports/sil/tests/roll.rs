//! The axes swapping roles at run time (thesis section 5.2): the robot crawls upright, is knocked
//! onto its side, and the brain, reading the roll in the estimator's body states, hands the gait
//! to the pitch joints (now in the ground plane) and straightens the yaw joints (now vertical).

use snake_brain::{Lie, Status};
use snake_protocol::Axis;
use snake_sil::posture::{PostureFile, run_posture};
use snake_sil::{KnockOver, Sil, SilConfig};
use snake_sim::GroundModel;

/// True angles of every joint of `axis`, rad.
fn angles(sil: &Sil, axis: Axis) -> Vec<f32> {
    let sim = sil.sim();
    (0..sim.spec().joints()).map(|j| sim.joint_state(j).0[axis.index()]).collect()
}

#[test]
fn knocked_onto_its_side_the_robot_undulates_on_its_pitch_joints() {
    let mut cfg = SilConfig::new(7);
    // Only the wheeled model has shells to lie on.
    cfg.spec.ground = GroundModel::Wheels;
    // On its side the shells drag in every direction: at the upright gait's 30 deg the middle
    // joints fall far behind (docs/planner.md); 15 deg they mostly follow.
    cfg.gait.amplitude_deg = 15.0;
    cfg.knock_over = Some(KnockOver { at_s: 10.0, roll_deg: 90.0 });
    let mut sil = Sil::new(cfg).unwrap();
    let dt = f64::from(sil.sim().dt());
    let steps = |s: f64| (s / dt).round() as usize;
    for _ in 0..steps(6.0) {
        sil.step().unwrap();
    }
    let com = |sil: &Sil| sil.sim().centre_of_mass().truncate();
    let upright_speed = {
        let start = com(&sil);
        for _ in 0..steps(4.0) {
            sil.step().unwrap();
        }
        (com(&sil) - start).length() / 4.0
    };
    assert_eq!(sil.brain().lie(), Lie::Upright);
    let rolled_at = sil.sim().time();

    let gait = snake_sil::lockstep::brain_gait(&sil.config().gait);
    let joints = sil.sim().spec().joints();
    // The fall itself (the first half second) is the push's doing; what the joints do after it
    // is the firmware's.
    let (mut peak_torque, mut peak_rate) = ([0.0f32; 2], [0.0f32; 2]);
    // The last 10 ms of angles: the rate is the change over them, as the posture figures take it.
    let window = steps(0.010);
    let mut history =
        std::collections::VecDeque::from([[angles(&sil, Axis::Yaw), angles(&sil, Axis::Pitch)]]);
    let (mut straight, mut on_side) = (0.0f32, None);
    let mut rolls = (f32::MAX, f32::MIN);
    // Per pitch joint: Σ angle·gait, Σ angle², Σ gait², range of the angle.
    let mut fit = vec![(0.0f32, 0.0f32, 0.0f32, f32::MAX, f32::MIN); joints];
    for _ in 0..steps(8.0) {
        sil.step().unwrap();
        let t = sil.sim().time();
        let settled = t > rolled_at + 0.5;
        history.push_back([angles(&sil, Axis::Yaw), angles(&sil, Axis::Pitch)]);
        let full = history.len() > window;
        if full {
            history.pop_front();
        }
        for a in 0..2 {
            if let (Some(old), Some(now), true) = (history.front(), history.back(), settled && full) {
                for (x, p) in now[a].iter().zip(&old[a]) {
                    peak_rate[a] = peak_rate[a].max((x - p).abs() / (window as f64 * dt) as f32);
                }
            }
            for torque in sil.sim().applied().iter().filter(|_| settled) {
                peak_torque[a] = peak_torque[a].max(torque[a].abs());
            }
        }
        if settled {
            for m in sil.sim().modules() {
                rolls = (rolls.0.min(m.roll.to_degrees()), rolls.1.max(m.roll.to_degrees()));
            }
        }
        // Two seconds after the fall: the ramp is over and the yaw joints have straightened.
        if t > rolled_at + 2.0 {
            on_side.get_or_insert_with(|| com(&sil));
            let pitch = angles(&sil, Axis::Pitch);
            for (j, (f, (p, y))) in fit.iter_mut().zip(pitch.iter().zip(angles(&sil, Axis::Yaw))).enumerate()
            {
                let g = gait.angle(j, t as f32);
                *f = (f.0 + p * g, f.1 + p * p, f.2 + g * g, f.3.min(*p), f.4.max(*p));
                straight = straight.max(y.abs());
            }
        }
    }
    let side_speed = on_side.map_or(f32::NAN, |start| (com(&sil) - start).length() / 6.0);
    // Correlation with the gait (1: in phase; the cosine of the lag for a sine), and the swing
    // against the gait's.
    let correlation: Vec<f32> = fit.iter().map(|f| f.0 / (f.1 * f.2).sqrt()).collect();
    let swing: Vec<f32> = fit.iter().map(|f| (f.4 - f.3) / (2.0 * gait.amplitude)).collect();
    let spec = sil.sim().spec();
    println!(
        "upright {upright_speed:.3} m/s, on its side {side_speed:.4} m/s; lie {:?}, swaps {}; rolls {:.1}..{:.1} deg",
        sil.brain().lie(),
        sil.brain().observed().swaps,
        rolls.0,
        rolls.1
    );
    println!(
        "pitch joints against the gait: correlation {correlation:.2?}, swing {swing:.2?}; yaw within {:.2} deg of straight",
        straight.to_degrees()
    );
    println!(
        "after the fall: peak torque yaw {:.2} pitch {:.2} N m, peak rate yaw {:.1} pitch {:.1} deg/s",
        peak_torque[0],
        peak_torque[1],
        peak_rate[0].to_degrees(),
        peak_rate[1].to_degrees()
    );
    assert_eq!(sil.brain().lie(), Lie::RightSide);
    assert_eq!(sil.brain().observed().swaps, 1, "one swap, no chatter");
    assert!(
        (rolls.0 - 90.0).abs() < 15.0 && (rolls.1 - 90.0).abs() < 15.0,
        "it stays on its side: {rolls:?}"
    );
    // Every pitch joint swings most of the gait's amplitude; the end joints, with the least body
    // to drag, follow it closely, the middle ones lag (correlation 1: in phase).
    for j in 0..joints {
        assert!(swing[j] > 0.6, "pitch joint {} swings: {swing:?}", j + 1);
    }
    assert!(correlation[0] > 0.9 && correlation[joints - 1] > 0.9, "{correlation:?}");
    let mean = correlation.iter().sum::<f32>() / joints as f32;
    assert!(mean > 0.4, "the pitch joints follow the gait: {correlation:?}");
    assert!(straight < 3f32.to_radians(), "the yaw joints hold straight: {} deg", straight.to_degrees());
    for a in 0..2 {
        assert!(peak_torque[a] <= spec.torque_limit + 1e-3);
        // The governor is a soft limit: the yaw joints straightening under the body's weight just
        // after the fall pass it for a few milliseconds (66.2 deg/s).
        assert!(peak_rate[a] <= 1.02 * spec.speed_limit(), "axis {a}: {} deg/s", peak_rate[a].to_degrees());
    }
    assert_eq!(sil.sim().clamped(), 0, "no torque command beyond the limit");
    assert!(upright_speed > 0.05, "it crawled upright: {upright_speed} m/s");
    // Chapter 2: the shells slide alike in every direction, so undulating on its side gets it nowhere.
    assert!(side_speed < 0.2 * upright_speed, "{side_speed} m/s on its side against {upright_speed} upright");
}

#[test]
fn on_its_side_the_yaw_joints_raise_the_head() {
    // head-up-9's posture on 7 modules: joint 1 to 30 deg, the lifting axis tuned. Lying on its
    // right side, the yaw joints stand in the vertical plane, their axes along -y: the brain sends
    // -30 deg to yaw joint 1, and the head must go up.
    let mut file = PostureFile::find("head-up-9").unwrap();
    file.modules = 7;
    let mut sil = Sil::new(file.sil_config()).unwrap();
    sil.sim_mut().roll_over(core::f32::consts::FRAC_PI_2).unwrap();
    let head_z = |sil: &Sil| sil.sim().modules()[0].position.z;
    // Let it settle on its shells first.
    for _ in 0..250 {
        sil.step().unwrap();
    }
    let before = head_z(&sil);
    file.start_s = 0.5;
    let samples = run_posture(&mut sil, &file, 5.5, 10).unwrap();
    let planner = sil.brain().planner();
    let yaw1 = sil.sim().joint_state(0).0[Axis::Yaw.index()];
    let rise = head_z(&sil) - before;
    let others_down = samples.last().unwrap().modules.iter().skip(1).all(|m| m.contact);
    let peak = samples.iter().flat_map(|s| s.torque.iter().map(|t| t.abs())).fold(0.0f32, f32::max);
    println!(
        "on its side: planner {:?} on {:?}, yaw joint 1 at {:.2} deg, head up {:.3} m, pitch torque peak {peak:.2} N m",
        planner.status(),
        planner.axis(),
        yaw1.to_degrees(),
        rise
    );
    assert_eq!(sil.brain().lie(), Lie::RightSide);
    // The brain's first period runs before the first body states: it swaps once, at its second.
    assert_eq!(sil.brain().observed().swaps, 1);
    assert_eq!((planner.status(), planner.axis()), (Status::Done, Axis::Yaw));
    assert!((yaw1 + 30f32.to_radians()).abs() <= 1f32.to_radians(), "{} deg", yaw1.to_degrees());
    // Module 1's centre sits half a link in front of the joint: sin 30 deg of that, about 47 mm.
    let expected = sil.sim().spec().link_length / 2.0 * 0.5;
    assert!((rise - expected).abs() < 0.4 * expected, "the head rose {rise} m, expected about {expected}");
    assert!(others_down, "the other modules stay on the ground");
    assert_eq!(sil.sim().clamped(), 0);
}
