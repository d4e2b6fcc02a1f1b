//! The RL environment against what physics and the thesis say it must do.

use snake_env::{Course, End, EnvConfig, RandomFaults, RandomSurface, SnakeEnv};
use snake_policy::residual::Base;
use snake_sim::FaultSpec;
use snake_sim::gait::Serpenoid;

fn config(modules: usize) -> EnvConfig {
    let mut c = EnvConfig { randomise: 0.0, ..EnvConfig::default() };
    c.robot.modules = modules;
    c
}

/// The serpenoid gait through a PD, as actions: a known crawler to check the environment with. The PD
/// runs at the 50 Hz control rate, so its gains are far below the 1 kHz built-in PD's (at those it
/// rings at 25 Hz).
const KP: f32 = 10.0;
const KD: f32 = 0.05;

fn gait_action(env: &SnakeEnv, gait: &Serpenoid, t: f64) -> Vec<f32> {
    (0..env.layout().action_len())
        .map(|j| {
            let (angle, speed) = env.sim().joint_state(j);
            let (target, target_speed) = gait.reference(j, t as f32);
            (KP * (target - angle[0]) + KD * (target_speed - speed[0])) / 6.5
        })
        .collect()
}

fn run(env: &mut SnakeEnv, mut policy: impl FnMut(&SnakeEnv, f64) -> Vec<f32>) -> Vec<f32> {
    let mut rewards = Vec::new();
    loop {
        let t = env.episode().seconds;
        let action = policy(env, t);
        let step = env.step(&action);
        assert_eq!(step.observation.len(), 6 * env.layout().modules() as usize - 3);
        assert!(step.observation.iter().all(|v| v.is_finite() && v.abs() <= 1.0));
        assert!((f64::from(step.reward) - step.terms.total()).abs() < 1e-3);
        rewards.push(step.reward);
        if step.end.is_some() {
            return rewards;
        }
    }
}

#[test]
fn without_torque_the_robot_stays_put_and_the_episode_ends_for_slowness() {
    let mut env = SnakeEnv::new(config(5)).unwrap();
    run(&mut env, |env, _| vec![0.0; env.layout().action_len()]);
    let e = env.episode();
    assert_eq!(e.end, Some(End::TooSlow));
    assert!((e.seconds - 2.5).abs() < 0.03, "{}", e.seconds);
    assert!(e.distance.abs() < 1e-3, "{}", e.distance);
    assert_eq!(e.terms.torque, 0.0);
}

/// Where the plain environment stands still, a residual actor's base crawls by itself: the zero
/// action is the steered serpenoid, its torques the ones the actor is charged for.
#[test]
fn with_a_residual_base_the_zero_action_crawls() {
    let config = EnvConfig { residual: Some(Base::SERPENOID), max_seconds: 8.0, ..config(9) };
    let mut env = SnakeEnv::new(config).unwrap();
    run(&mut env, |env, _| vec![0.0; env.layout().action_len()]);
    let e = env.episode();
    assert_eq!(e.end, Some(End::TimeLimit));
    assert!(e.forward_speed > 0.3, "{}", e.forward_speed);
    assert!(e.terms.torque < 0.0, "the base's torque is charged");
}

#[test]
fn the_serpenoid_gait_crawls_the_whole_episode_and_is_rewarded_for_it() {
    let gait = Serpenoid { frequency_hz: 0.5, ..Serpenoid::default() };
    let mut c = config(9);
    c.max_seconds = 10.0;
    let mut env = SnakeEnv::new(c).unwrap();
    run(&mut env, |env, t| gait_action(env, &gait, t));
    let e = env.episode().clone();
    println!("{e:#?}");
    assert_eq!(e.end, Some(End::TimeLimit), "{e:?}");
    assert!(e.forward_speed > 0.1, "{e:?}");
    assert!(e.terms.velocity > 0.0 && e.terms.crossings > 0.0 && e.terms.torque < 0.0);
    assert!(e.terms.order == 0.0, "the modules keep their order");
    assert!((e.terms.duration - 5.0).abs() < 0.01, "a full episode earns w_D: {}", e.terms.duration);
    assert!(e.cost_of_transport.is_some_and(f64::is_finite) && e.energy > 0.0);
}

/// `snake train` trains on a 2 ms physics step (docs/training.md, Throughput); the robot runs and
/// is evaluated on 1 ms. The serpenoid crawls alike on both, within the bars the two ground models
/// are held to (5 % distance, 15 % energy).
#[test]
fn the_training_physics_step_crawls_as_the_fine_one() {
    let gait = Serpenoid { frequency_hz: 0.5, ..Serpenoid::default() };
    let episode = |dt: f32| {
        let mut c = config(9);
        c.max_seconds = 10.0;
        c.robot.dt = dt;
        let mut env = SnakeEnv::new(c).unwrap();
        run(&mut env, |env, t| gait_action(env, &gait, t));
        env.episode().clone()
    };
    let (fine, coarse) = (episode(0.001), episode(0.002));
    println!(
        "1 ms: {:.3} m, {:.1} J; 2 ms: {:.3} m, {:.1} J",
        fine.distance, fine.energy, coarse.distance, coarse.energy
    );
    assert_eq!(coarse.end, Some(End::TimeLimit));
    assert!((coarse.distance / fine.distance - 1.0).abs() < 0.05, "{coarse:?} against {fine:?}");
    assert!((coarse.energy / fine.energy - 1.0).abs() < 0.15, "{coarse:?} against {fine:?}");
}

#[test]
fn the_same_seed_gives_the_same_episode() {
    let episode = |seed| {
        let mut c = config(5);
        c.randomise = 1.0;
        c.max_seconds = 1.0;
        let mut env = SnakeEnv::new(c).unwrap();
        let first = env.reset(seed).unwrap();
        let rewards = run(&mut env, |env, t| {
            (0..env.layout().action_len()).map(|j| (t as f32 * 3.0 + j as f32).sin()).collect()
        });
        (first, rewards)
    };
    assert_eq!(episode(7), episode(7));
    assert_ne!(episode(7).0, episode(8).0);
}

#[test]
fn randomised_initial_states_stay_within_the_thesis_intervals() {
    let mut c = config(7);
    c.randomise = 1.0;
    let mut env = SnakeEnv::new(c).unwrap();
    for seed in 0..5 {
        env.reset(seed).unwrap();
        let mut any = false;
        for j in 0..6 {
            let (angle, _) = env.sim().joint_state(j);
            assert!(angle[0].abs() <= 15f32.to_radians() + 1e-4, "{}", angle[0].to_degrees());
            any |= angle[0].abs() > 1f32.to_radians();
        }
        assert!(any);
        assert!(env.episode().randomised);
    }
}

#[test]
fn random_faults_are_drawn_per_episode_from_its_seed_and_act_on_the_plant() {
    let mut c = config(7);
    c.random_faults = Some(RandomFaults { max_faults: 2, stuck_share: 1.0, ..RandomFaults::default() });
    c.randomise = 1.0;
    let mut env = SnakeEnv::new(c.clone()).unwrap();
    let mut sets = Vec::new();
    for seed in 0..8 {
        env.reset(seed).unwrap();
        let drawn = env.episode().faults.clone();
        // What the episode reports is what the plant has, and only for this episode.
        assert_eq!(env.sim().spec().faults, drawn);
        // A stuck joint starts at its stuck angle, not at a randomised one, and stays there.
        let zero = vec![0.0; env.layout().action_len()];
        for _ in 0..10 {
            env.step(&zero);
        }
        for f in &drawn {
            let FaultSpec::Stuck { module, angle_deg, tolerance_deg, .. } = *f else { panic!("{f:?}") };
            let angle = env.sim().joint_state(module - 1).0[0].to_degrees();
            assert!((angle - angle_deg).abs() <= tolerance_deg + 0.05, "{f}: at {angle} deg");
        }
        sets.push(drawn);
    }
    assert!(sets.iter().any(Vec::is_empty) && sets.iter().any(|s| s.len() == 2), "{sets:?}");
    // The same seed, the same faults, in another environment too.
    let mut other = SnakeEnv::new(c).unwrap();
    other.reset(5).unwrap();
    assert_eq!(other.episode().faults, sets[5]);
}

#[test]
fn a_lost_node_is_limp_and_observed_as_the_brain_observes_a_passive_link() {
    // Module 3's node lost: both its joints unpowered, and its yaw angle, speed and previous torque
    // read 0 whatever the joint does, as the brain feeds a policy for a passive link.
    let mut c = config(7);
    c.randomise = 1.0;
    c.robot.faults = snake_env::lost_node(3);
    let mut env = SnakeEnv::new(c).unwrap();
    let obs = env.reset(4).unwrap();
    let (joints, modules) = (env.layout().action_len(), env.layout().modules() as usize);
    // The yaw angles, speeds and previous torques of joint 3 (index 2) in the 6N-3 layout.
    let of_joint_3 = [3 * modules + 2, 3 * modules + joints + 2, 3 * modules + 2 * joints + 2];
    assert!(of_joint_3.iter().all(|&i| obs[i] == 0.0), "{obs:?}");
    let mut moved = 0.0f32;
    for _ in 0..50 {
        let step = env.step(&vec![0.8; joints]);
        assert!(of_joint_3.iter().all(|&i| step.observation[i] == 0.0));
        // Its neighbours, commanded, are observed.
        assert_ne!(step.observation[3 * modules + 2 * joints + 1], 0.0);
        moved = moved.max(env.sim().joint_state(2).0[0].abs());
    }
    // Unpowered, it is swung by its neighbours, not held.
    assert!(moved > 0.01, "joint 3 moved {moved} rad");
}

#[test]
fn random_surfaces_are_drawn_per_episode_from_its_seed_and_the_plant_stands_on_them() {
    let mut c = config(5);
    c.random_surface = Some(RandomSurface::default());
    let mut env = SnakeEnv::new(c.clone()).unwrap();
    let mut drawn = Vec::new();
    for seed in 0..6 {
        env.reset(seed).unwrap();
        let surface = env.episode().surface.expect("a drawn surface");
        assert_eq!(*env.sim().surface(), surface);
        drawn.push(surface);
    }
    assert!(drawn.windows(2).all(|w| w[0] != w[1]), "{drawn:?}");
    let mut other = SnakeEnv::new(c).unwrap();
    other.reset(3).unwrap();
    assert_eq!(other.episode().surface, Some(drawn[3]));
    // Without a draw the episode reports none, and the robot's own surface stays.
    let mut plain = SnakeEnv::new(config(5)).unwrap();
    plain.reset(3).unwrap();
    assert_eq!(plain.episode().surface, None);
    assert_eq!(*plain.sim().surface(), snake_sim::Surface::TRAINING);
}

/// The draw reaches the contact model, not only the report: on ice (μ 0.05) the serpenoid makes no
/// headway. Above μ 0.5 the grip hardly matters to it: driven gently (the PD of `gait_action`) it
/// made 0.341 m/s at μ 0.5 and 0.356 at 6; at the torque limit 0.556 and 0.588. The wheels roll
/// without skidding sideways, and the crawl is kinematic.
#[test]
fn on_a_drawn_ice_the_serpenoid_makes_no_headway() {
    let speed = |mu: f32| {
        let mut c = config(5);
        c.random_surface =
            Some(RandomSurface { mu_dynamic: [mu, mu], stiffness: [1e4, 1e4], damping: [40.0, 40.0] });
        c.max_seconds = 8.0;
        let mut env = SnakeEnv::new(c).unwrap();
        let gait = Serpenoid { frequency_hz: 1.0, ..Serpenoid::default() };
        run(&mut env, |env, t| gait_action(env, &gait, t).iter().map(|a| a.signum()).collect());
        env.episode().forward_speed
    };
    let (slippery, grippy) = (speed(0.05), speed(6.0));
    println!("bang-bang serpenoid at mu 0.05: {slippery:.3} m/s, at mu 6: {grippy:.3} m/s");
    assert!(slippery < 0.1 * grippy, "mu 0.05 {slippery:.3} m/s, mu 6 {grippy:.3} m/s");
}

/// On the thesis's stiff slippery set (unseen-2, 4e4 N/m) the whole body skips off the ground for a
/// millisecond or two as a hard-driven gait swings it: wheels 0.1 mm up at most, every module at
/// once. Sampled at one physics step that read as lost contact and ended most episodes of the
/// shipped 7-module policies within half a second. Contact counts over the period's steps.
#[test]
fn a_skip_of_a_few_milliseconds_on_a_stiff_ground_is_not_lost_contact() {
    let mut c = config(7);
    c.robot.surface = snake_sim::SurfaceChoice::Named("unseen-2".into());
    c.max_seconds = 6.0;
    c.randomise = 1.0;
    let (mut skips, mut ends) = (0, Vec::new());
    let mut highest = 0.0f32;
    let rest = SnakeEnv::new(c.clone()).unwrap().sim().modules()[0].position.z;
    for seed in 0..4 {
        let mut env = SnakeEnv::new(c.clone()).unwrap();
        env.reset(seed).unwrap();
        let gait = Serpenoid { frequency_hz: 1.0, ..Serpenoid::default() };
        // A bang-bang serpenoid at the torque limit: the hardest a policy drives the joints.
        loop {
            let t = env.episode().seconds;
            let action: Vec<f32> = gait_action(&env, &gait, t).iter().map(|a| a.signum()).collect();
            let step = env.step(&action);
            let airborne = env.sim().contacts().iter().filter(|c| !**c).count();
            skips += usize::from(airborne == 7);
            highest = env.sim().modules().iter().fold(highest, |h, m| h.max(m.position.z));
            if let Some(end) = step.end {
                ends.push(end);
                break;
            }
        }
    }
    println!(
        "{skips} periods ended with every wheel off the ground, the axes at most {:.2} mm above rest; episodes ended {ends:?}",
        (highest - rest) * 1e3
    );
    assert!(skips > 0, "the gait never skipped: the test shows nothing");
    assert!(highest - rest < 1e-3, "a module rose {:.2} mm: a lift, not a skip", (highest - rest) * 1e3);
    assert!(!ends.contains(&End::LostContact), "{ends:?}");
}

#[test]
fn on_an_arc_the_lateral_position_is_measured_from_the_curve() {
    // A positive offset turns the robot right (clockwise seen from above).
    let gait = Serpenoid { frequency_hz: 0.5, offset_deg: 6.0, amplitude_deg: 25.0, ..Serpenoid::default() };
    let episode = |radius_m| {
        let mut c = config(7);
        c.max_seconds = 6.0;
        c.course = Course::Arc { radius_m };
        let mut env = SnakeEnv::new(c).unwrap();
        run(&mut env, |env, t| gait_action(env, &gait, t));
        env.episode().clone()
    };
    let (right, left) = (episode(-1.5), episode(1.5));
    assert!(right.distance > 1.5 && right.lateral_rms < 0.2 && right.terms.order == 0.0, "{right:?}");
    // The same motion, measured from the arc it does not follow.
    assert!(
        left.lateral_rms > 2.0 * right.lateral_rms && left.terms.undulation < right.terms.undulation,
        "{left:?}"
    );
    assert!(SnakeEnv::new(EnvConfig { control_hz: 33.0, ..EnvConfig::default() }).is_err());
}
