//! Training-time measurement of the paper runs (ignored by default: run with
//! `cargo test --release --test it models_som_timing:: -- --ignored --nocapture`).
//!
//! Data: a synthetic set of the default data set's size (1,230 trajectories × 41
//! samples in 6-D): smooth start→goal motions with a bump, R = 4 runs.
//! `SONN_MODELS=som,msom` restricts the models.

use rand::{Rng, SeedableRng};
use sonnplan::data::Dataset;
use sonnplan::sonn::gamma_som::{GammaSom, GammaSomParams};
use sonnplan::sonn::mng::{Mng, MngParams};
use sonnplan::sonn::msom::{Msom, MsomParams};
use sonnplan::sonn::ng::{Ng, NgParams};
use sonnplan::sonn::som::{Som, SomParams};
use sonnplan::sonn::{Init, Model};
use std::time::Instant;

fn synthetic() -> Dataset {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2022);
    let mut d = Dataset::new(6);
    for _ in 0..1230 {
        let a: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let b: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let bump: Vec<f64> = (0..6).map(|_| rng.random_range(-0.3..0.3)).collect();
        let mut flat = Vec::with_capacity(41 * 6);
        for s in 0..41 {
            let u = s as f64 / 40.0;
            let e = 0.5 - 0.5 * (std::f64::consts::PI * u).cos(); // at rest at both ends
            for j in 0..6 {
                flat.push(a[j] + (b[j] - a[j]) * e + bump[j] * (std::f64::consts::PI * u).sin());
            }
        }
        d.push_trajectory(&flat).unwrap();
    }
    d
}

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

fn run(name: &str, model: &mut dyn Model, data: &Dataset, runs: usize) {
    let t0 = Instant::now();
    let c0 = thread_cpu();
    for _ in 0..runs {
        for s in data.iter() {
            model.present(s.q, s.is_trajectory_start());
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    let cpu = thread_cpu() - c0;
    let g = model.graph();
    println!(
        "{name:<14} steps {:>7}  wall {secs:7.2} s  cpu {cpu:7.2} s  neurons {}  edges {}  QE {:.6}",
        model.steps(),
        g.n_neurons(),
        g.n_edges(),
        qe(&g, data)
    );
}

#[test]
#[ignore]
fn paper_runs_timing() {
    let data = synthetic();
    let runs = 4;
    let init = Init {
        data: &data,
        total_steps: (runs * data.n_samples()) as u64,
        seed: 1,
    };
    let only = std::env::var("SONN_MODELS").unwrap_or_default();
    let want = |m: &str| only.is_empty() || only.split(',').any(|x| x == m);
    if want("som") {
        run(
            "som",
            &mut Som::new(&SomParams::default(), &init).unwrap(),
            &data,
            runs,
        );
    }
    if want("som-trunc") {
        let p = SomParams {
            neighbourhood_cutoff: 1e-9,
            ..SomParams::default()
        };
        run("som-trunc", &mut Som::new(&p, &init).unwrap(), &data, runs);
    }
    if want("msom") {
        run(
            "msom",
            &mut Msom::new(&MsomParams::default(), &init).unwrap(),
            &data,
            runs,
        );
    }
    if want("gamma-som") {
        let p = GammaSomParams::default();
        run(
            "gamma-som",
            &mut GammaSom::new(&p, &init).unwrap(),
            &data,
            runs,
        );
    }
    if want("ng") {
        run(
            "ng",
            &mut Ng::new(&NgParams::default(), &init).unwrap(),
            &data,
            runs,
        );
    }
    if want("mng") {
        run(
            "mng",
            &mut Mng::new(&MngParams::default(), &init).unwrap(),
            &data,
            runs,
        );
    }
}
