//! Training time of the paper runs on synthetic sets of the paper's size
//! (1,230 trajectories × 41 samples in 6-D, R = 4): the growing models
//! (MGNG, γ-GNG, SGNG with their paper presets, on the tests' synthetic
//! generator) and the fixed-size ones (SOM, truncated SOM, MSOM, γ-SOM, NG,
//! MNG with default parameters, on smooth start→goal motions with a bump).
//! Prints steps, wall and thread CPU seconds, neurons, edges (and QE for the
//! fixed-size models). Minutes in all; name models to run only those:
//!
//! `cargo bench --bench training -- mgng som`
//!
//! Set `SONN_SPEED_DATA=file.csv` to time the growing models on a real set.

#[path = "../tests/it/support/models.rs"]
#[allow(dead_code)]
mod models;

use rand::{Rng, SeedableRng};
use sonnplan::data::Dataset;
use sonnplan::sonn::gamma_som::{GammaSom, GammaSomParams};
use sonnplan::sonn::mng::{Mng, MngParams};
use sonnplan::sonn::msom::{Msom, MsomParams};
use sonnplan::sonn::ng::{Ng, NgParams};
use sonnplan::sonn::preset::Preset;
use sonnplan::sonn::som::{Som, SomParams};
use sonnplan::sonn::trainer::{train, TrainOptions};
use sonnplan::sonn::{Init, Model, ModelKind};
use std::time::Instant;

/// CPU time of this thread (the machine is shared: wall time overstates the cost).
fn thread_cpu() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid pointer to a timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn grow(kind: ModelKind, data: &Dataset) {
    let preset = Preset::paper(kind).unwrap();
    let mut m = models::build_model(data, &preset, preset.train.runs);
    let (t0, c0) = (Instant::now(), thread_cpu());
    let r = train(
        m.model_mut(),
        data,
        preset.train.runs,
        &TrainOptions::default(),
    )
    .unwrap();
    println!(
        "{kind:<14} steps {:>7}  wall {:7.2} s  cpu {:7.2} s  neurons {}  edges {}  deleted {}",
        r.steps_total,
        t0.elapsed().as_secs_f64(),
        thread_cpu() - c0,
        r.neurons,
        r.edges,
        m.model().deleted_neurons(),
    );
}

/// Smooth start→goal motions, at rest at both ends, with a sinusoidal bump.
fn bump_set() -> Dataset {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2022);
    let mut d = Dataset::new(6);
    for _ in 0..1230 {
        let a: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let b: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let bump: Vec<f64> = (0..6).map(|_| rng.random_range(-0.3..0.3)).collect();
        let mut flat = Vec::with_capacity(41 * 6);
        for s in 0..41 {
            let u = s as f64 / 40.0;
            let e = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
            for j in 0..6 {
                flat.push(a[j] + (b[j] - a[j]) * e + bump[j] * (std::f64::consts::PI * u).sin());
            }
        }
        d.push_trajectory(&flat).unwrap();
    }
    d
}

/// Mean distance of the samples to their nearest neuron.
fn qe(g: &sonnplan::graph::Graph, data: &Dataset) -> f64 {
    let mut s = 0.0;
    for k in 0..data.n_samples() {
        let x = data.sample(k);
        let m = (0..g.n_neurons())
            .map(|i| sonnplan::sonn::distance::dist2(x, g.weight(i)))
            .fold(f64::INFINITY, f64::min);
        s += m.sqrt();
    }
    s / data.n_samples() as f64
}

fn fixed(name: &str, model: &mut dyn Model, data: &Dataset, runs: usize) {
    let (t0, c0) = (Instant::now(), thread_cpu());
    for _ in 0..runs {
        for s in data.iter() {
            model.present(s.q, s.is_trajectory_start());
        }
    }
    let (secs, cpu) = (t0.elapsed().as_secs_f64(), thread_cpu() - c0);
    let g = model.graph();
    println!(
        "{name:<14} steps {:>7}  wall {secs:7.2} s  cpu {cpu:7.2} s  neurons {}  edges {}  QE {:.6}",
        model.steps(),
        g.n_neurons(),
        g.n_edges(),
        qe(&g, data)
    );
}

fn main() {
    // `cargo bench` passes `--bench`; other words name the models to run.
    let only: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let want = |m: &str| only.is_empty() || only.iter().any(|x| x == m);
    let growing = [ModelKind::Mgng, ModelKind::GammaGng, ModelKind::Sgng];
    if growing.iter().any(|k| want(&k.to_string())) {
        let data = match std::env::var("SONN_SPEED_DATA") {
            Ok(f) => sonnplan::data::read_csv(std::path::Path::new(&f), None).unwrap(),
            Err(_) => models::synthetic(1230, 41, 42),
        };
        for k in growing.into_iter().filter(|k| want(&k.to_string())) {
            grow(k, &data);
        }
    }
    let data = bump_set();
    let runs = 4;
    let init = Init {
        data: &data,
        total_steps: (runs * data.n_samples()) as u64,
        seed: 1,
    };
    type Build = fn(&Init) -> Box<dyn Model>;
    let fixed_size: [(&str, Build); 6] = [
        ("som", |i| {
            Box::new(Som::new(&SomParams::default(), i).unwrap())
        }),
        ("som-trunc", |i| {
            let p = SomParams {
                neighbourhood_cutoff: 1e-9,
                ..SomParams::default()
            };
            Box::new(Som::new(&p, i).unwrap())
        }),
        ("msom", |i| {
            Box::new(Msom::new(&MsomParams::default(), i).unwrap())
        }),
        ("gamma-som", |i| {
            Box::new(GammaSom::new(&GammaSomParams::default(), i).unwrap())
        }),
        ("ng", |i| {
            Box::new(Ng::new(&NgParams::default(), i).unwrap())
        }),
        ("mng", |i| {
            Box::new(Mng::new(&MngParams::default(), i).unwrap())
        }),
    ];
    for (name, build) in fixed_size.into_iter().filter(|(n, _)| want(n)) {
        fixed(name, build(&init).as_mut(), &data, runs);
    }
}
