//! The axes swapping roles at run time (thesis section 5.2): the robot crawls upright, is knocked
//! onto its side, and the brain, reading the roll in the estimator's body states, hands the gait
//! to the pitch joints (now in the ground plane) and straightens the yaw joints (now vertical).

use snake_brain::{Lie, Status};
use snake_protocol::{Axis, Fault, FaultSet};
use snake_sil::posture::{PostureFile, run_posture};
use snake_sil::{KnockOver, Sil, SilConfig};
use snake_sim::GroundModel;

/// True angles of every joint of `axis`, rad.
fn angles(sil: &Sil, axis: Axis) -> Vec<f32> {
    let sim = sil.sim();
    (0..sim.spec().joints()).map(|j| sim.joint_state(j).0[axis.index()]).collect()
}

/// What one knock-over run did, from 0.5 s after the fall (the push's doing before that).
struct Knocked {
    upright_speed: f32,
    side_speed: f32,
    /// Per pitch joint, over the 6 s from 2 s after the fall: the correlation with the gait (1: in
    /// phase; the cosine of the lag for a sine) and the swing against the gait's.
    correlation: Vec<f32>,
    swing: Vec<f32>,
    /// Farthest any yaw joint got from straight over those 6 s, rad.
    straight: f32,
    rolls: (f32, f32),
    peak_torque: [f32; 2],
    /// Peak rate over 10 ms per axis, of joints with no latched fault (a faulted joint is off).
    peak_rate: [f32; 2],
    /// Latched faults at the end, yaw and pitch, per joint.
    faults: Vec<[FaultSet; 2]>,
    sil: Sil,
}

/// A 7-module robot crawls upright on wheels and is knocked onto its right side at `at_s`.
fn knock_over(at_s: f64) -> Knocked {
    let mut cfg = SilConfig::new(7);
    // Only the wheeled model has shells to lie on.
    cfg.spec.ground = GroundModel::Wheels;
    // On its side the shells drag in every direction: at the upright gait's 30 deg the middle
    // joints fall far behind (docs/planner.md); 15 deg they mostly follow.
    cfg.gait.amplitude_deg = 15.0;
    cfg.knock_over = Some(KnockOver { at_s, roll_deg: 90.0 });
    let mut sil = Sil::new(cfg).unwrap();
    let dt = f64::from(sil.sim().dt());
    let steps = |s: f64| (s / dt).round() as usize;
    for _ in 0..steps(at_s - 4.0) {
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

    let gait = sil.config().gait;
    let joints = sil.sim().spec().joints();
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
        let healthy: Vec<[bool; 2]> =
            sil.nodes().map(|n| [Axis::Yaw, Axis::Pitch].map(|a| n.joint(a).faults().is_empty())).collect();
        for a in 0..2 {
            if let (Some(old), Some(now), true) = (history.front(), history.back(), settled && full) {
                let moved = now[a].iter().zip(&old[a]).zip(&healthy).filter(|(_, h)| h[a]);
                for ((x, p), _) in moved {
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
    Knocked {
        upright_speed,
        side_speed,
        correlation: fit.iter().map(|f| f.0 / (f.1 * f.2).sqrt()).collect(),
        swing: fit.iter().map(|f| (f.4 - f.3) / (2.0 * gait.amplitude_deg.to_radians())).collect(),
        straight,
        rolls,
        peak_torque,
        peak_rate,
        faults: sil.nodes().map(|n| [Axis::Yaw, Axis::Pitch].map(|a| n.joint(a).faults())).collect(),
        sil,
    }
}

#[test]
fn knocked_onto_its_side_the_robot_undulates_on_its_pitch_joints() {
    // Three falls: the trajectory after one is chaotic (20 ms earlier or later, other joints
    // stall), so what holds must hold for each.
    for at_s in [9.9, 10.0, 10.1] {
        let k = knock_over(at_s);
        let (sil, joints) = (&k.sil, k.swing.len());
        let stuck: Vec<bool> = k.faults.iter().map(|f| f[1].contains(Fault::Stuck)).collect();
        println!(
            "knocked at {at_s} s: upright {:.3} m/s, on its side {:.4} m/s; lie {:?}, swaps {}, fall clears {}; rolls {:.1}..{:.1} deg",
            k.upright_speed,
            k.side_speed,
            sil.brain().lie(),
            sil.brain().observed().swaps,
            sil.brain().observed().fall_clears,
            k.rolls.0,
            k.rolls.1
        );
        println!(
            "  pitch joints against the gait: correlation {:.2?}, swing {:.2?}, stalled {stuck:?}; yaw within {:.2} deg of straight",
            k.correlation,
            k.swing,
            k.straight.to_degrees()
        );
        println!(
            "  after the fall: peak torque yaw {:.2} pitch {:.2} N m, peak rate yaw {:.1} pitch {:.1} deg/s",
            k.peak_torque[0],
            k.peak_torque[1],
            k.peak_rate[0].to_degrees(),
            k.peak_rate[1].to_degrees()
        );
        assert_eq!(sil.brain().lie(), Lie::RightSide);
        assert_eq!(sil.brain().observed().swaps, 1, "one swap, no chatter");
        assert!(
            (k.rolls.0 - 90.0).abs() < 15.0 && (k.rolls.1 - 90.0).abs() < 15.0,
            "it stays on its side: {:?}",
            k.rolls
        );
        // The yaw joints hold straight: whatever over-speed the fall latched, the brain re-armed.
        assert!(
            k.straight < 3f32.to_radians(),
            "the yaw joints hold straight: {} deg",
            k.straight.to_degrees()
        );
        assert!(k.faults.iter().all(|f| f[0].is_empty()), "{:?}", k.faults);
        // The gait went to the pitch joints. Pushing the shells sideways against friction in every
        // direction, a joint with much body on both sides works at the torque limit, stalls, and its
        // firmware flags it stuck (docs/planner.md): every pitch joint swings most of the gait's
        // amplitude, or stalled, and is no longer commanded.
        for j in 0..joints {
            assert!(
                k.swing[j] > 0.5 || stuck[j],
                "pitch joint {} swings: {:?}, stalled {stuck:?}",
                j + 1,
                k.swing
            );
        }
        assert!(
            k.faults.iter().all(|f| f[1].iter().all(|f| f == Fault::Stuck)),
            "nothing but stalls on the pitch joints: {:?}",
            k.faults
        );
        // A joint that never stalled follows the gait, in phase or lagging less than a quarter
        // period, where it drags the least body: at either end.
        for j in [0, joints - 1].into_iter().filter(|j| !stuck[*j]) {
            assert!(k.correlation[j] > 0.5, "end pitch joint {} follows: {:?}", j + 1, k.correlation);
        }
        let spec = sil.sim().spec();
        for a in 0..2 {
            assert!(k.peak_torque[a] <= spec.torque_limit + 1e-3);
            // The governor is a soft limit, and stalled neighbours, off, swing with the body and drag
            // a joint along (up to 1.1 times the limit over 10 ms); a faulted joint is not counted.
            assert!(
                k.peak_rate[a] <= 1.25 * spec.speed_limit(),
                "axis {a}: {} deg/s",
                k.peak_rate[a].to_degrees()
            );
        }
        assert_eq!(sil.sim().clamped(), 0, "no torque command beyond the limit");
        assert!(k.upright_speed > 0.05, "it crawled upright: {} m/s", k.upright_speed);
        // Chapter 2: the shells slide alike in every direction, so undulating on its side gets it nowhere.
        assert!(
            k.side_speed < 0.2 * k.upright_speed,
            "{} m/s on its side against {} upright",
            k.side_speed,
            k.upright_speed
        );
    }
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
