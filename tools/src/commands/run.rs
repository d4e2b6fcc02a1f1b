//! `snake run`: the firmware in the loop with the simulated robot, on the in-process buses.

use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;

use crate::keys::TrustArgs;

use indicatif::{ProgressBar, ProgressStyle};
use snake_brain::Path;
use snake_record::{FirmwareWatch, RecordArgs};
use snake_sil::faulty::FaultArgs;
use snake_sil::record::{write_candump, write_pcap};
use snake_sil::{Babbler, Crash, KnockOver, Sil, SilConfig};
use snake_sim::{GroundModel, RobotSpec, SurfaceChoice, report};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Modules in the robot (default: the spec's, or 9).
    #[arg(long, value_parser = clap::value_parser!(u8).range(4..=63))]
    modules: Option<u8>,
    /// Simulated seconds.
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Robot spec (TOML) instead of the thesis robot. What it sets stands unless a flag given here
    /// (--modules, --surface, --ground, --seed) overrides it.
    #[arg(long)]
    spec: Option<PathBuf>,
    /// Surface (thesis table 3.3).
    #[arg(long, value_parser = snake_sim::Surface::names())]
    surface: Option<String>,
    /// Ground model.
    #[arg(long, value_enum)]
    ground: Option<GroundModel>,
    /// Robot bus: `inproc` (deterministic, virtual time) or a SocketCAN interface (`vcan0`): then
    /// every joint node and the brain run as separate processes (`joint-node`, `brain-node`, built
    /// by `cargo build --release -p snake-sil`).
    #[arg(long, default_value = "inproc")]
    bus: String,
    /// Plant link: `inproc`, or a SocketCAN interface (`vcan1`) with a SocketCAN robot bus.
    #[arg(long, default_value = "inproc")]
    plant: String,
    /// What drives the yaw joints: `policy` (the brain runs a trained policy blob and sends Torque
    /// commands) or `serpenoid` (Position-mode setpoints of the serpenoid gait). Default: the policy
    /// where there is one (--policy, or the shipped one for 9 modules), else the serpenoid.
    #[arg(long, value_enum)]
    gait: Option<Gait>,
    /// Let the serpenoid drift: no line-of-sight steering through its offset (docs/sil.md).
    #[arg(long)]
    no_steering: bool,
    /// The path the steered serpenoid follows from where the robot starts: `straight`, or an arc's
    /// radius in metres (`arc:4`, `arc:-4` turns right).
    #[arg(long, default_value = "straight")]
    course: Path,
    /// The policy blob (`snake train` writes one); default: the shipped 9-module policy
    /// (experiments/fast-n9-s1).
    #[arg(long)]
    policy: Option<PathBuf>,
    /// Brain control rate, Hz (default: 50 with a policy, the rate it was trained at; 100 with the
    /// serpenoid).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    control_hz: Option<u32>,
    /// Seed of the run (sensor noise, bus faults; default: the spec's, or 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Robot-bus frames lost, per frame.
    #[arg(long, default_value_t = 0.0)]
    drop: f64,
    /// Robot-bus frames delivered twice, per frame.
    #[arg(long, default_value_t = 0.0)]
    duplicate: f64,
    /// Robot-bus frames delivered 4 ms late, per frame.
    #[arg(long, default_value_t = 0.0)]
    delay: f64,
    /// Robot-bus transmissions corrupted (error frame and retransmission), per frame.
    #[arg(long, default_value_t = 0.0)]
    corrupt: f64,
    /// A node flooding identifier 0x07F from this second on.
    #[arg(long)]
    babble_from: Option<f64>,
    /// Crash a module's node: MODULE@SECONDS, or MODULE@SECONDS-RESTART (a node crashed at 0
    /// boots at RESTART). The module stays in the chain, its joints unpowered.
    #[arg(long)]
    crash: Vec<String>,
    /// The brain finds its chain on the bus from the joint nodes' heartbeats at boot, and grows it
    /// when a node beyond it appears (a policy then has to be a modular one: it runs on any length).
    #[arg(long)]
    discover: bool,
    /// Knock the robot onto its right side at this second (in-process, `--ground wheels`): the
    /// brain hands the gait to the pitch joints, docs/planner.md.
    #[arg(long)]
    knock_over: Option<f64>,
    /// Also log the plant link (16 frames per module per millisecond: large).
    #[arg(long)]
    plant_log: bool,
    /// Where the summary's CSV, plots and bus logs go.
    #[arg(long, default_value = "target/snake-run")]
    out: PathBuf,
    /// The key the brain trusts to sign its policy.
    #[command(flatten)]
    trust: TrustArgs,
    #[command(flatten)]
    record: RecordArgs,
}

/// What drives the yaw joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Gait {
    /// A trained policy's torques.
    Policy,
    /// The serpenoid's position setpoints.
    Serpenoid,
}

/// The widest the centre of mass strays from `path` (which starts where it starts) over `samples`, m.
fn widest_off(path: &Path, samples: &[snake_sim::run::Sample]) -> f32 {
    let centre = |s: &snake_sim::run::Sample| {
        let n = s.modules.len().max(1) as f32;
        s.modules.iter().fold((0.0, 0.0), |(x, y), m| (x + m.position.x / n, y + m.position.y / n))
    };
    let Some(start) = samples.first().map(centre) else { return 0.0 };
    samples
        .iter()
        .map(|s| {
            let (x, y) = centre(s);
            path.track(x - start.0, y - start.1).0.abs()
        })
        .fold(0.0, f32::max)
}

/// What drives the gait axis, in words: the serpenoid, a policy, or a residual policy (whose blob
/// carries a base).
fn gait_source(policy: Option<&[u8]>) -> &'static str {
    let residual = |blob| {
        snake_policy::blob::decode(crate::keys::unsigned(blob)).is_ok_and(|(_, _, base)| base.is_some())
    };
    match policy {
        None => "the serpenoid (Position mode)",
        Some(blob) if residual(blob) => "the residual policy over the steered serpenoid (Torque mode)",
        Some(_) => "the policy (Torque mode)",
    }
}

/// The 9-module policy the main command runs: TD3 with the fast preset, 600,000 transitions from
/// randomised starts, seed 1 (docs/EXPERIMENTS.md, experiment 6).
const SHIPPED_POLICY: &[u8] = include_bytes!("../../../experiments/fast-n9-s1/policy.blob");
const SHIPPED_MODULES: usize = 9;

/// The main job as `snake run` with no flags runs it: the shipped policy on the thesis robot,
/// trusting the development key, the robot bus recorded for its logs.
pub(super) fn main_job() -> SilConfig {
    SilConfig { record: true, ..SilConfig::with_policy(SHIPPED_MODULES, SHIPPED_POLICY.to_vec()) }
}

impl Args {
    /// The robot-bus fault options, as the hub and the node processes both take them, seeded
    /// with the run's seed.
    fn faults(&self, seed: u64) -> FaultArgs {
        FaultArgs {
            drop: self.drop,
            duplicate: self.duplicate,
            delay: self.delay,
            corrupt: self.corrupt,
            fault_seed: seed,
        }
    }
}

fn crash(text: &str) -> Result<Crash, String> {
    let bad = || format!("--crash {text:?}: expected MODULE@SECONDS or MODULE@SECONDS-RESTART");
    let (module, when) = text.split_once('@').ok_or_else(bad)?;
    let module: u8 = module.parse().map_err(|_| bad())?;
    let (at, restart) = match when.split_once('-') {
        Some((a, r)) => (a, Some(r.parse::<f64>().map_err(|_| bad())?)),
        None => (when, None),
    };
    let at_s: f64 = at.parse().map_err(|_| bad())?;
    if !(at_s.is_finite() && at_s >= 0.0) || restart.is_some_and(|r| !(r.is_finite() && r > at_s)) {
        return Err(format!("--crash {text:?}: times are seconds from 0, the restart after the crash"));
    }
    Ok(Crash { module, at_s, restart_s: restart })
}

/// The robot of the run: the spec's (or the thesis robot), with what the flags given override.
fn robot_spec(args: &Args) -> Result<RobotSpec, crate::error::Error> {
    let mut spec = match &args.spec {
        Some(path) => RobotSpec::load(path)?,
        None => RobotSpec::default(),
    };
    if let Some(m) = args.modules {
        spec.modules = usize::from(m);
    }
    if let Some(seed) = args.seed {
        spec.seed = seed;
    }
    if let Some(s) = &args.surface {
        spec.surface = SurfaceChoice::Named(s.clone());
    }
    if let Some(g) = args.ground {
        spec.ground = g;
    }
    Ok(spec)
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let sockets = match (args.bus.as_str(), args.plant.as_str()) {
        ("inproc", "inproc") => false,
        (bus, plant) if bus != "inproc" && plant != "inproc" => true,
        _ => {
            return Err(crate::error::Error::input(
                "--bus and --plant: both in-process or both SocketCAN interfaces",
            ));
        }
    };
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(crate::error::Error::input(format!("--seconds {}: must be positive", args.seconds)));
    }
    let spec = robot_spec(args)?;
    let modules = spec.modules;
    let policy = match args.gait {
        Some(g) => g == Gait::Policy,
        None => args.policy.is_some() || (modules == SHIPPED_MODULES && !sockets),
    };
    let mut cfg = if policy {
        let blob = match &args.policy {
            Some(path) => std::fs::read(path).map_err(|e| crate::error::io(path, e))?,
            None if modules == SHIPPED_MODULES => SHIPPED_POLICY.to_vec(),
            None => {
                return Err(crate::error::Error::input(format!(
                    "the shipped policy is for {SHIPPED_MODULES} modules: give --policy or --gait serpenoid"
                )));
            }
        };
        let (key, name) = args.trust.key()?;
        println!("policy key: {name}");
        SilConfig { policy_key: key, ..SilConfig::with_policy(modules, blob) }
    } else {
        SilConfig::new(modules)
    };
    cfg.spec = spec;
    if let Some(hz) = args.control_hz {
        cfg.control_hz = hz;
        cfg.joint.watchdog_s = cfg.joint.watchdog_s.max(3.0 / hz as f32);
    }
    cfg.robot_faults = args.faults(cfg.spec.seed).faults()?;
    cfg.babbler = args.babble_from.map(|from_s| Babbler { id: 0x07F, from_s, until_s: f64::INFINITY });
    cfg.crashes =
        args.crash.iter().map(|c| crash(c)).collect::<Result<_, _>>().map_err(crate::error::Error::input)?;
    if let Some(c) = cfg.crashes.iter().find(|c| !(1..modules).contains(&usize::from(c.module))) {
        return Err(crate::error::Error::input(format!(
            "--crash {}@{}: joint nodes are on modules 1..={}",
            c.module,
            c.at_s,
            modules - 1
        )));
    }
    if let Some((i, c)) =
        cfg.crashes.iter().enumerate().find(|(i, c)| cfg.crashes[..*i].iter().any(|d| d.module == c.module))
    {
        return Err(crate::error::Error::input(format!(
            "--crash {}@{}: module {} crashes once a run (crash {} names it again)",
            c.module,
            c.at_s,
            c.module,
            i + 1
        )));
    }
    cfg.knock_over = args.knock_over.map(|at_s| KnockOver { at_s, roll_deg: 90.0 });
    cfg.discover = args.discover;
    if args.no_steering {
        cfg.steering = None;
    }
    if args.course != Path::Line {
        let serpenoid = cfg.policy.is_none();
        let Some(steering) = cfg.steering.as_mut().filter(|_| serpenoid) else {
            return Err(crate::error::Error::input(
                "--course arc: only the steered serpenoid follows an arc (--gait serpenoid, without --no-steering)",
            ));
        };
        steering.path = args.course;
    }
    if sockets && cfg.knock_over.is_some() {
        return Err(crate::error::Error::input(
            "--knock-over pushes the simulated robot in-process only; drop --bus/--plant",
        ));
    }
    if sockets {
        return Ok(sockets::run(args, cfg)?);
    }
    cfg.record = true;
    cfg.record_plant = args.plant_log;
    let gait = gait_source(cfg.policy.as_deref());
    let mut sil = Sil::new(cfg)?;
    let bar = ProgressBar::new(1000);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {percent:>3}% simulated, {elapsed} elapsed, eta {eta}")
    {
        bar.set_style(style);
    }
    let course = sil.config().steering.map_or(Path::Line, |s| s.path);
    let mut recorder = args.record.recorder(sil.sim().spec(), course).map_err(crate::error::Error::input)?;
    let mut watch = FirmwareWatch::default();
    let wall = std::time::Instant::now();
    let report = sil.run_watched(args.seconds, |sil, f| {
        bar.set_position((f * 1000.0) as u64);
        if let Some(r) = recorder.as_mut() {
            watch.sample(r, sil);
        }
    })?;
    bar.finish_and_clear();
    let realtime = args.seconds / wall.elapsed().as_secs_f64();
    write_outputs(args, &sil, &report).map_err(|e| format!("writing {}: {e}", args.out.display()))?;
    let recorded = match recorder.as_mut() {
        Some(r) => {
            r.fact("gait", gait);
            r.summary(&report.summary);
            r.fact("robot-bus load", format!("{:.1} %", report.robot_load * 100.0));
            args.record.write(r, &args.out)?
        }
        None => Vec::new(),
    };

    println!(
        "{} modules, joint firmware at {:.0} Hz, brain at {} Hz running {}, in lockstep",
        sil.sim().spec().modules,
        1.0 / sil.sim().dt(),
        sil.config().control_hz,
        gait
    );
    println!("{}", report.summary);
    if let Some(s) = sil.config().steering.filter(|s| s.path != Path::Line) {
        println!(
            "course           {}: the centre of mass at most {:.3} m off it",
            s.path,
            widest_off(&s.path, &report.samples)
        );
    }
    let r = &report.robot;
    println!(
        "robot bus        {:.1} % of 1 Mbit/s, {} frames, max latency {:.2} ms, {} error frames, {} dropped, {} duplicated, {} delayed",
        report.robot_load * 100.0,
        r.frames,
        r.max_latency_s * 1e3,
        r.error_frames,
        r.dropped,
        r.duplicated,
        r.delayed
    );
    println!(
        "lockstep         {} late answers, {} node-steps of crashed nodes",
        report.stats.late, report.stats.dead
    );
    let brain = sil.brain().observed();
    println!(
        "brain            {} fault reports, {} nodes lost, {} undecodable frames, {} periods on the serpenoid for stale inputs, {} axis swaps (lying {:?}), {} joints re-armed after a fall, {} after the start stalled them",
        brain.fault_reports,
        brain.lost,
        brain.undecodable,
        brain.fallbacks,
        brain.swaps,
        sil.brain().lie(),
        brain.fall_clears,
        brain.stall_clears
    );
    println!("chain            {}", brain.chain);
    for n in sil.nodes() {
        let (yaw, pitch) = (n.joint(snake_protocol::Axis::Yaw), n.joint(snake_protocol::Axis::Pitch));
        if !yaw.faults().is_empty() || !pitch.faults().is_empty() || n.counters().rejected > 0 {
            let names = |f: snake_protocol::FaultSet| {
                f.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join("+")
            };
            println!(
                "module {:>2}        yaw {:?} [{}], pitch {:?} [{}], {} frames refused",
                n.id().get(),
                yaw.mode(),
                names(yaw.faults()),
                pitch.mode(),
                names(pitch.faults()),
                n.counters().rejected
            );
        }
    }
    println!("realtime factor  {realtime:.1}x");
    println!(
        "wrote trajectories.csv, positions.svg, velocities.svg, paths.svg, robot-bus.log (candump), robot-bus.pcap{} in {}",
        if args.plant_log { ", plant-link.log" } else { "" },
        args.out.display()
    );
    for path in recorded {
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// A run whose nodes are processes on SocketCAN interfaces.
mod sockets {
    use std::path::Path;
    use std::time::Duration;

    use snake_sil::SilConfig;
    use snake_sil::processes::{CrashSchedule, NodeArgs, NodeProcesses};
    use snake_sil::sockets::SocketSil;

    use super::Args;

    fn binary(name: &str) -> Result<std::path::PathBuf, String> {
        let exe = std::env::current_exe().map_err(|e| format!("cannot find this program: {e}"))?;
        let path = exe.parent().unwrap_or(Path::new(".")).join(name);
        if path.exists() {
            Ok(path)
        } else {
            Err(format!(
                "{} not found: build the nodes with `cargo build --release -p snake-sil`",
                path.display()
            ))
        }
    }

    pub fn run(args: &Args, mut cfg: SilConfig) -> Result<(), String> {
        let modules = cfg.spec.modules;
        let (joint_node, brain_node) = (binary("joint-node")?, binary("brain-node")?);
        let buses = (args.bus.as_str(), args.plant.as_str());
        let mut node_args: NodeArgs = args.faults(cfg.spec.seed).into();
        std::fs::create_dir_all(&args.out).map_err(|e| e.to_string())?;
        if let Some(blob) = cfg.policy.take() {
            // Refused here with the in-process run's message, not by a brain process that exits.
            let mut store = vec![0; snake_policy::MAX_WEIGHTS];
            snake_policy::Policy::load_signed(&blob, &cfg.policy_key, modules as u8, &mut store)
                .map_err(|e| snake_sil::SilError::Policy(e).to_string())?;
            // The brain process boots with it, as from its flash.
            let path = args.out.join("policy.blob");
            std::fs::write(&path, blob).map_err(|e| format!("{}: {e}", path.display()))?;
            node_args.brain.extend(["--policy".into(), path.display().to_string()]);
            if let Some(key) = &args.trust.policy_key {
                node_args.brain.extend(["--policy-key".into(), key.display().to_string()]);
            }
        }
        node_args.joint.extend(["--watchdog".into(), cfg.joint.watchdog_s.to_string()]);
        // The processes crash for real: killed, and started again.
        let mut crashes = CrashSchedule::new(&std::mem::take(&mut cfg.crashes));
        match cfg.steering {
            None => node_args.brain.push("--no-steering".into()),
            Some(s) if s.path != snake_brain::Path::Line => {
                node_args.brain.extend(["--course".into(), s.path.to_string()])
            }
            Some(_) => {}
        }
        if cfg.discover {
            node_args.brain.push("--discover".into());
        }
        let mut nodes = NodeProcesses::start(
            &joint_node,
            &brain_node,
            cfg.spec.modules,
            buses,
            cfg.spec.dt,
            cfg.control_hz,
            &node_args,
        )
        .map_err(|e| format!("cannot start the node processes: {e}"))?;
        let mut sil = SocketSil::new(cfg, &args.bus, &args.plant, Duration::from_millis(50))
            .map_err(|e| e.to_string())?;
        sil.wait_for_nodes(Duration::from_secs(20)).map_err(|e| e.to_string())?;
        let mut killed = Ok(());
        let report = sil
            .run_with(
                args.seconds,
                |_| {},
                |sim| {
                    if killed.is_ok() {
                        killed = crashes.at(sim.time(), &mut nodes);
                    }
                },
            )
            .map_err(|e| e.to_string())?;
        killed.map_err(|e| format!("cannot kill or restart a joint node: {e}"))?;
        drop(nodes);
        println!("{modules} processes on {} and {}, in lockstep", args.bus, args.plant);
        println!("{}", report.summary);
        println!(
            "robot bus        {:.1} % of 1 Mbit/s, as the simulator's socket saw it",
            report.robot_load * 100.0
        );
        println!(
            "lockstep         {} late answers, {} node-steps without an answer (nodes taken for gone)",
            report.stats.late, report.stats.dead
        );
        snake_sim::report::write_csv(&args.out.join("trajectories.csv"), &report.samples)
            .map_err(|e| e.to_string())?;
        snake_sim::report::write_plots(&args.out, &report.samples).map_err(|e| e.to_string())?;
        Ok(())
    }
}

fn write_outputs(
    args: &Args,
    sil: &Sil,
    report: &snake_sil::SilReport,
) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all(&args.out)?;
    report::write_csv(&args.out.join("trajectories.csv"), &report.samples)?;
    report::write_plots(&args.out, &report.samples)?;
    let robot = sil.robot_bus();
    write_candump(BufWriter::new(File::create(args.out.join("robot-bus.log"))?), "vcan0", robot.recording())?;
    write_pcap(BufWriter::new(File::create(args.out.join("robot-bus.pcap"))?), robot.recording())?;
    if args.plant_log {
        let plant = sil.plant_link();
        write_candump(
            BufWriter::new(File::create(args.out.join("plant-link.log"))?),
            "vcan1",
            plant.recording(),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use snake_sim::{GroundModel, SurfaceChoice};

    use super::super::parse;
    use super::{Args, exec, robot_spec};
    use crate::error::Failure;

    const DEFECTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../host-sim/scenarios/defective-11.toml");

    #[test]
    fn the_spec_stands_unless_a_flag_overrides_it() {
        let spec = robot_spec(&parse::<Args>(&format!("--spec {DEFECTIVE}"))).unwrap();
        assert_eq!((spec.modules, spec.faults.len()), (11, 3), "the spec's 11 modules and faults");
        let line = format!("--spec {DEFECTIVE} --modules 13 --seed 7 --surface unseen-2 --ground wheels");
        let spec = robot_spec(&parse::<Args>(&line)).unwrap();
        assert_eq!((spec.modules, spec.seed, spec.ground), (13, 7, GroundModel::Wheels));
        assert_eq!(spec.surface, SurfaceChoice::Named("unseen-2".into()));
        assert_eq!(robot_spec(&parse::<Args>("")).unwrap().modules, 9, "the thesis robot");
    }

    #[test]
    fn flags_that_do_not_go_together_are_refused_as_input_before_anything_runs() {
        for line in [
            "--bus vcan0",
            "--plant vcan1",
            "--gait policy --course arc:4",
            "--gait serpenoid --no-steering --course arc:-4",
            "--seconds 0",
            "--crash 9@1",
            "--modules 5 --crash 0@1",
            "--crash 3@nan",
            "--crash 3@-1",
            "--crash 3@5-2",
            "--crash 3@1 --crash 3@4",
        ] {
            let e = exec(&parse::<Args>(line)).expect_err(line);
            assert_eq!(e.kind, Failure::BadInput, "{line}: {e}");
        }
    }
}
