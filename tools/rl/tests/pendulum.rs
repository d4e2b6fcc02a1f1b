//! The algorithms against Pendulum-v1's published results, and the trainer's reproducibility.

use std::time::Instant;

use snake_rl::{
    Algorithm, Config, Control, Env, EpisodeEnd, NoiseConfig, Observer, Pendulum, PendulumEpisode, SacConfig,
    Step, Td3Config, Trainer,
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

/// One-step returns and an update per transition (the thesis), and `snake train`'s 3-step returns
/// at one update per 3 transitions, where the updates overlap the stepping.
#[test]
fn same_seed_same_run_whatever_the_threads() {
    for algorithm in [Algorithm::Td3(Td3Config::default()), Algorithm::Sac(SacConfig::default())] {
        for (n_step, train_freq) in [(1, 1), (3, 3)] {
            let config = Config { n_step, train_freq, ..short(algorithm.clone()) };
            let (a, ra) = train(config.clone(), 3, 900, 1);
            let (b, rb) = train(config.clone(), 3, 900, 2);
            assert_eq!(ra, rb);
            assert_eq!(a.agent, b.agent);
            assert!(a.agent.updates() > 0);
            let (c, _) = train(Config { seed: 12, ..config }, 3, 900, 2);
            assert_ne!(a.agent, c.agent);
        }
    }
}

/// Pendulum with half the torque: not the environment the checkpoint was taken on.
#[derive(Clone, Debug, Default)]
struct Weaker(Pendulum);

impl Env for Weaker {
    type Episode = PendulumEpisode;
    fn observation_len(&self) -> usize {
        self.0.observation_len()
    }
    fn action_len(&self) -> usize {
        self.0.action_len()
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.0.reset(seed)
    }
    fn step(&mut self, action: &[f32]) -> Step {
        self.0.step(&action.iter().map(|a| a * 0.5).collect::<Vec<_>>())
    }
    fn episode(&self) -> PendulumEpisode {
        self.0.episode()
    }
}

/// A run checkpointed mid-episode and resumed in a new trainer is the uninterrupted run, bit for
/// bit: networks, optimisers, buffer, streams and every environment's state.
#[test]
fn a_resumed_run_is_the_uninterrupted_run_and_garbage_is_refused() {
    for algorithm in [Algorithm::Td3(Td3Config::default()), Algorithm::Sac(SacConfig::default())] {
        let config = Config { n_step: 3, train_freq: 2, ..short(algorithm) };
        let (mut whole, _) = train(config.clone(), 2, 650, 2);
        let bytes = whole.checkpoint().unwrap_or_else(|e| panic!("{e}"));
        let envs = || vec![Pendulum::default(); 2];
        let resume = || Trainer::resume(&bytes, envs()).unwrap_or_else(|e| panic!("{e}"));
        let mut resumed = resume();
        assert_eq!(resumed.agent, whole.agent);
        assert_eq!((resumed.steps, resumed.episodes), (whole.steps, whole.episodes));
        assert_eq!(resumed.slots, whole.slots);
        let before = whole.agent.clone();
        let (mut tail, mut resumed_tail) = (Returns::default(), Returns::default());
        whole.run(500, &mut tail);
        resumed.run(500, &mut resumed_tail);
        assert_eq!(resumed.agent, whole.agent, "the resumed run trains as the uninterrupted one");
        assert_eq!((&resumed.slots, &resumed.buffer), (&whole.slots, &whole.buffer));
        assert_eq!(resumed_tail.0, tail.0);
        assert_ne!(whole.agent, before, "and it trains");

        assert!(Trainer::resume(&bytes, vec![Pendulum::default(); 3]).is_err());
        assert!(matches!(
            Trainer::resume(&bytes, vec![Weaker::default(); 2]),
            Err(snake_rl::CheckpointError::Replay { env: 0 })
        ));
        assert!(Trainer::resume(&bytes[..bytes.len() / 2], envs()).is_err());
        assert!(Trainer::resume(b"not a checkpoint", envs()).is_err());
        for (from, to) in [(&b"checkpoint 2"[..], &b"checkpoint 9"[..]), (b"update_credit", b"update_crediX")]
        {
            let at =
                bytes.windows(from.len()).position(|w| w == from).unwrap_or_else(|| panic!("no {from:?}"));
            let mut tampered = bytes.clone();
            tampered[at..at + to.len()].copy_from_slice(to);
            assert!(Trainer::resume(&tampered, envs()).is_err());
        }
    }
}
