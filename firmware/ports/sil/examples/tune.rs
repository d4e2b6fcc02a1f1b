//! Gain sweeps and joint traces in the loop, for looking at the plant where the firmware looks:
//!
//! ```text
//! cargo run --release -p snake-sil --example tune -- GROUND GAIT SECONDS MODULES [trace=J] [name=value ...]
//! ```
//!
//! runs the 9-module shipped policy (`GAIT` = `policy`) or the serpenoid against `GROUND` (`fast`,
//! `wheels`) with `JointConfig::robot()` and the named parameters changed. Besides the joint's
//! parameters it takes:
//! - `base=default`: start from `JointConfig::default()`;
//! - `surface=NAME`, `seed=S`, `armature=J`: the robot's;
//! - `stuck=M:DEG[:TOL]`, `unpowered=M`: lock module M's yaw joint at DEG (within TOL deg, 0.02
//!   by default), or cut its motor;
//! - `blob=FILE`: another policy;
//! - `course=straight|arc:R`: the path the steered serpenoid follows;
//! - `steer=off`, `steer_gain`, `steer_lookahead`, `steer_max`, `steer_arc_max`, `steer_filter`, `steer_curve`:
//!   the serpenoid's steering.
//!
//! It prints the distance, the lateral drift (and the widest off the path, and when), the energy, the yaw joints' RMS
//! tracking error against the gait over the second half (the steering's offset counts as error:
//! `steer=off` for the gait's own tracking), the peak joint speed and torque, the longest push
//! without travel, and every latched fault with the time it latched. With `trace=J` it also prints
//! joint J's angles, speeds and torques (yaw, then pitch) and its yaw reference's angle and speed every
//! millisecond as CSV, the summary then
//! going to stderr.
use snake_brain::Path;
use snake_joint::{JointConfig, PARAMS};
use snake_protocol::Axis;
use snake_sil::{Sil, SilConfig};
use snake_sim::{FaultSpec, GroundModel, SurfaceChoice};

/// Travels, deg, below which a push above 2 N m (a third of the torque limit) is timed: what a
/// travel-based stuck detector must wait out on a healthy robot.
const TRAVEL: [f32; 4] = [0.05, 0.1, 0.2, 0.5];
const PUSH: f32 = 2.0;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ground = match args.first().map(String::as_str) {
        Some("wheels") => GroundModel::Wheels,
        _ => GroundModel::Fast,
    };
    let policy = args.get(1).map(String::as_str) == Some("policy");
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let modules: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(9);
    let blob =
        args.iter().find_map(|a| a.strip_prefix("blob=")).unwrap_or("experiments/td3-n9-zero/policy.blob");
    let mut cfg =
        if policy { SilConfig::with_policy(modules, std::fs::read(blob)?) } else { SilConfig::new(modules) };
    let (mut joint, mut trace) = (JointConfig::robot(), None);
    for kv in args.iter().skip(4) {
        let (k, v) = kv.split_once('=').ok_or(format!("{kv}: expected name=value"))?;
        match k {
            "blob" => {}
            "stuck" => {
                let mut parts = v.split(':');
                let (m, a) = (parts.next(), parts.next().ok_or("stuck=M:DEG[:TOL]")?);
                cfg.spec.faults.push(FaultSpec::Stuck {
                    module: m.ok_or("stuck=M:DEG[:TOL]")?.parse()?,
                    axis: Axis::Yaw,
                    angle_deg: a.parse()?,
                    tolerance_deg: parts.next().map_or(Ok(0.02), str::parse)?,
                });
            }
            "unpowered" => cfg.spec.faults.push(FaultSpec::Unpowered { module: v.parse()?, axis: Axis::Yaw }),
            "steer" if v == "off" => cfg.steering = None,
            "course" => cfg.steering.get_or_insert_with(Default::default).path = v.parse()?,
            "steer_gain" | "steer_lookahead" | "steer_max" | "steer_arc_max" | "steer_filter"
            | "steer_curve" => {
                let s = cfg.steering.get_or_insert_with(Default::default);
                let field = match k {
                    "steer_gain" => &mut s.gain,
                    "steer_lookahead" => &mut s.lookahead,
                    "steer_max" => &mut s.max_offset,
                    "steer_arc_max" => &mut s.max_arc_offset,
                    "steer_curve" => &mut s.curve_offset,
                    _ => &mut s.filter_s,
                };
                *field = v.parse()?;
            }
            "base" => joint = JointConfig::default(),
            "trace" => trace = Some(v.parse::<usize>()?.checked_sub(1).ok_or("trace=J: J from 1")?),
            "surface" => cfg.spec.surface = SurfaceChoice::Named(v.into()),
            "seed" => cfg.spec.seed = v.parse()?,
            "armature" => cfg.spec.armature = v.parse()?,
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
    let cfg_path = cfg.steering.map_or(Path::Line, |s| s.path);
    let mut sil = Sil::new(cfg)?;
    let dt = f64::from(sil.sim().dt());
    let start = sil.sim().centre_of_mass();
    let (mut sq, mut count) = (0.0f64, 0u64);
    // Per yaw joint and torque: the angle where the present push without travel began, its length.
    let mut still = vec![[(0.0f32, 0.0f64); TRAVEL.len()]; modules - 1];
    let mut longest = [0.0f64; TRAVEL.len()];
    let mut latched = vec![[None; 2]; modules];
    let (mut widest, mut widest_at) = (0.0f32, 0.0f64);
    for k in 0..(seconds / dt).round() as u64 {
        sil.step()?;
        let t = sil.sim().time();
        let p = sil.sim().centre_of_mass() - start;
        let off = cfg_path.track(p.x, p.y).0.abs();
        if off > widest {
            (widest, widest_at) = (off, t);
        }
        for (n, at) in sil.nodes().zip(&mut latched) {
            for (axis, at) in [Axis::Yaw, Axis::Pitch].into_iter().zip(at) {
                if at.is_none() && !n.joint(axis).faults().is_empty() {
                    *at = Some(t);
                }
            }
        }
        for (j, pushes) in still.iter_mut().enumerate() {
            let (angle, speed) = sil.sim().joint_state(j);
            let torque = sil.sim().applied().get(j).copied().unwrap_or_default();
            for ((from, held), (travel, most)) in pushes.iter_mut().zip(TRAVEL.iter().zip(&mut longest)) {
                if (angle[0] - *from).abs() < travel.to_radians() {
                    if torque[0].abs() > PUSH {
                        *held += dt;
                    }
                    *most = most.max(*held);
                } else {
                    (*from, *held) = (angle[0], 0.0);
                }
            }
            if trace == Some(j) {
                let r =
                    sil.nodes().nth(j).map(|n| n.joint(Axis::Yaw).shaper().reference()).unwrap_or_default();
                println!(
                    "{t:.3},{:.5},{:.4},{:.4},{:.5},{:.4},{:.4},{:.5},{:.4}",
                    angle[0], speed[0], torque[0], angle[1], speed[1], torque[1], r.position, r.speed
                );
            }
            if !policy && t > seconds / 2.0 && k % 10 == 0 {
                sq += f64::from((gait.angle(j, t as f32) - angle[0]).powi(2));
                count += 1;
            }
        }
    }
    let s = sil.sim();
    let moved = s.centre_of_mass() - start;
    let stats = sil.stats();
    let mut summary = format!(
        "distance {:.3} m, drift {:.3} m (widest {:.3} m at {:.1} s), energy {:.1} J, rms error {:.2} deg, max speed {:.1} deg/s, \
         max torque {:.2} N m, longest push above 2 N m without 0.05/0.1/0.2/0.5 deg of travel \
         {:.0}/{:.0}/{:.0}/{:.0} ms",
        moved.x,
        s.centre_of_mass().y,
        widest,
        widest_at,
        s.energy(),
        (sq / count.max(1) as f64).sqrt().to_degrees(),
        stats.max_speed.to_degrees(),
        stats.max_torque,
        longest[0] * 1e3,
        longest[1] * 1e3,
        longest[2] * 1e3,
        longest[3] * 1e3,
    );
    for (n, at) in sil.nodes().zip(&latched) {
        for (axis, at) in [Axis::Yaw, Axis::Pitch].into_iter().zip(at) {
            let f = n.joint(axis).faults();
            if let Some(t) = at {
                summary +=
                    &format!(" | m{} {axis:?} {:?} at {t:.3} s", n.id().get(), f.iter().collect::<Vec<_>>());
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
