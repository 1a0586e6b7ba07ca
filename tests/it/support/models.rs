//! Training data, models built from presets, and checkpoints of them
//! (also used by `benches/training.rs`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sonnplan::data::Dataset;
use sonnplan::sonn::checkpoint::{AnyModel, Checkpoint};
use sonnplan::sonn::preset::Preset;
use sonnplan::sonn::trainer::{train, TrainConfig, TrainOptions};
use sonnplan::sonn::Init;

/// `p`'s model initialised on `data` for `runs` passes over it (0: no
/// schedule length) with the preset's seed.
pub fn build_model(data: &Dataset, p: &Preset, runs: u32) -> AnyModel {
    let init = Init {
        data,
        total_steps: runs as u64 * data.n_samples() as u64,
        seed: p.train.seed,
    };
    AnyModel::build(p.model.kind, &p.params, &init).unwrap()
}

/// A checkpoint of `model` trained on `data` (default training config).
pub fn checkpoint(data: &Dataset, model: AnyModel) -> Checkpoint {
    Checkpoint {
        kind: model.kind(),
        data_digest: data.digest(),
        dof: data.dof(),
        train: TrainConfig::default(),
        model,
    }
}

/// `p`'s model ([`build_model`] for `runs` passes) trained on `data` (2
/// passes) straight to `steps`; and the same trained to `half` steps, saved
/// as a checkpoint, loaded back and trained on to `steps`: (straight, resumed).
pub fn straight_and_resumed(
    data: &Dataset,
    p: &Preset,
    runs: u32,
    half: u64,
    steps: u64,
) -> (AnyModel, AnyModel) {
    let opts = |s| TrainOptions {
        stop_at: Some(s),
        progress: false,
    };
    let mut straight = build_model(data, p, runs);
    train(straight.model_mut(), data, 2, &opts(steps)).unwrap();
    let mut first = build_model(data, p, runs);
    train(first.model_mut(), data, 2, &opts(half)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.ckpt");
    checkpoint(data, first).save(&path).unwrap();
    let mut resumed = Checkpoint::load(&path, Some(p.model.kind)).unwrap().model;
    train(resumed.model_mut(), data, 2, &opts(steps)).unwrap();
    (straight, resumed)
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
