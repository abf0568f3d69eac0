//! The 1 -> 2 thread scaling of a parallel sweep (`analysis::sweep::run`, rayon): eight
//! independent points (the configuration chain at L = 30, b = 1, R_c = 0.5, p = 0.01,
//! alpha from 0.80 to 0.87, 20,000 steps each). Run it with each thread count and
//! compare the printed wall times (the results are identical for any thread count):
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo bench -p arching-benches --bench sweep_scaling
//! RAYON_NUM_THREADS=2 cargo bench -p arching-benches --bench sweep_scaling
//! ```

use std::time::Instant;

use arching::analysis::sweep;
use arching::{ConfigurationChain, Params, Phase};

fn main() {
    let alphas: Vec<f64> = (0..8).map(|k| 0.80 + 0.01 * f64::from(k)).collect();
    let measure = |_: u64, &alpha: &f64, seed: u64| -> arching::Result<u64> {
        let params = Params::builder()
            .with_half_width(30)
            .with_threshold(0.5)
            .with_alpha(alpha)
            .with_noise(0.01)
            .build()?;
        let mut chain = ConfigurationChain::new(params, seed)?;
        let mut sticks = 0;
        for _ in 0..20_000 {
            sticks += u64::from(chain.step()? == Phase::Stick);
        }
        Ok(sticks)
    };
    let mut best = f64::INFINITY;
    let mut result = Vec::new();
    for _ in 0..3 {
        let start = Instant::now();
        result = sweep::run(&alphas, 5, measure).expect("sweep");
        best = best.min(start.elapsed().as_secs_f64());
    }
    println!(
        "sweep of 8 points x 20,000 chain steps (L = 30): best of 3 {best:.3} s with {} \
         thread(s); sticks per point {result:?}",
        rayon::current_num_threads()
    );
}
