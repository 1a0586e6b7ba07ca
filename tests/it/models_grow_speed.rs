//! Training time of the paper runs on a synthetic set of the paper's size
//! (1,230 trajectories × 41 samples, R = 4). Ignored by default; run with
//! `cargo test --release --test it models_grow_speed:: -- --ignored --nocapture`.
//! Set `SONN_SPEED_DATA=file.csv` to use a real data set instead.

use crate::support;
use std::time::Instant;

use sonnplan::sonn::checkpoint::AnyModel;
use sonnplan::sonn::preset::Preset;
use sonnplan::sonn::trainer::{train, TrainOptions};
use sonnplan::sonn::{Init, ModelKind};

fn time(kind: ModelKind) {
    let data = support::synthetic(1230, 41, 42);
    let preset = Preset::paper(kind).unwrap();
    let init = Init {
        data: &data,
        total_steps: preset.train.runs as u64 * data.n_samples() as u64,
        seed: preset.train.seed,
    };
    let mut m = AnyModel::build(kind, &preset.params, &init).unwrap();
    let t0 = Instant::now();
    let r = train(
        m.model_mut(),
        &data,
        preset.train.runs,
        &TrainOptions::default(),
    )
    .unwrap();
    println!(
        "{kind}: {} steps, {} neurons, {} edges, {} deleted, {:.2} s",
        r.steps_total,
        r.neurons,
        r.edges,
        m.model().deleted_neurons(),
        t0.elapsed().as_secs_f64()
    );
}

#[test]
#[ignore]
fn speed_mgng() {
    time(ModelKind::Mgng);
}

#[test]
#[ignore]
fn speed_gamma_gng() {
    time(ModelKind::GammaGng);
}

#[test]
#[ignore]
fn speed_sgng() {
    time(ModelKind::Sgng);
}
