//! Models built from presets, and checkpoints of them.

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
