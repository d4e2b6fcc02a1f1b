//! The firmware in the loop on real SocketCAN interfaces, every node a separate process. Needs
//! `vcan0` and `vcan1` (`mtu 72`): run inside the VM, `bash .ci/vm-test.sh -- <this test binary>
//! --ignored`.
#![cfg(target_os = "linux")]

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use snake_protocol::{Message, Mode, Source};
use snake_sil::faulty::FaultArgs;
use snake_sil::lockstep::Crash;
use snake_sil::posture::{
    PostureFigures, PostureFile, PostureSample, report, report_figures, run_posture, sim_sample,
};
use snake_sil::processes::{CrashSchedule, NodeArgs, NodeProcesses};
use snake_sil::socketcan_bus::SocketCanBus;
use snake_sil::sockets::SocketSil;
use snake_sil::{CanBus, Sil, SilConfig};

/// The node processes of `cfg`'s robot, at its physics step and control rate.
fn start_nodes_for(cfg: &SilConfig, args: &NodeArgs) -> NodeProcesses {
    let bins = (Path::new(env!("CARGO_BIN_EXE_joint-node")), Path::new(env!("CARGO_BIN_EXE_brain-node")));
    let (modules, dt, hz) = (cfg.spec.modules, cfg.spec.dt, cfg.control_hz);
    NodeProcesses::start(bins.0, bins.1, modules, ("vcan0", "vcan1"), dt, hz, args).unwrap()
}

fn start_nodes_with(modules: usize, args: &NodeArgs) -> NodeProcesses {
    start_nodes_for(&SilConfig::new(modules), args)
}

fn start_nodes(modules: usize) -> NodeProcesses {
    start_nodes_with(modules, &NodeArgs::default())
}

// Named to run first: it is the longest.
#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn a_nine_process_crawl_on_vcan_goes_as_far_as_the_in_process_run() {
    let cfg = SilConfig::new(9);
    let mut inproc = Sil::new(cfg.clone()).unwrap();
    let reference = inproc.run(20.0, |_| {}).unwrap().summary.distance;
    let _nodes = start_nodes(9);
    // Generous: the VM runs ten processes on one emulated core, and a late answer costs a step.
    let mut sil = SocketSil::new(cfg, "vcan0", "vcan1", Duration::from_secs(2)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    let report = sil.run(20.0, |_| {}).unwrap();
    let (distance, stats) = (report.summary.distance, report.stats);
    let ratio = distance / reference;
    println!(
        "vcan {distance:.3} m, in-process {reference:.3} m ({:.1} %), {} late answers, {} late brain periods",
        ratio * 100.0,
        stats.late,
        stats.brain_late
    );
    assert!((ratio - 1.0).abs() < 0.05, "vcan {distance} m against {reference} m in process");
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn a_brain_that_finds_its_chain_on_vcan_crawls_as_the_in_process_one() {
    // The brain process forms its chain from the joint-node processes' heartbeats on vcan0, as the
    // in-process brain does from the hub's (docs/reconfiguration.md).
    let cfg = SilConfig { discover: true, ..SilConfig::new(5) };
    let mut inproc = Sil::new(cfg.clone()).unwrap();
    let reference = inproc.run(6.0, |_| {}).unwrap().summary.distance;
    assert_eq!(inproc.brain().observed().chain.found_at_boot, 5);
    let _nodes = start_nodes_with(5, &NodeArgs { brain: vec!["--discover".into()], ..NodeArgs::default() });
    let mut sil = SocketSil::new(cfg, "vcan0", "vcan1", Duration::from_secs(2)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    let distance = sil.run(6.0, |_| {}).unwrap().summary.distance;
    println!("discovering brain: vcan {distance:.3} m, in-process {reference:.3} m");
    assert!((distance / reference - 1.0).abs() < 0.1, "vcan {distance} m against {reference} m in process");
}

/// The modular policy (one blob for any number of modules), trained on 5, 7, 9 and 11.
const MODULAR: &[u8] = include_bytes!("../../../../experiments/modular-s3/policy.blob");

/// An 8-module robot whose brain finds its chain and runs the modular policy, and what its node
/// processes are told for it: the blob as a file (as in the brain's flash) and the joints'
/// watchdog at three of the policy's periods.
fn modular_robot() -> (SilConfig, NodeArgs) {
    let cfg = SilConfig { discover: true, ..SilConfig::with_policy(8, MODULAR.to_vec()) };
    let blob = std::env::temp_dir().join("vcan-test-modular-s3.blob");
    std::fs::write(&blob, MODULAR).unwrap();
    let args = NodeArgs {
        brain: ["--discover", "--policy", &blob.display().to_string()].map(String::from).to_vec(),
        joint: vec!["--watchdog".into(), cfg.joint.watchdog_s.to_string()],
        ..NodeArgs::default()
    };
    (cfg, args)
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn the_modular_policy_on_vcan_crawls_8_modules_as_in_process() {
    // No policy was trained for 8 modules: the brain process finds 8 on the bus and lays the
    // shared actor over them.
    let (cfg, args) = modular_robot();
    let mut inproc = Sil::new(cfg.clone()).unwrap();
    let reference = inproc.run(6.0, |_| {}).unwrap().summary.distance;
    assert!(inproc.has_policy());
    let _nodes = start_nodes_for(&cfg, &args);
    let mut sil =
        SocketSil::new(SilConfig { policy: None, ..cfg }, "vcan0", "vcan1", Duration::from_secs(2)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    let report = sil.run(6.0, |_| {}).unwrap();
    let distance = report.summary.distance;
    println!(
        "modular policy, 8 modules: vcan {distance:.3} m, in-process {reference:.3} m, {} late answers",
        report.stats.late
    );
    assert!(reference > 3.0, "the policy crawls in process: {reference} m in 6 s");
    assert!((distance / reference - 1.0).abs() < 0.1, "vcan {distance} m against {reference} m in process");
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn a_node_process_killed_mid_crawl_leaves_a_passive_link_and_rejoins_when_restarted() {
    // Module 4's joint-node process is killed at 3 s (kill -9: its heartbeat stops, its joints get
    // no torque) and started again at 6 s: a fresh boot, which the brain must find and command.
    let (cfg, args) = modular_robot();
    let mut nodes = start_nodes_for(&cfg, &args);
    let mut sil =
        SocketSil::new(SilConfig { policy: None, ..cfg }, "vcan0", "vcan1", Duration::from_secs(2)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    let mut crashes = CrashSchedule::new(&[Crash { module: 4, at_s: 3.0, restart_s: Some(6.0) }]);
    // Module 4's heartbeats, as a tool on the bus hears them, with the simulated time.
    let mut listen = SocketCanBus::open("vcan0").unwrap();
    let module_4 = Source::Module(snake_protocol::ModuleId::new(4).unwrap());
    let mut heard = Vec::new();
    // Each segment's speed, and its node-steps without an answer (the stats count from the start).
    let mut silent = 0;
    let mut segment = |seconds: f64| {
        let r = sil
            .run_with(
                seconds,
                |_| {},
                |sim| {
                    crashes.at(sim.time(), &mut nodes).unwrap();
                    while let Some(f) = listen.recv(Duration::ZERO).unwrap() {
                        if let Ok(Message::Heartbeat(h)) = Message::decode(f.id().raw(), f.data())
                            && h.source == module_4
                        {
                            heard.push((sim.time(), h.modes));
                        }
                    }
                },
            )
            .unwrap();
        let since = r.stats.dead + r.stats.late - silent;
        silent = r.stats.dead + r.stats.late;
        (r.summary.distance / seconds as f32, since)
    };
    let before = segment(3.0);
    let crashed = segment(3.0);
    let back = segment(1.0);
    let after = segment(2.0);
    println!(
        "module 4 killed at 3 s, restarted at 6 s: {:.3} m/s before, {:.3} m/s crashed ({} silent node-steps), \
         {:.3} m/s and {} silent node-steps the second after, {:.3} m/s and {} silent the two after that",
        before.0, crashed.0, crashed.1, back.0, back.1, after.0, after.1
    );
    let modes_in = |from: f64, to: f64| -> Vec<[Mode; 2]> {
        heard.iter().filter(|(t, _)| (from..to).contains(t)).map(|(_, m)| *m).collect()
    };
    println!("module 4's heartbeats' modes from 6 s: {:?}", modes_in(6.0, 9.0));
    assert_eq!(before.1, 0);
    assert!(crashed.1 > 2500, "the killed node answered nothing for 3 s: {}", crashed.1);
    assert!(crashed.0 >= 0.15, "the robot crawls on with a passive link: {} m/s", crashed.0);
    assert!(modes_in(3.1, 6.0).is_empty(), "a killed node says nothing");
    assert_eq!(after.1, 0, "the restarted node answers every step");
    let commanded = modes_in(7.0, 9.0);
    assert!(
        !commanded.is_empty() && commanded.iter().all(|m| m[0] == Mode::Torque),
        "the brain commands the restarted node: its heartbeats' modes {commanded:?}"
    );
    assert!(after.0 >= 0.15, "{} m/s", after.0);
}

/// `kill -SIGNAL pid`.
fn signal(signal: &str, pid: u32) {
    let status = Command::new("kill").args([signal, &pid.to_string()]).status().unwrap();
    assert!(status.success(), "kill {signal} {pid}");
}

/// Two seconds of crawling, then four more during which the brain process is stopped `stalls`
/// times for 200 ms of wall time: the distance of those four seconds, and the run's lockstep
/// figures.
fn crawl_with_brain_stalls(cfg: &SilConfig, stalls: usize) -> (f32, snake_sil::SilStats) {
    let nodes = start_nodes(cfg.spec.modules);
    let brain = nodes.brain_pid();
    let mut sil = SocketSil::new(cfg.clone(), "vcan0", "vcan1", Duration::from_secs(2)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    let first = sil.run(2.0, |_| {}).unwrap();
    let staller = std::thread::spawn(move || {
        for _ in 0..stalls {
            std::thread::sleep(Duration::from_millis(100));
            signal("-STOP", brain);
            std::thread::sleep(Duration::from_millis(200));
            signal("-CONT", brain);
        }
    });
    let wall = std::time::Instant::now();
    let report = sil.run(4.0, |_| {}).unwrap();
    // The stalls fell inside the run (the VM takes about 11 s for it).
    assert!(wall.elapsed() > Duration::from_millis(300 * stalls as u64), "{:?}", wall.elapsed());
    staller.join().unwrap();
    let mut stats = report.stats;
    stats.brain_late += first.stats.brain_late;
    stats.late += first.stats.late;
    (report.summary.distance, stats)
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn a_brain_process_stalled_mid_crawl_costs_nothing() {
    // What a loaded machine does to a process, on purpose: the brain stopped three times for
    // 200 ms, several times the joints' 30 ms command watchdog. The simulator waits for each
    // period's Sync, so simulated time stands still with it. Before it did, the same stalls
    // ended the crawl: 0.070 m instead of 0.909 m (the joints latched CommandTimeout).
    let cfg = SilConfig::new(5);
    let (clean, clean_stats) = crawl_with_brain_stalls(&cfg, 0);
    let (stalled, stats) = crawl_with_brain_stalls(&cfg, 3);
    println!(
        "vcan, 4 s: {clean:.3} m undisturbed, {stalled:.3} m with the brain stalled ({} late periods, {} late answers)",
        stats.brain_late, stats.late
    );
    assert_eq!((clean_stats.brain_late, stats.brain_late), (0, 0), "the simulator waited for the brain");
    assert!((stalled / clean - 1.0).abs() < 0.05, "{stalled} m against {clean} m");
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn an_emergency_stop_sent_with_cansend_is_obeyed() {
    let _nodes = start_nodes(5);
    let mut sil = SocketSil::new(SilConfig::new(5), "vcan0", "vcan1", Duration::from_millis(200)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    sil.run(1.0, |_| {}).unwrap();
    // An emergency stop typed by an operator: EStop, cause "commanded", from node 0.
    let status = Command::new("cansend").args(["vcan0", "000#01"]).status().unwrap();
    assert!(status.success());
    sil.run(0.5, |_| {}).unwrap();
    let mut listen = SocketCanBus::open("vcan0").unwrap();
    let heartbeat = std::iter::from_fn(|| {
        sil.run(0.01, |_| {}).unwrap();
        listen.recv(Duration::from_millis(10)).unwrap()
    })
    .take(2000)
    .find_map(|f| match Message::decode(f.id().raw(), f.data()) {
        Ok(Message::Heartbeat(h))
            if h.source == Source::Module(snake_protocol::ModuleId::new(3).unwrap()) =>
        {
            Some(h)
        }
        _ => None,
    })
    .expect("module 3's heartbeat");
    assert_eq!(heartbeat.modes, [Mode::Off, Mode::Off]);
    assert_eq!(
        heartbeat.state,
        snake_protocol::NodeState::Stopped,
        "stays stopped despite the brain's setpoints"
    );
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn configuration_sent_with_cansend_without_a_session_is_refused() {
    use snake_protocol::transfer::{self, ParamEntry, ParamSet, TransferKind};
    use snake_protocol::{
        Axis, ClassicFrame, Destination, ModuleId, ParamId, ParamOp, ParamRequest, ParamStatus,
    };
    let _nodes = start_nodes(5);
    let mut sil = SocketSil::new(SilConfig::new(5), "vcan0", "vcan1", Duration::from_millis(200)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    sil.run(0.5, |_| {}).unwrap();
    let mut listen = SocketCanBus::open("vcan0").unwrap();
    let cansend = |frame: &ClassicFrame| {
        let status = Command::new("cansend").args(["vcan0", &format!("{frame:?}")]).status().unwrap();
        assert!(status.success(), "cansend {frame:?}");
    };
    let m2 = ModuleId::new(2).unwrap();
    let torque_limit = |op| {
        Message::ParamRequest(ParamRequest {
            dest: Destination::Module(m2),
            axis: Axis::Yaw,
            param: ParamId(0),
            op,
        })
    };
    // A write of module 2's yaw torque limit, then a parameter set of the same, then a read.
    cansend(&torque_limit(ParamOp::Write(1.0)).encode());
    let set = ParamSet { entries: [ParamEntry::new(Axis::Yaw, ParamId(0), 1.0)].into_iter().collect() };
    let mut buf = [0u8; 64];
    let bytes = transfer::encode_payload(&set, &mut buf).unwrap().to_vec();
    for m in transfer::segments(Destination::Module(m2), 9, TransferKind::ParamSet, &bytes) {
        cansend(&m.encode());
    }
    cansend(&torque_limit(ParamOp::Read).encode());
    let answers: Vec<_> = std::iter::from_fn(|| {
        sil.run(0.01, |_| {}).unwrap();
        listen.recv(Duration::from_millis(10)).unwrap()
    })
    .take(2000)
    .filter_map(|f| match Message::decode(f.id().raw(), f.data()) {
        Ok(Message::ParamResponse(r)) if r.source == m2 => Some(r),
        _ => None,
    })
    .take(2)
    .collect();
    println!("module 2 answered {answers:?}");
    assert_eq!(answers.len(), 2);
    assert_eq!((answers[0].write, answers[0].status), (true, ParamStatus::Unauthorized));
    assert_eq!((answers[1].write, answers[1].status), (false, ParamStatus::Ok));
    assert_eq!(answers[1].value, answers[0].value, "neither the write nor the set changed the limit");
    assert_ne!(answers[1].value, 1.0);
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn a_signed_policy_uploaded_on_vcan_runs_and_a_forged_one_is_refused() {
    use snake_protocol::transfer::{TransferKind, segments};
    use snake_protocol::{Destination, NodeState};
    let shipped = include_bytes!("../../../../experiments/fast-n9-s1/policy.blob");
    let _nodes = start_nodes(9);
    let mut sil = SocketSil::new(SilConfig::new(9), "vcan0", "vcan1", Duration::from_millis(200)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    sil.run(0.5, |_| {}).unwrap();
    let mut tool = SocketCanBus::open("vcan0").unwrap();
    let mut listen = SocketCanBus::open("vcan0").unwrap();
    // Uploads `blob` as a laptop on the bus would, 10 frames per millisecond, then runs 1 s; returns
    // the group torque frames and the brain's last heartbeat meanwhile.
    let mut upload = |session: u8, blob: &[u8]| {
        let frames: Vec<_> = segments(Destination::All, session, TransferKind::PolicyBlob, blob).collect();
        for chunk in frames.chunks(10) {
            for m in chunk {
                tool.send(&snake_sil::BusFrame::Classic(m.encode())).unwrap();
            }
            sil.run(0.001, |_| {}).unwrap();
        }
        while listen.recv(Duration::ZERO).unwrap().is_some() {}
        let (mut torques, mut heartbeat) = (0, None);
        for _ in 0..100 {
            sil.run(0.01, |_| {}).unwrap();
            while let Some(f) = listen.recv(Duration::from_millis(1)).unwrap() {
                match Message::decode(f.id().raw(), f.data()) {
                    Ok(Message::GroupTorque(_)) => torques += 1,
                    Ok(Message::Heartbeat(h)) if h.source == Source::Brain => heartbeat = Some(h),
                    _ => {}
                }
            }
        }
        (torques, heartbeat.expect("the brain's heartbeat"))
    };
    let mut forged = shipped.to_vec();
    forged[shipped.len() / 2] ^= 0x01;
    let (torques, heartbeat) = upload(1, &forged);
    println!("forged upload: {torques} group torque frames, brain heartbeat {heartbeat:?}");
    assert_eq!(torques, 0, "the brain stays on the serpenoid");
    assert!(heartbeat.rejected >= 1 && heartbeat.state == NodeState::Operational);
    let (torques, after) = upload(2, shipped);
    println!("signed upload: {torques} group torque frames, brain heartbeat {after:?}");
    assert!(torques > 100, "the brain runs the uploaded policy: {torques} group torque frames in 1 s");
    assert_eq!(after.rejected, heartbeat.rejected, "the signed blob was not refused");
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn faults_injected_by_every_sender_leave_the_robot_safe() {
    // Every process drops, duplicates, delays and corrupts 2 % of what it sends on the robot bus.
    let faults = FaultArgs { drop: 0.02, duplicate: 0.02, delay: 0.02, corrupt: 0.02, fault_seed: 5 };
    let _nodes = start_nodes_with(5, &faults.into());
    let cfg = SilConfig::new(5);
    let spec = cfg.spec.clone();
    let mut sil = SocketSil::new(cfg, "vcan0", "vcan1", Duration::from_secs(2)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    let report = sil.run(5.0, |_| {}).unwrap();
    println!("with sender faults: {:.3} m in 5 s, {} late", report.summary.distance, report.stats.late);
    assert!(report.stats.max_angle <= spec.range() + 0.01, "angle {}", report.stats.max_angle);
    assert!(report.stats.max_torque <= spec.torque_limit);
    assert!(report.summary.distance > 0.3, "the robot still crawls: {}", report.summary);
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn a_replayed_log_reaches_candump_frame_for_frame() {
    let mut cfg = SilConfig::new(5);
    cfg.record = true;
    let mut sil = Sil::new(cfg).unwrap();
    sil.run(0.5, |_| {}).unwrap();
    let log: Vec<_> = sil.robot_bus().recording().to_vec();
    let capture = std::env::temp_dir().join(format!("replay-{}.log", std::process::id()));
    let file = std::fs::File::create(&capture).unwrap();
    let mut candump = Command::new("candump").args(["-L", "vcan0"]).stdout(file).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let mut bus = SocketCanBus::open("vcan0").unwrap();
    let start = std::time::Instant::now();
    let sent = snake_sil::replay::replay(&log, &mut bus, |t| {
        std::thread::sleep(
            (start + Duration::from_secs_f64(t)).saturating_duration_since(std::time::Instant::now()),
        );
    })
    .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    candump.kill().unwrap();
    candump.wait().unwrap();
    let text = std::fs::read_to_string(&capture).unwrap();
    let heard: Vec<_> =
        snake_sil::record::parse_candump(&text).unwrap().into_iter().map(|(_, d)| d.frame).collect();
    println!("replayed {sent} frames, candump captured {}", heard.len());
    assert_eq!(heard, log.iter().map(|d| d.frame).collect::<Vec<_>>());
}

/// The pitch angles of the last sample, deg.
fn final_angles(samples: &[PostureSample]) -> String {
    let last = samples.last().map(|s| s.angle.as_slice()).unwrap_or_default();
    last.iter().map(|a| format!("{:.2}", a.to_degrees())).collect::<Vec<_>>().join(" ")
}

// Named to sort after the nine-process crawl, which must run first (see above).
#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn l_shape_7_on_vcan_reaches_every_angle_as_in_process() {
    let name = "l-shape-7";
    let seconds = 7.0;
    let file = PostureFile::find(name).unwrap();
    let mut inproc = Sil::new(file.sil_config()).unwrap();
    let reference = file.after_start(&run_posture(&mut inproc, &file, seconds, 1).unwrap());
    let planner = inproc.brain().planner();
    println!(
        "{name} in-process: {:?}\n{}",
        planner.status(),
        report(planner, &PostureFigures::measure(&file, &reference))
    );

    // The brain-node prints its planner's moves and end on stderr.
    let brain = vec!["--posture".to_string(), name.to_string()];
    let _nodes = start_nodes_with(file.modules, &NodeArgs { brain, ..NodeArgs::default() });
    let cfg = file.sil_config();
    let spec = cfg.spec.clone();
    // As generous as the crawl's: the VM runs seven processes on one emulated core.
    let mut sil = SocketSil::new(cfg, "vcan0", "vcan1", Duration::from_secs(2)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    let mut samples = Vec::new();
    let mut clamped = 0;
    let run = sil
        .run_with(
            seconds,
            |_| {},
            |sim| {
                samples.push(sim_sample(sim));
                clamped = sim.clamped();
            },
        )
        .unwrap();
    let samples = file.after_start(&samples);
    let f = PostureFigures::measure(&file, &samples);
    println!("{name} on vcan, {} late answers:\n{}", run.stats.late, report_figures(&f));
    println!(
        "{name} final pitch angles, deg: vcan {}; in-process {}",
        final_angles(&samples),
        final_angles(&reference)
    );
    assert_eq!(f.violations(&file, &spec), Vec::<String>::new(), "{name}");
    assert_eq!(clamped, 0, "{name}: no torque command beyond the limit");
}
