use snake_brain::Path;
use snake_protocol::{Axis, Fault};
use snake_sil::{Sil, SilConfig};
use snake_sim::FaultSpec;

use super::animate::{self, View};
use super::{FirmwareWatch, RecordArgs, Recorder};

const MODULES: usize = 7;
const SECONDS: f64 = 2.0;

/// A 7-module serpenoid run with module 3's yaw joint stuck at 10 deg, recorded, and when that
/// joint's Stuck latched as the run itself showed it, s.
fn faulted_run() -> (Recorder, f64) {
    let mut cfg = SilConfig::new(MODULES);
    cfg.spec.faults.push(FaultSpec::Stuck {
        module: 3,
        axis: Axis::Yaw,
        angle_deg: 10.0,
        tolerance_deg: 0.02,
    });
    let mut sil = Sil::new(cfg).unwrap();
    let mut recorder = Recorder::new(sil.sim().spec(), Path::Line);
    let (mut watch, mut latched) = (FirmwareWatch::default(), None);
    sil.run_watched(SECONDS, |sil, _| {
        watch.sample(&mut recorder, sil);
        let stuck = sil.nodes().nth(2).is_some_and(|n| n.joint(Axis::Yaw).faults().contains(Fault::Stuck));
        if stuck && latched.is_none() {
            latched = Some(sil.sim().time());
        }
    })
    .unwrap();
    (recorder, latched.expect("the stuck joint is flagged within the run"))
}

/// Every entity in the recording at `path`: its rows and their `sim_time` times, ns (none for
/// static rows), read back with Rerun's own decoder.
#[cfg(feature = "rerun")]
fn read_back(path: &std::path::Path) -> std::collections::BTreeMap<String, Vec<Option<i64>>> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut entities = std::collections::BTreeMap::<String, Vec<Option<i64>>>::new();
    for msg in re_log_encoding::DecoderApp::decode_lazy(file) {
        let re_log_types::LogMsg::ArrowMsg(_, arrow) = msg.unwrap() else { continue };
        let chunk = re_chunk::Chunk::from_arrow_msg(&arrow).unwrap();
        let rows =
            entities.entry(chunk.entity_path().to_string().trim_start_matches('/').to_owned()).or_default();
        match chunk.timelines().get(&super::rrd::TIMELINE.into()) {
            Some(t) => rows.extend(t.times_raw().iter().map(|&ns| Some(ns))),
            None => rows.extend(std::iter::repeat_n(None, chunk.num_rows())),
        }
    }
    entities
}

#[cfg(feature = "rerun")]
#[test]
fn a_recording_holds_every_module_and_joint_over_the_whole_run_and_the_fault_when_it_latched() {
    let (recorder, latched) = faulted_run();
    let dir = std::env::temp_dir().join(format!("snake-record-{}", std::process::id()));
    let path = dir.join("run.rrd");
    let args = RecordArgs { rerun: Some(path.clone()), animate: false };
    std::fs::create_dir_all(&dir).unwrap();
    args.write(&recorder, &dir).unwrap();
    let entities = read_back(&path);
    let samples = (SECONDS / 0.02).round() as usize + 1;
    let ns = |s: f64| (s * 1e9).round() as i64;
    // The sim's clock sums f32 steps: within a microsecond of the run's length.
    let near =
        |t: Option<&Option<i64>>, s: f64| t.copied().flatten().is_some_and(|t| (t - ns(s)).abs() < 1_000);
    let whole_run =
        |rows: &[Option<i64>]| rows.len() == samples && near(rows.first(), 0.0) && near(rows.last(), SECONDS);
    for m in 1..=MODULES {
        let module = format!("world/robot/{m}");
        assert!(entities.get(&module).is_some_and(|r| whole_run(r)), "{module}: {:?}", entities.get(&module));
        for part in ["body", "wheels"] {
            assert_eq!(
                entities.get(&format!("{module}/{part}")).map(Vec::as_slice),
                Some(&[None][..]),
                "{part}: static"
            );
        }
    }
    for j in 1..MODULES {
        for axis in ["yaw", "pitch"] {
            for series in ["angle", "speed", "torque"] {
                let name = format!("joints/{j}/{axis}/{series}");
                assert!(entities.get(&name).is_some_and(|r| whole_run(r)), "{name}");
            }
            // From the brain's first setpoints (its first period) to the end, in Position mode: the
            // stuck joint leaves it when its fault turns the motor off.
            let command = &entities[&format!("joints/{j}/{axis}/command")];
            let stuck = (j, axis) == (3, "yaw");
            assert!(near(command.first(), 0.02), "joint {j} {axis}: {:?}", command.first());
            assert_eq!(near(command.last(), SECONDS), !stuck, "joint {j} {axis}");
        }
    }
    assert!(entities.get("bus/robot/load").is_some_and(|r| r.len() == samples - 1));
    let events = &entities["joints/3/yaw/events"];
    assert!(events.contains(&Some(ns(latched))), "the latch at {latched} s among {events:?}");
    assert!(entities.contains_key("run") && entities.contains_key("world/course"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_animations_have_ten_frames_a_second_and_stay_small() {
    let (recorder, _) = faulted_run();
    let dir = std::env::temp_dir().join(format!("snake-animate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    RecordArgs { rerun: None, animate: true }.write(&recorder, &dir).unwrap();
    let frames = (SECONDS * animate::FPS).round() as usize + 1;
    assert_eq!(animate::frames(&recorder).len(), frames);
    for view in View::ALL {
        let path = dir.join(view.file());
        let bytes = std::fs::metadata(&path).unwrap().len();
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(std::fs::File::open(&path).unwrap()).unwrap();
        assert_eq!((u32::from(decoder.width()), u32::from(decoder.height())), view.size());
        let mut count = 0;
        while let Some(frame) = decoder.read_next_frame().unwrap() {
            assert_eq!(frame.delay, 10, "played in real time");
            count += 1;
        }
        assert_eq!(count, frames, "{}", view.file());
        // A 20 s run has ten times the frames: under 2 MB.
        assert!(bytes * 10 < 2_000_000, "{}: {bytes} B for {SECONDS} s", view.file());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
