//! Postures on the pitch axis, run by the brain's planner over the in-process robot bus against
//! the simulated robot (`docs/planner.md`).

use snake_brain::{Abort, Move, Posture, PostureError, Status};
use snake_protocol::{Axis, Fault, ModuleId};
use snake_sil::lockstep::body_geometry;
use snake_sil::posture::{
    MoveSpec, PostureFigures, PostureFile, PostureSample, postures_dir, report, run_posture,
};
use snake_sil::{Sil, SilConfig};
use snake_sim::FaultSpec;

fn run(file: &PostureFile, sil: &mut Sil, seconds: f64) -> Vec<PostureSample> {
    file.after_start(&run_posture(sil, file, seconds, 1).unwrap())
}

/// Runs the posture `name` for `seconds` and checks every figure the issue asks for.
fn reaches(name: &str, seconds: f64) {
    let file = PostureFile::find(name).unwrap();
    let mut sil = Sil::new(file.sil_config()).unwrap();
    let samples = run(&file, &mut sil, seconds);
    let f = PostureFigures::measure(&file, &samples);
    let planner = sil.brain().planner();
    println!("{name}: {:?}", planner.status());
    println!("{}", report(planner, &f));
    assert_eq!(planner.status(), Status::Done, "{name}");
    assert_eq!(f.violations(&file, sil.sim().spec()), Vec::<String>::new(), "{name}");
    assert_rests_as_predicted(&file, samples.last().unwrap());
    assert_eq!(sil.sim().clamped(), 0, "{name}: no torque command beyond the limit");
    snake_tests::assert_no_faults(&sil);
    for n in sil.nodes() {
        assert_eq!(n.counters().rejected, 0, "{name}: every parameter and setpoint accepted");
    }
}

/// The brain's forward kinematics and quasi-static rest (`snake_brain::BodyGeometry`) put every
/// module where the simulator has it at the end of the posture: height within 1 cm, place along
/// the body (from the last module, which never lifts) within 1.5 cm.
fn assert_rests_as_predicted(file: &PostureFile, last: &PostureSample) {
    let spec = file.sil_config().spec;
    let posture = file.posture().unwrap();
    let predicted = body_geometry(&spec).rest_poses(file.modules as u8, posture.moves());
    let tail = |x: &[f32]| x.last().copied().unwrap();
    let (px, sx): (Vec<f32>, Vec<f32>) =
        predicted.iter().zip(&last.modules).map(|(p, s)| (p.translation.x, s.position.x)).unzip();
    for (m, (p, s)) in predicted.iter().zip(&last.modules).enumerate() {
        let (dz, dx) = (p.translation.z - s.position.z, (px[m] - tail(&px)) - (sx[m] - tail(&sx)));
        println!(
            "{} module {}: height {:.3} m predicted, {:.3} m simulated",
            file.name,
            m + 1,
            p.translation.z,
            s.position.z
        );
        assert!(dz.abs() < 0.01, "{} module {}: height {dz:+.3} m off", file.name, m + 1);
        assert!(dx.abs() < 0.015, "{} module {}: {dx:+.3} m off along the body", file.name, m + 1);
    }
}

/// Every shipped posture stands at every step of its sequence with the centre of mass at least the
/// margin inside the wheels on the ground; one built to tip is refused before anything moves.
#[test]
fn the_stability_check_accepts_every_shipped_posture_and_refuses_one_built_to_tip() {
    let mut names: Vec<_> = std::fs::read_dir(postures_dir()).unwrap().map(|e| e.unwrap().path()).collect();
    names.sort();
    assert!(names.len() >= 5);
    for path in names {
        let file = PostureFile::load(&path).unwrap();
        let body = body_geometry(&file.sil_config().spec);
        let s = body.stability(file.modules as u8, file.posture().unwrap().moves());
        println!(
            "{}: least margin {:.3} m at step {}, fall {:.1} deg",
            file.name,
            s.margin,
            s.step,
            s.fall.to_degrees()
        );
        assert!(s.holds(&body), "{}: {s:?}", file.name);
    }
    // Six modules: the front two lifted, then joint 3 lifts the rear three, leaving the body on
    // module 3's wheels with its centre of mass behind them.
    let mut tips = Posture::new();
    for (module, deg) in [(2, 40.0f32), (3, 40.0)] {
        let target = deg.to_radians();
        tips.push(Move { module: ModuleId::new(module).unwrap(), target, speed: 0.2, accel: 0.5 }).unwrap();
    }
    let mut sil = Sil::new(SilConfig::new(6)).unwrap();
    assert_eq!(sil.brain_mut().start_posture(tips), Err(PostureError::Unstable));
    sil.run(1.0, |_| {}).unwrap();
    assert_eq!(sil.brain().planner().status(), Status::Idle, "nothing ran");
}

#[test]
fn l_shape_7_reaches_every_angle_within_the_limits() {
    reaches("l-shape-7", 7.0);
}

#[test]
fn l_shape_11_reaches_every_angle_within_the_limits() {
    reaches("l-shape-11", 7.0);
}

#[test]
fn arch_7_reaches_every_angle_within_the_limits() {
    reaches("arch-7", 11.0);
}

#[test]
fn arch_11_reaches_every_angle_within_the_limits() {
    reaches("arch-11", 11.0);
}

#[test]
fn a_pitch_joint_stuck_mid_sequence_stops_the_planner_and_nothing_else_moves() {
    let mut file = PostureFile::find("l-shape-7").unwrap();
    // A third move, which must never go out.
    file.moves.push(MoveSpec { module: 3, angle_deg: 10.0 });
    let mut cfg = file.sil_config();
    // The second move's joint, locked where it starts.
    cfg.spec.faults =
        vec![FaultSpec::Stuck { module: 2, axis: Axis::Pitch, angle_deg: 0.0, tolerance_deg: 0.05 }];
    let mut sil = Sil::new(cfg).unwrap();
    let samples = run(&file, &mut sil, 7.0);
    let planner = sil.brain().planner();
    let Status::Aborted(Abort::Fault { module, faults }) = planner.status() else {
        panic!("{:?}", planner.status())
    };
    assert_eq!(module.get(), 2);
    assert!(faults.contains(Fault::Stuck), "{faults:?}");
    let sent = planner.log()[1].sent_at.unwrap();
    assert_eq!(planner.log()[2].sent_at, None, "the sequence stopped");
    let stuck = sil.nodes().nth(1).unwrap().joint(Axis::Pitch);
    assert!(stuck.faults().contains(Fault::Stuck));
    println!("stuck joint 2: move sent at {sent:.2} s, planner {:?}", planner.status());
    // Joint 1 holds its target, every other joint, pitch and yaw, stays straight.
    let one_deg = 1f32.to_radians();
    let last = samples.last().unwrap();
    assert!(
        (last.angle[0] - 40f32.to_radians()).abs() <= one_deg,
        "joint 1 at {}",
        last.angle[0].to_degrees()
    );
    let worst = samples.iter().flat_map(|s| s.angle.iter().skip(1).map(|a| a.abs())).fold(0.0f32, f32::max);
    println!("largest pitch excursion of joints 2-6 after the start: {:.2} deg", worst.to_degrees());
    assert!(worst <= one_deg);
    let yaw = samples.iter().flat_map(|s| s.yaw.iter().map(|a| a.abs())).fold(0.0f32, f32::max);
    println!("largest yaw excursion: {:.2} deg", yaw.to_degrees());
    assert!(yaw <= one_deg);
}

#[test]
fn a_released_posture_comes_back_straight_on_the_boot_parameters() {
    let mut file = PostureFile::find("l-shape-7").unwrap();
    file.release_s = Some(6.0);
    let mut sil = Sil::new(file.sil_config()).unwrap();
    let samples = run(&file, &mut sil, 12.0);
    let planner = sil.brain().planner();
    println!("{}", report(planner, &PostureFigures::measure(&file, &samples)));
    assert_eq!(planner.status(), Status::Released);
    let last = samples.last().unwrap();
    let deg = |v: &[f32]| v.iter().map(|a| format!("{:.2}", a.to_degrees())).collect::<Vec<_>>().join(" ");
    println!("at 12 s: pitch {} deg, yaw {} deg", deg(&last.angle), deg(&last.yaw));
    let one_deg = 1f32.to_radians();
    assert!(last.angle.iter().chain(&last.yaw).all(|a| a.abs() <= one_deg), "straight again");
    assert!(last.modules.iter().all(|m| m.contact), "every module back on its wheels");
    let peak = samples.iter().flat_map(|s| s.torque.iter().map(|t| t.abs())).fold(0.0f32, f32::max);
    assert!(peak <= sil.sim().spec().torque_limit);
    assert_eq!(sil.sim().clamped(), 0);
    // The posture's tuning (pitch and yaw governor and speed P, the moves' accelerations) is gone.
    let boot = sil.config().joint;
    for n in sil.nodes() {
        for axis in Axis::ALL {
            assert_eq!(*n.joint(*axis).config(), boot, "module {} {axis:?}", n.id().get());
            assert!(n.joint(*axis).faults().is_empty());
        }
        assert_eq!(n.counters().rejected, 0);
    }
}

/// Centre-of-mass x (the modules weigh the same) of a sample, m.
fn com_x(s: &PostureSample) -> f32 {
    s.modules.iter().map(|m| m.position.x).sum::<f32>() / s.modules.len() as f32
}

/// Crawls with `cfg`'s gait source while the brain runs `posture`; returns the forward speed over
/// 5-20 s (the head is up and the body moving by then), the run and its samples.
fn crawl(posture: &PostureFile, mut cfg: SilConfig) -> (f32, Sil, Vec<PostureSample>) {
    cfg.spec.ground = posture.sil_config().spec.ground;
    let mut sil = Sil::new(cfg).unwrap();
    let samples = run_posture(&mut sil, posture, 20.0, 20).unwrap();
    let from = samples.iter().find(|s| s.time >= 5.0).unwrap();
    let to = samples.last().unwrap();
    let speed = (com_x(to) - com_x(from)) / (to.time - from.time) as f32;
    (speed, sil, samples)
}

#[test]
fn crawling_with_the_head_raised_keeps_most_of_the_flat_speed() {
    let file = PostureFile::find("head-up-9").unwrap();
    let flat =
        PostureFile { moves: Vec::new(), lifted: Vec::new(), params: Default::default(), ..file.clone() };
    let blob = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../experiments/td3-n9-zero/policy.blob"))
        .unwrap();
    let sources = [("serpenoid", SilConfig::new(9)), ("policy", SilConfig::with_policy(9, blob))];
    for (source, cfg) in sources {
        let (flat_speed, _, _) = crawl(&flat, cfg.clone());
        let (raised_speed, sil, samples) = crawl(&file, cfg);
        let planner = sil.brain().planner();
        let head = samples.iter().filter(|s| s.time >= 5.0).map(|s| s.angle[0].to_degrees());
        let (lo, hi) = head.fold((f32::MAX, f32::MIN), |(lo, hi), a| (lo.min(a), hi.max(a)));
        println!(
            "9 modules, {source}, 5-20 s: flat {flat_speed:.3} m/s, head raised {raised_speed:.3} m/s ({:.0} %); \
             head pitch {lo:.1}..{hi:.1} deg; planner {:?}",
            100.0 * raised_speed / flat_speed,
            planner.status()
        );
        assert_eq!(planner.status(), Status::Done);
        assert!(!samples.last().unwrap().modules[0].contact, "the head is up");
        assert!(flat_speed > 0.1, "the flat robot crawls");
        assert!(raised_speed >= 0.8 * flat_speed, "{source}");
    }
}
