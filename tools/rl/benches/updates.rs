//! Gradient updates per second of TD3 and SAC, one thread, on the snake's sizes (observation 51,
//! action 8, batch 256) at 64x64 and 256x256: `cargo bench -p snake-rl`. Compare with
//! `python tools/rl/bench/sb3_td3.py [--sac]` run in the same session.

use std::time::Instant;

use snake_rl::{Agent, Algorithm, Config, ReplayBuffer, Rng, SacConfig, Sizes, Td3Config};

const SIZES: Sizes = Sizes { observation: 51, action: 8 };
const UPDATES: u32 = 300;
const REPEATS: usize = 3;

fn updates_per_second(config: &Config) -> f64 {
    let mut rng = Rng::new(1);
    let mut buffer = ReplayBuffer::new(SIZES.observation, SIZES.action, 10_000);
    for _ in 0..10_000 {
        let o: Vec<f32> = (0..SIZES.observation).map(|_| rng.symmetric()).collect();
        let a: Vec<f32> = (0..SIZES.action).map(|_| rng.symmetric()).collect();
        buffer.push(&o, &a, rng.normal(), &o, 0.99);
    }
    let mut agent = Agent::new(config, SIZES, &mut rng);
    let update = |agent: &mut Agent, rng: &mut Rng| {
        if let Some(batch) = buffer.sample(config.batch_size, rng) {
            agent.update(&batch, config, rng);
        }
    };
    (0..20).for_each(|_| update(&mut agent, &mut rng));
    let mut rates: Vec<f64> = (0..REPEATS)
        .map(|_| {
            let start = Instant::now();
            (0..UPDATES).for_each(|_| update(&mut agent, &mut rng));
            f64::from(UPDATES) / start.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[REPEATS / 2]
}

fn main() {
    for algorithm in [Algorithm::Td3(Td3Config::default()), Algorithm::Sac(SacConfig::default())] {
        for hidden in [[64, 64], [256, 256]] {
            let config = Config { algorithm: algorithm.clone(), hidden, ..Config::default() };
            let rate = updates_per_second(&config);
            println!("snake-rl {} {}x{}: {rate:.0} updates/s", algorithm.name(), hidden[0], hidden[1]);
        }
    }
}
