//! The algorithms against Pendulum-v1's published results, and the trainer's reproducibility.

use std::time::Instant;

use snake_rl::{
    Algorithm, Config, Control, EpisodeEnd, NoiseConfig, Observer, Pendulum, PendulumEpisode, SacConfig,
    Td3Config, Trainer,
};

/// Keeps every episode's return.
#[derive(Default)]
struct Returns(Vec<f32>);

impl Observer<PendulumEpisode> for Returns {
    fn episode(&mut self, end: EpisodeEnd<PendulumEpisode>) -> Control {
        self.0.push(end.episode_return);
        Control::Continue
    }
}

fn last_ten(returns: &[f32]) -> f32 {
    let tail = &returns[returns.len().saturating_sub(10)..];
    tail.iter().sum::<f32>() / tail.len().max(1) as f32
}

/// RL Baselines3 Zoo's Pendulum-v1 settings (gamma 0.98, 20,000 steps), at our 64x64 size and
/// with 1,000 warm-up steps.
fn pendulum_config(algorithm: Algorithm) -> Config {
    Config { algorithm, gamma: 0.98, learning_starts: 1000, seed: 3, ..Config::default() }
}

fn train(config: Config, envs: usize, steps: u64, threads: usize) -> (Trainer<Pendulum>, Vec<f32>) {
    let mut trainer = Trainer::new(config, vec![Pendulum::default(); envs]).unwrap_or_else(|e| panic!("{e}"));
    trainer.set_threads(threads);
    let mut returns = Returns::default();
    trainer.run(steps, &mut returns);
    (trainer, returns.0)
}

fn learns(algorithm: Algorithm) {
    let name = algorithm.name();
    let start = Instant::now();
    let (_, returns) = train(pendulum_config(algorithm), 1, 20_000, 1);
    let score = last_ten(&returns);
    println!(
        "{name}: last 10 episodes {score:.1} after 20,000 steps, {:.1} s",
        start.elapsed().as_secs_f32()
    );
    assert!(score > -200.0, "{name}: {score} over the last 10 of {returns:?}");
}

#[test]
fn td3_swings_the_pendulum_up() {
    let exploration = NoiseConfig::Gaussian { sigma: 0.1 };
    learns(Algorithm::Td3(Td3Config { exploration, ..Td3Config::default() }));
}

#[test]
fn sac_swings_the_pendulum_up() {
    learns(Algorithm::Sac(SacConfig { learning_rate: 1e-3, ..SacConfig::default() }));
}

fn short(algorithm: Algorithm) -> Config {
    Config { algorithm, learning_starts: 200, batch_size: 64, seed: 11, ..Config::default() }
}

#[test]
fn same_seed_same_run_whatever_the_threads() {
    for algorithm in [Algorithm::Td3(Td3Config::default()), Algorithm::Sac(SacConfig::default())] {
        let (a, ra) = train(short(algorithm.clone()), 3, 900, 1);
        let (b, rb) = train(short(algorithm.clone()), 3, 900, 2);
        assert_eq!(ra, rb);
        assert_eq!(a.agent, b.agent);
        let (c, _) = train(Config { seed: 12, ..short(algorithm) }, 3, 900, 2);
        assert_ne!(a.agent, c.agent);
    }
}

#[test]
fn checkpoints_resume_the_agent_and_reject_garbage() {
    for algorithm in [Algorithm::Td3(Td3Config::default()), Algorithm::Sac(SacConfig::default())] {
        let (trainer, _) = train(short(algorithm), 2, 600, 2);
        let bytes = trainer.checkpoint().unwrap_or_else(|e| panic!("{e}"));
        let envs = || vec![Pendulum::default(); 2];
        let resume = || Trainer::resume(&bytes, envs()).unwrap_or_else(|e| panic!("{e}"));
        let (mut a, mut b) = (resume(), resume());
        assert_eq!(a.agent, trainer.agent);
        assert_eq!((a.steps, a.episodes, &a.config), (trainer.steps, trainer.episodes, &trainer.config));
        a.run(400, &mut ());
        b.run(400, &mut ());
        assert_eq!(a.agent, b.agent, "a resumed run is reproducible");
        assert_ne!(a.agent, trainer.agent, "and it trains");

        assert!(Trainer::resume(&bytes, vec![Pendulum::default(); 3]).is_err());
        assert!(Trainer::resume(&bytes[..bytes.len() / 2], envs()).is_err());
        assert!(Trainer::resume(b"not a checkpoint", envs()).is_err());
        for (from, to) in [(&b"checkpoint 1"[..], &b"checkpoint 9"[..]), (b"update_credit", b"update_crediX")]
        {
            let at =
                bytes.windows(from.len()).position(|w| w == from).unwrap_or_else(|| panic!("no {from:?}"));
            let mut tampered = bytes.clone();
            tampered[at..at + to.len()].copy_from_slice(to);
            assert!(Trainer::resume(&tampered, envs()).is_err());
        }
    }
}
