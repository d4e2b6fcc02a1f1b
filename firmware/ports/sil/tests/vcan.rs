//! The firmware in the loop on real SocketCAN interfaces, every node a separate process. Needs
//! `vcan0` and `vcan1` (`mtu 72`): run inside the VM, `bash .ci/vm-test.sh -- <this test binary>
//! --ignored`.
#![cfg(target_os = "linux")]

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use snake_protocol::{Message, Mode, Source};
use snake_sil::processes::NodeProcesses;
use snake_sil::socketcan_bus::SocketCanBus;
use snake_sil::sockets::SocketSil;
use snake_sil::{CanBus, Sil, SilConfig};

fn start_nodes(modules: usize) -> NodeProcesses {
    let bins = (Path::new(env!("CARGO_BIN_EXE_joint-node")), Path::new(env!("CARGO_BIN_EXE_brain-node")));
    NodeProcesses::start(bins.0, bins.1, modules, ("vcan0", "vcan1"), 0.001, 100).unwrap()
}

#[test]
#[ignore = "needs vcan0 and vcan1: run inside the VM (.ci/vm-test.sh)"]
fn nine_processes_on_vcan_crawl_like_the_in_process_run() {
    let cfg = SilConfig::new(9);
    let mut inproc = Sil::new(cfg.clone()).unwrap();
    let reference = inproc.run(20.0, |_| {}).unwrap();
    let _nodes = start_nodes(9);
    // Generous: the VM runs ten processes on one emulated core, and a late answer costs a step.
    let mut sil = SocketSil::new(cfg, "vcan0", "vcan1", Duration::from_secs(2)).unwrap();
    sil.wait_for_nodes(Duration::from_secs(30)).unwrap();
    let report = sil.run(20.0, |_| {}).unwrap();
    let ratio = report.summary.distance / reference.summary.distance;
    println!(
        "vcan {:.3} m, in-process {:.3} m ({:.1} %), late {}",
        report.summary.distance,
        reference.summary.distance,
        ratio * 100.0,
        report.stats.late
    );
    assert!(
        (ratio - 1.0).abs() < 0.05,
        "vcan {} m against {} m, {} late",
        report.summary.distance,
        reference.summary.distance,
        report.stats.late
    );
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
