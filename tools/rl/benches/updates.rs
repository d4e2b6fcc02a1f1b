//! Gradient updates per second, one thread.
use std::time::Instant;

use snake_rl::{Config, ReplayBuffer, Rng, Sizes, Td3};

fn main() {
    let sizes = Sizes { observation: 51, action: 8 };
    for hidden in [[64, 64], [256, 256]] {
        let config = Config { hidden, ..Config::default() };
        let mut rng = Rng::new(1);
        let mut buffer = ReplayBuffer::new(51, 8, 10_000);
        for _ in 0..10_000 {
            let o: Vec<f32> = (0..51).map(|_| rng.symmetric()).collect();
            let a: Vec<f32> = (0..8).map(|_| rng.symmetric()).collect();
            buffer.push(&o, &a, rng.normal(), &o, false);
        }
        let td3c = match &config.algorithm {
            snake_rl::Algorithm::Td3(c) => c.clone(),
            _ => unreachable!(),
        };
        let mut td3 = Td3::new(sizes, td3c, hidden, &mut rng);
        for _ in 0..50 {
            let b = buffer.sample(256, &mut rng).unwrap();
            td3.update(&b, &config, &mut rng);
        }
        let n = 500;
        let start = Instant::now();
        for _ in 0..n {
            let b = buffer.sample(256, &mut rng).unwrap();
            td3.update(&b, &config, &mut rng);
        }
        println!("td3 {hidden:?}: {:.0} updates/s", n as f64 / start.elapsed().as_secs_f64());
    }
}
