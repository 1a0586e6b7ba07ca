//! Synthetic trajectories for tests (until the foundation's generator is merged),
//! and the built binary.
#![allow(dead_code)]

use std::process::Command;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sonnplan::data::Dataset;

/// The `sonnplan` binary built for this test run.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sonnplan"))
}

/// Runs the binary with `args`: (success, stdout, stderr).
pub fn run(args: &[&str]) -> (bool, String, String) {
    let o = bin().args(args).output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `m` smooth 6-D trajectories of `len` samples each: straight-ish joint moves
/// between random configurations with a sinusoidal bend.
pub fn synthetic(m: usize, len: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut d = Dataset::new(6);
    for _ in 0..m {
        let a: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let b: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let bend: Vec<f64> = (0..6).map(|_| rng.random_range(-0.3..0.3)).collect();
        let mut flat = Vec::with_capacity(len * 6);
        for k in 0..len {
            let s = k as f64 / (len - 1).max(1) as f64;
            for j in 0..6 {
                flat.push(a[j] + (b[j] - a[j]) * s + bend[j] * (std::f64::consts::PI * s).sin());
            }
        }
        d.push_trajectory(&flat).unwrap();
    }
    d
}
