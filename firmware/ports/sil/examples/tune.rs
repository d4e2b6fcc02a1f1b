//! Gain sweeps and joint traces in the loop, for looking at the plant where the firmware looks:
//!
//! ```text
//! cargo run --release -p snake-sil --example tune -- GROUND GAIT SECONDS MODULES [trace=J] [name=value ...]
//! ```
//!
//! runs the 9-module shipped policy (`GAIT` = `policy`) or the serpenoid against `GROUND` (`fast`,
//! `wheels`) with `JointConfig::robot()`, the named parameters changed (`base=default` starts from
//! `JointConfig::default()`; `surface=NAME` and `seed=S` set the robot's). It prints the distance,
//! lateral drift, energy, the yaw joints' RMS tracking error against the gait over the second
//! half, the peak joint speed and torque, the longest push without travel, and every latched
//! fault. With `trace=J` it also prints joint J's angles, speeds and torques (yaw, then pitch)
//! every millisecond as CSV, the summary then going to stderr.
use snake_joint::{JointConfig, PARAMS};
use snake_protocol::Axis;
use snake_sil::{Sil, SilConfig};
use snake_sim::{GroundModel, SurfaceChoice};

/// Torques above which a push without travel is timed: what a travel-based stuck detector must
/// wait out on a healthy robot.
const PUSH: [f32; 3] = [1.0, 2.0, 3.0];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ground = match args.first().map(String::as_str) {
        Some("wheels") => GroundModel::Wheels,
        _ => GroundModel::Fast,
    };
    let policy = args.get(1).map(String::as_str) == Some("policy");
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let modules: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(9);
    let mut cfg = if policy {
        SilConfig::with_policy(modules, std::fs::read("experiments/td3-n9-zero/policy.blob")?)
    } else {
        SilConfig::new(modules)
    };
    let (mut joint, mut trace) = (JointConfig::robot(), None);
    for kv in args.iter().skip(4) {
        let (k, v) = kv.split_once('=').ok_or(format!("{kv}: expected name=value"))?;
        match k {
            "base" => joint = JointConfig::default(),
            "trace" => trace = Some(v.parse::<usize>()?.checked_sub(1).ok_or("trace=J: J from 1")?),
            "surface" => cfg.spec.surface = SurfaceChoice::Named(v.into()),
            "seed" => cfg.spec.seed = v.parse()?,
            _ => {
                let info = PARAMS.iter().find(|p| p.name == k).ok_or(format!("no parameter {k}"))?;
                joint.set(info.id, v.parse()?).map_err(|e| format!("{k}: {e:?}"))?;
            }
        }
    }
    joint.watchdog_s = cfg.joint.watchdog_s;
    cfg.joint = joint;
    cfg.spec.ground = ground;
    let gait = cfg.gait;
    let mut sil = Sil::new(cfg)?;
    let dt = f64::from(sil.sim().dt());
    let start = sil.sim().centre_of_mass();
    let (mut sq, mut count) = (0.0f64, 0u64);
    // Per yaw joint and torque: the angle where the present push without travel began, its length.
    let mut still = vec![[(0.0f32, 0.0f64); PUSH.len()]; modules - 1];
    let mut longest = [0.0f64; PUSH.len()];
    for k in 0..(seconds / dt).round() as u64 {
        sil.step()?;
        let t = sil.sim().time();
        for (j, pushes) in still.iter_mut().enumerate() {
            let (angle, speed) = sil.sim().joint_state(j);
            let torque = sil.sim().applied().get(j).copied().unwrap_or_default();
            for ((from, held), (limit, most)) in pushes.iter_mut().zip(PUSH.iter().zip(&mut longest)) {
                if torque[0].abs() > *limit && (angle[0] - *from).abs() < 0.5f32.to_radians() {
                    *held += dt;
                    *most = most.max(*held);
                } else {
                    (*from, *held) = (angle[0], 0.0);
                }
            }
            if trace == Some(j) {
                println!(
                    "{t:.3},{:.5},{:.4},{:.4},{:.5},{:.4},{:.4}",
                    angle[0], speed[0], torque[0], angle[1], speed[1], torque[1]
                );
            }
            if !policy && t > seconds / 2.0 && k % 10 == 0 {
                sq += f64::from((gait.reference(j, t).0 - angle[0]).powi(2));
                count += 1;
            }
        }
    }
    let s = sil.sim();
    let moved = s.centre_of_mass() - start;
    let stats = sil.stats();
    let mut summary = format!(
        "distance {:.3} m, drift {:.3} m, energy {:.1} J, rms error {:.2} deg, max speed {:.1} deg/s, \
         max torque {:.2} N m, longest push without 0.5 deg of travel {:.0}/{:.0}/{:.0} ms above 1/2/3 N m",
        moved.x,
        s.centre_of_mass().y,
        s.energy(),
        (sq / count.max(1) as f64).sqrt().to_degrees(),
        stats.max_speed.to_degrees(),
        stats.max_torque,
        longest[0] * 1e3,
        longest[1] * 1e3,
        longest[2] * 1e3,
    );
    for n in sil.nodes() {
        for axis in [Axis::Yaw, Axis::Pitch] {
            let f = n.joint(axis).faults();
            if !f.is_empty() {
                summary += &format!(" | m{} {axis:?} {:?}", n.id().get(), f.iter().collect::<Vec<_>>());
            }
        }
    }
    if trace.is_some() {
        eprintln!("{summary}");
    } else {
        println!("{summary}");
    }
    Ok(())
}
