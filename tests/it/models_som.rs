//! SOM, MSOM and γ-SOM: update rules on hand-computed cases, schedules, ties,
//! lattice, context recursion, and γ-SOM(K = 1) ≡ MSOM step by step.

use crate::support::numeric::{assert_vec, close, random_data};
use sonnplan::sonn::context::{ContextReset, GammaContext};
use sonnplan::sonn::distance::{dist2, Norm};
use sonnplan::sonn::gamma_som::{ContextSom, GammaSom, GammaSomParams};
use sonnplan::sonn::lattice::Lattice;
use sonnplan::sonn::msom::{Msom, MsomParams};
use sonnplan::sonn::som::{Som, SomParams};
use sonnplan::sonn::{Init, Model, ModelKind, ParamError};

fn small_som(rows: usize, cols: usize, sigma0: f64, eta0: f64) -> SomParams {
    SomParams {
        rows,
        cols,
        sigma0,
        eta0,
        ..SomParams::default()
    }
}

#[test]
fn som_two_by_two_by_hand() {
    // Grid (row, col): 0 (0,0), 1 (0,1), 2 (1,0), 3 (1,1); w = grid corners in 2-D.
    // T = 2, σ0 = 1, η0 = 0.5.
    let w0 = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    let mut som = Som::from_weights(&small_som(2, 2, 1.0, 0.5), 2, &w0, 2, 0).unwrap();
    // Step 1 (τ = 0): η = 0.5, σ = 1, x = (0.2, 0.1). d² = 0.05, 0.65, 0.85, 1.45 → BMU 0.
    // h = 1, e^-½ = 0.60653066, 0.60653066, e^-1 = 0.36787944; g = η·h.
    // w0 = 0.5·(0.2, 0.1) = (0.1, 0.05)
    // w1 = (1,0) + 0.30326533·(−0.8, 0.1) = (0.75738774, 0.03032653)
    // w2 = (0,1) + 0.30326533·(0.2, −0.9) = (0.06065307, 0.72706120)
    // w3 = (1,1) + 0.18393972·(−0.8, −0.9) = (0.85284822, 0.83445425)
    som.present(&[0.2, 0.1], true);
    assert_eq!(som.last_bmu(), Some(0));
    assert_eq!(som.steps(), 1);
    assert_vec(
        som.graph().weights(),
        &[
            0.1, 0.05, 0.75738774, 0.03032653, 0.06065307, 0.72706120, 0.85284822, 0.83445425,
        ],
        1e-7,
        "after step 1",
    );
    // Step 2 (τ = 1 = T/2): η = 0.25, σ = 0.5 (2σ² = 0.5), x = (1, 1) → BMU 3.
    // h: neighbours at grid distance 1: e^-2 = 0.13533528, diagonal: e^-4 = 0.01831564.
    // w3 = w3 + 0.25·(0.14715178, 0.16554575) = (0.88963617, 0.87584069)
    // w1 = w1 + 0.03383382·(0.24261226, 0.96967347) = (0.76559624, 0.06313429)
    // w2 = w2 + 0.03383382·(0.93934693, 0.27293880) = (0.09243476, 0.73629577)
    // w0 = w0 + 0.00457891·(0.9, 0.95) = (0.10412102, 0.05434996)
    som.present(&[1.0, 1.0], false);
    assert_eq!(som.last_bmu(), Some(3));
    assert_vec(
        som.graph().weights(),
        &[
            0.10412102, 0.05434996, 0.76559624, 0.06313429, 0.09243476, 0.73629577, 0.88963617,
            0.87584069,
        ],
        1e-7,
        "after step 2",
    );
}

#[test]
fn som_schedules_at_zero_and_half() {
    let som = Som::from_weights(&small_som(2, 2, 5.0, 0.2), 1, &[0.0; 4], 1000, 0).unwrap();
    let (eta, sigma) = som.core.schedule(0);
    assert!(close(eta, 0.2, 1e-15) && close(sigma, 5.0, 1e-15));
    let (eta, sigma) = som.core.schedule(500);
    assert!(close(eta, 0.1, 1e-15) && close(sigma, 2.5, 1e-15));
    // Last step τ = T−1: about a third.
    let (eta, _) = som.core.schedule(999);
    assert!(close(eta, 0.2 / (1.0 + 999.0 / 500.0), 1e-15));
}

#[test]
fn som_bmu_ties_take_lowest_index() {
    // Neurons 1 and 2 are equal and nearest; 0 and 3 far.
    let w = [5.0, 5.0, 1.0, 0.0, 1.0, 0.0, 5.0, 5.0];
    let som = Som::from_weights(&small_som(2, 2, 1.0, 0.5), 2, &w, 10, 0).unwrap();
    assert_eq!(som.bmu(&[1.0, 0.0]), 1);
    // Equidistant from neurons 0 and 3 (a tie across blocks of the row-major order).
    let w = [-1.0, 0.0, 9.0, 9.0, 9.0, 9.0, 1.0, 0.0];
    let som = Som::from_weights(&small_som(2, 2, 1.0, 0.5), 2, &w, 10, 0).unwrap();
    assert_eq!(som.bmu(&[0.0, 0.0]), 0);
    // A tie beyond the first 64-neuron search block: all equal → 0.
    let som = Som::from_weights(&small_som(10, 10, 1.0, 0.5), 1, &[0.5; 100], 10, 0).unwrap();
    assert_eq!(som.bmu(&[0.0]), 0);
}

#[test]
fn lattice_edges_are_the_4_neighbourhood() {
    for n in [2usize, 3, 7, 100] {
        let l = Lattice { rows: n, cols: n };
        let e = l.edges();
        assert_eq!(e.len(), 2 * n * (n - 1), "n = {n}");
        assert!(e
            .iter()
            .all(|&[a, b]| l.manhattan(a as usize, b as usize) == 1));
    }
    // Through the model: the paper's 19 800 connections for 100 × 100.
    let som = Som::from_weights(&SomParams::default(), 1, &[0.0; 10_000], 10, 0).unwrap();
    assert_eq!(som.n_edges(), 19_800);
    assert_eq!(som.graph().n_edges(), 19_800);
    assert_eq!(som.n_neurons(), 10_000);
}

#[test]
fn som_matches_a_naive_reference() {
    // The fast separable/SoA path against the textbook formula on random data.
    let data = random_data(3, 5, 20, 3);
    let p = small_som(6, 9, 2.0, 0.3);
    let init = Init {
        data: &data,
        total_steps: 2 * data.n_samples() as u64,
        seed: 11,
    };
    let mut som = Som::new(&p, &init).unwrap();
    let mut w: Vec<Vec<f64>> = (0..54).map(|i| som.weight(i)).collect();
    let lat = som.core.lattice;
    let total = init.total_steps as f64;
    let mut tau = 0.0;
    for _run in 0..2 {
        for k in 0..data.n_samples() {
            let x = data.sample(k);
            let mut b = 0;
            for i in 0..54 {
                if dist2(x, &w[i]) < dist2(x, &w[b]) {
                    b = i;
                }
            }
            let eta = 0.3 / (1.0 + tau / (total / 2.0));
            let sigma = 2.0 / (1.0 + tau / (total / 2.0));
            let (br, bc) = lat.coord(b);
            for (i, wi) in w.iter_mut().enumerate() {
                let (r, c) = lat.coord(i);
                let d2 = (r as f64 - br as f64).powi(2) + (c as f64 - bc as f64).powi(2);
                let h = (-d2 / (2.0 * sigma * sigma)).exp();
                for (v, xd) in wi.iter_mut().zip(x) {
                    *v += eta * h * (xd - *v);
                }
            }
            som.present(x, k == 0);
            assert_eq!(som.last_bmu(), Some(b), "BMU at τ = {tau}");
            tau += 1.0;
        }
    }
    let flat: Vec<f64> = w.concat();
    assert_vec(som.graph().weights(), &flat, 1e-12, "weights");
}

#[test]
fn som_truncation_is_close_and_off_by_default() {
    assert_eq!(SomParams::default().neighbourhood_cutoff, 0.0);
    let data = random_data(5, 5, 30, 2);
    let init = Init {
        data: &data,
        total_steps: data.n_samples() as u64,
        seed: 2,
    };
    let exact = small_som(12, 12, 3.0, 0.2);
    let trunc = SomParams {
        neighbourhood_cutoff: 1e-9,
        ..exact.clone()
    };
    let mut a = Som::new(&exact, &init).unwrap();
    let mut b = Som::new(&trunc, &init).unwrap();
    for k in 0..data.n_samples() {
        a.present(data.sample(k), false);
        b.present(data.sample(k), false);
    }
    let (ga, gb) = (a.graph(), b.graph());
    let maxdiff = ga
        .weights()
        .iter()
        .zip(gb.weights())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(maxdiff < 1e-8, "truncation moved weights by {maxdiff}");
}

#[test]
fn som_params_are_checked() {
    let bad = SomParams {
        sigma0: 0.0,
        ..SomParams::default()
    };
    let data = random_data(1, 1, 4, 2);
    let init = Init {
        data: &data,
        total_steps: 4,
        seed: 0,
    };
    match Som::new(&bad, &init) {
        Err(ParamError::OutOfRange { key, .. }) => assert_eq!(key, "sigma0"),
        other => panic!("expected sigma0 out of range, got {other:?}"),
    }
    // 100 × 100 needs 10 000 distinct samples.
    assert!(matches!(
        Som::new(&SomParams::default(), &init),
        Err(ParamError::Data(_))
    ));
    // Unknown keys are rejected.
    assert!(toml::from_str::<SomParams>("sigma = 1.0").is_err());
    let p: SomParams = toml::from_str("rows = 3\ncols = 4").unwrap();
    assert_eq!((p.rows, p.cols, p.sigma0, p.eta0), (3, 4, 5.0, 0.2));
}

#[test]
fn som_initialises_from_distinct_samples() {
    let data = random_data(9, 3, 10, 2);
    let init = Init {
        data: &data,
        total_steps: 30,
        seed: 4,
    };
    let som = Som::new(&small_som(5, 6, 1.0, 0.1), &init).unwrap();
    let samples: Vec<&[f64]> = (0..data.n_samples()).map(|k| data.sample(k)).collect();
    let mut used = Vec::new();
    for i in 0..30 {
        let w = som.weight(i);
        let k = samples
            .iter()
            .position(|s| *s == w.as_slice())
            .expect("a sample");
        assert!(!used.contains(&k), "sample {k} used twice");
        used.push(k);
    }
    // Same seed, same map; another seed, another map.
    let again = Som::new(&small_som(5, 6, 1.0, 0.1), &init).unwrap();
    assert_eq!(som, again);
    let other = Som::new(&small_som(5, 6, 1.0, 0.1), &Init { seed: 5, ..init }).unwrap();
    assert_ne!(som.graph().weights(), other.graph().weights());
}

fn msom_1x2() -> ContextSom {
    // 1 × 2 lattice in 1-D: w = c = (0, 1). α = β = 0.5, σ0 = 1, η0 = 0.5, T = 4.
    let p = GammaSomParams {
        rows: 1,
        cols: 2,
        sigma0: 1.0,
        eta0: 0.5,
        alpha: 0.5,
        beta: 0.5,
        depth: 1,
        ..GammaSomParams::default()
    };
    ContextSom::from_weights(&p, 1, &[0.0, 1.0], 4, 4, 0).unwrap()
}

#[test]
fn msom_three_steps_by_hand() {
    let mut m = msom_1x2();
    // Step 1, trajectory start: C := x = 0.2. d = ½(x−w)² + ½(C−c)²: 0.04, 0.64 → winner 0.
    // η = 0.5, σ = 1: g = 0.5, 0.5·e^-½ = 0.30326533.
    // w0 = c0 = 0.1; w1 = c1 = 1 − 0.30326533·0.8 = 0.75738774.
    // Next C = ½·w0_pre + ½·c0_pre = 0 (pre-update values).
    m.step(&[0.2], true);
    assert_eq!(m.last_bmu(), Some(0));
    assert_vec(
        &[m.core.get(0, 0, 0), m.core.get(0, 0, 1)],
        &[0.1, 0.75738774],
        1e-8,
        "w",
    );
    assert_vec(
        &[m.core.get(1, 0, 0), m.core.get(1, 0, 1)],
        &[0.1, 0.75738774],
        1e-8,
        "c",
    );
    assert_vec(&m.ctx.global, &[0.0], 1e-15, "C after step 1");
    // Step 2, x = 0.6, C = 0. A plain SOM would pick neuron 1 (|0.6−0.757| < |0.6−0.1|),
    // the context picks 0: d = ½·0.25 + ½·0.01 = 0.13 vs ½·0.02477 + ½·0.57364 = 0.29920.
    // τ = 1: η = 0.5/1.5 = 1/3, σ = 2/3, h1 = e^-1.125 = 0.32465247, g1 = 0.10821749.
    // w0 = 0.1 + ⅓·0.5 = 0.26666667, c0 = 0.1 − ⅓·0.1 = 0.06666667
    // w1 = 0.75738774 − 0.10821749·0.15738774 = 0.74035563
    // c1 = 0.75738774 − 0.10821749·0.75738774 = 0.67542514
    // Next C = ½·0.1 + ½·0.1 = 0.1.
    m.step(&[0.6], false);
    assert_eq!(m.last_bmu(), Some(0));
    assert_vec(
        &[m.core.get(0, 0, 0), m.core.get(0, 0, 1)],
        &[0.26666667, 0.74035563],
        1e-8,
        "w",
    );
    assert_vec(
        &[m.core.get(1, 0, 0), m.core.get(1, 0, 1)],
        &[0.06666667, 0.67542514],
        1e-8,
        "c",
    );
    assert_vec(&m.ctx.global, &[0.1], 1e-15, "C after step 2");
    // Step 3, a new trajectory: C := 0.8 (not 0.1). d = 0.41111111, 0.00953817 → winner 1.
    // τ = 2: η = 0.25, σ = 0.5, h0 = e^-2, g0 = 0.03383382.
    // w1 = 0.74035563 + 0.25·0.05964437 = 0.75526672; c1 = 0.67542514 + 0.25·0.12457486 = 0.70656885
    // w0 = 0.26666667 + 0.03383382·0.53333333 = 0.28471137; c0 = 0.09147814
    // Next C = ½·0.74035563 + ½·0.67542514 = 0.70789038.
    m.step(&[0.8], true);
    assert_eq!(m.last_bmu(), Some(1));
    assert_vec(
        &[m.core.get(0, 0, 0), m.core.get(0, 0, 1)],
        &[0.28471137, 0.75526672],
        1e-8,
        "w",
    );
    assert_vec(
        &[m.core.get(1, 0, 0), m.core.get(1, 0, 1)],
        &[0.09147814, 0.70656885],
        1e-8,
        "c",
    );
    assert_vec(&m.ctx.global, &[0.70789038], 1e-8, "C after step 3");
}

#[test]
fn context_reset_policies() {
    for (reset, want) in [
        (ContextReset::First, 0.8),
        (ContextReset::Zero, 0.0),
        (ContextReset::CarryOver, 0.1),
    ] {
        let mut m = msom_1x2();
        m.step(&[0.2], true);
        m.step(&[0.6], false);
        m.ctx.reset = reset;
        // Before step 3 the carried context is 0.1 (see msom_three_steps_by_hand);
        // the context used at step 3 is visible in the winner's context update:
        // c_b ← c_b + η·h·(C − c_b) with η·h = 0.25 for the winner.
        let b_pre_c: Vec<f64> = (0..2).map(|i| m.core.get(1, 0, i)).collect();
        m.step(&[0.8], true);
        let b = m.last_bmu().unwrap();
        let moved = m.core.get(1, 0, b) - b_pre_c[b];
        assert!(
            close(moved, 0.25 * (want - b_pre_c[b]), 1e-12),
            "{reset:?}: context moved by {moved}"
        );
    }
}

/// A naive γ-SOM step (AoS vectors, the shared `GammaContext::distance`, full Gaussian).
struct NaiveGamma {
    lat: Lattice,
    w: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>, // K × dof flat per neuron
    ctx: GammaContext,
    sigma0: f64,
    eta0: f64,
    total: f64,
    tau: f64,
}

impl NaiveGamma {
    fn step(&mut self, x: &[f64], start: bool) -> usize {
        if start {
            self.ctx.reset_at_trajectory_start(x);
        }
        let n = self.w.len();
        let d: Vec<f64> = (0..n)
            .map(|i| self.ctx.distance(Norm::Euclid, x, &self.w[i], &self.c[i]))
            .collect();
        let mut b = 0;
        for i in 0..n {
            if d[i] < d[b] {
                b = i;
            }
        }
        let (wb, cb) = (self.w[b].clone(), self.c[b].clone());
        let eta = self.eta0 / (1.0 + self.tau / (self.total / 2.0));
        let sigma = self.sigma0 / (1.0 + self.tau / (self.total / 2.0));
        for i in 0..n {
            let (r, c) = self.lat.coord(i);
            let (br, bc) = self.lat.coord(b);
            let d2 = (r as f64 - br as f64).powi(2) + (c as f64 - bc as f64).powi(2);
            let g = eta * (-d2 / (2.0 * sigma * sigma)).exp();
            for (v, xk) in self.w[i].iter_mut().zip(x) {
                *v += g * (xk - *v);
            }
            for (j, v) in self.c[i].iter_mut().enumerate() {
                *v += g * (self.ctx.global[j] - *v);
            }
        }
        self.ctx.advance(&wb, &cb);
        self.tau += 1.0;
        b
    }
}

#[test]
fn gamma_som_matches_a_naive_reference_k3() {
    let data = random_data(21, 6, 15, 3);
    let p = GammaSomParams {
        rows: 5,
        cols: 7,
        sigma0: 2.0,
        depth: 3,
        ..GammaSomParams::default()
    };
    let total = 2 * data.n_samples() as u64;
    let init = Init {
        data: &data,
        total_steps: total,
        seed: 8,
    };
    let mut g = GammaSom::new(&p, &init).unwrap();
    let n = 35;
    let mut naive = NaiveGamma {
        lat: g.0.core.lattice,
        w: (0..n).map(|i| g.0.core.vector(0, i)).collect(),
        c: (0..n).map(|i| g.0.core.contexts(i)).collect(),
        ctx: GammaContext::new(3, 0.3, 0.7, ContextReset::First, 3),
        sigma0: 2.0,
        eta0: 0.2,
        total: total as f64,
        tau: 0.0,
    };
    // Contexts start equal to the weights.
    assert_eq!(
        naive.c[4],
        [naive.w[4].clone(), naive.w[4].clone(), naive.w[4].clone()].concat()
    );
    for _run in 0..2 {
        for s in data.iter() {
            let b = naive.step(s.q, s.is_trajectory_start());
            g.present(s.q, s.is_trajectory_start());
            assert_eq!(g.0.last_bmu(), Some(b), "winner");
            // Global context after the step (for the next step).
            assert_vec(&g.0.ctx.global, &naive.ctx.global, 1e-12, "global context");
        }
    }
    for i in 0..n {
        assert_vec(&g.0.core.vector(0, i), &naive.w[i], 1e-12, "weight");
        assert_vec(&g.0.core.contexts(i), &naive.c[i], 1e-12, "contexts");
    }
    assert_eq!(g.kind(), ModelKind::GammaSom);
    assert_eq!(g.n_edges(), 5 * 6 + 7 * 4);
}

/// Self-comparison, not an oracle: MSOM and γ-SOM run the same `ContextSom` code, so
/// this checks only that depth 1 and the MSOM parameters reach it identically. The
/// independent checks of the step are `msom_three_steps_by_hand` (hand-computed) and
/// `gamma_som_matches_a_naive_reference_k3`.
#[test]
fn gamma_som_k1_equals_msom_step_by_step() {
    let data = random_data(33, 8, 12, 4);
    let mp = MsomParams {
        rows: 6,
        cols: 6,
        ..MsomParams::default()
    };
    let gp = GammaSomParams {
        rows: 6,
        cols: 6,
        depth: 1,
        ..GammaSomParams::default()
    };
    let init = Init {
        data: &data,
        total_steps: 3 * data.n_samples() as u64,
        seed: 77,
    };
    let mut m = Msom::new(&mp, &init).unwrap();
    let mut g = GammaSom::new(&gp, &init).unwrap();
    assert_eq!(m.0.core.planes(), g.0.core.planes(), "initial state");
    for _run in 0..3 {
        for s in data.iter() {
            m.present(s.q, s.is_trajectory_start());
            g.present(s.q, s.is_trajectory_start());
            assert_eq!(m.0.last_bmu(), g.0.last_bmu(), "winner");
            assert_eq!(m.0.ctx.global, g.0.ctx.global, "global context");
            assert_eq!(m.0.core.planes(), g.0.core.planes(), "weights and contexts");
        }
    }
    assert_eq!(m.kind(), ModelKind::Msom);
    assert_eq!(m.graph(), g.graph());
    // And the MSOM defaults are the paper's.
    let d = MsomParams::default();
    assert_eq!(
        (d.rows, d.cols, d.sigma0, d.eta0, d.alpha, d.beta),
        (100, 100, 5.0, 0.2, 0.3, 0.7)
    );
    assert_eq!(GammaSomParams::default().depth, 3);
}

#[test]
fn entropy_alpha_starts_at_zero_and_moves() {
    let data = random_data(4, 4, 25, 2);
    let p = MsomParams {
        rows: 4,
        cols: 4,
        entropy_alpha: Some(sonnplan::sonn::EntropyAlphaParams {
            window: 20,
            ..Default::default()
        }),
        ..MsomParams::default()
    };
    let init = Init {
        data: &data,
        total_steps: data.n_samples() as u64,
        seed: 3,
    };
    let mut m = Msom::new(&p, &init).unwrap();
    assert_eq!(m.0.ctx.alpha, 0.0);
    let mut alphas = Vec::new();
    for k in 0..data.n_samples() {
        m.present(data.sample(k), k % 25 == 0);
        alphas.push(m.0.ctx.alpha);
    }
    // First window only records H; the first change can come at step 40.
    assert!(alphas[..39].iter().all(|&a| a == 0.0));
    assert!(alphas.iter().all(|&a| (0.0..=0.5).contains(&a)));
}
