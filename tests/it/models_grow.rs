//! MGNG and γ-GNG: update rules pinned on small hand-computed cases (SPEC §5, §6).

use sonnplan::data::Dataset;
use sonnplan::sonn::context::ContextReset;
use sonnplan::sonn::distance::Norm;
use sonnplan::sonn::gamma_gng::{GammaGng, GammaGngParams};
use sonnplan::sonn::growing::Insertion;
use sonnplan::sonn::mgng::{Mgng, MgngParams};
use sonnplan::sonn::{Init, Model, ModelKind, ParamError};

use crate::assert_close;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// 1-D hand example: α = β = ½, ε_w = ½, ε_n = 0.1, η = ½, Euclid, no insertion.
fn hand_params() -> MgngParams {
    MgngParams {
        eta_bmu: 0.5,
        eta_n: 0.1,
        lambda: 1000,
        counter_decay: 0.5,
        delta: 0.3,
        max_edge_age: 100,
        norm: Norm::Euclid,
        alpha: 0.5,
        beta: 0.5,
        ..Default::default()
    }
}

/// w = (0, 1, 2.5, 1.5), c = (0, 1, 1, 5): neuron 3 is nearest by weight to x = 1.9,
/// neuron 2 nearest by context.
fn hand_net(p: &MgngParams) -> Mgng {
    let w = vec![vec![0.0], vec![1.0], vec![2.5], vec![1.5]];
    let c = vec![vec![0.0], vec![1.0], vec![1.0], vec![5.0]];
    Mgng::with_neurons(p, 1, &w, &c).unwrap()
}

fn w(m: &Mgng, i: usize) -> f64 {
    m.core().neurons().weight(i)[0]
}
fn c(m: &Mgng, i: usize) -> f64 {
    m.core().neurons().contexts(i)[0]
}
fn e(m: &Mgng, i: usize) -> f64 {
    m.core().neurons().e[i]
}
fn edges(m: &Mgng) -> Vec<(u32, u32, u32)> {
    m.core().edges().pairs_with_ages()
}

#[test]
fn mgng_three_steps_by_hand() {
    let mut m = hand_net(&hand_params());
    // Step 1: x = 0.9 starts a trajectory → C := 0.9.
    // d = ½(x−w)² + ½(C−c)² = (0.81, 0.01, 1.285, 8.585) → r = 1, s = 0.
    m.present(&[0.9], true);
    // C_2 = ½w_1 + ½c_1 = 1 (pre-update values).
    assert_close!(m.core().context().global_k(1)[0], 1.0);
    // r moves by ε_w: w_1 = 1 + ½(0.9 − 1) = 0.95, c_1 = 1 + ½(0.9 − 1) = 0.95;
    // s is now a neighbour and moves by ε_n: w_0 = c_0 = 0.1·0.9 = 0.09.
    assert_close!(w(&m, 1), 0.95);
    assert_close!(c(&m, 1), 0.95);
    assert_close!(w(&m, 0), 0.09);
    assert_close!(c(&m, 0), 0.09);
    assert_close!(w(&m, 2), 2.5);
    // e_1 = (0 + 1)·η = 0.5.
    assert_close!(e(&m, 1), 0.5);
    assert_close!(e(&m, 0), 0.0);
    assert_eq!(edges(&m), vec![(0, 1, 0)]);

    // Step 2: x = 1.9, C = 1.
    // d_0 = ½·1.81² + ½·0.91² = 2.0521, d_1 = ½·0.95² + ½·0.05² = 0.4525,
    // d_2 = ½·0.6² + 0 = 0.18, d_3 = ½·0.4² + ½·4² = 8.08 → r = 2, s = 1
    // (by weight alone neuron 3 would win: 0.4 < 0.6).
    let d = m.core().distances(&[1.9]);
    assert_close!(d[0], 2.0521);
    assert_close!(d[1], 0.4525);
    assert_close!(d[2], 0.18);
    assert_close!(d[3], 8.08);
    m.present(&[1.9], false);
    // C_3 = ½·2.5 + ½·1 = 1.75.
    assert_close!(m.core().context().global_k(1)[0], 1.75);
    // w_2 = 2.5 + ½(1.9 − 2.5) = 2.2, c_2 = 1 + ½(1 − 1) = 1;
    // neighbour 1: w_1 = 0.95 + 0.1·0.95 = 1.045, c_1 = 0.95 + 0.1·0.05 = 0.955; 0 untouched.
    assert_close!(w(&m, 2), 2.2);
    assert_close!(c(&m, 2), 1.0);
    assert_close!(w(&m, 1), 1.045);
    assert_close!(c(&m, 1), 0.955);
    assert_close!(w(&m, 0), 0.09);
    // e = (0, 0.5, 1, 0)·½.
    assert_close!(e(&m, 1), 0.25);
    assert_close!(e(&m, 2), 0.5);
    // (0,1) is not at r = 2: it does not age.
    assert_eq!(edges(&m), vec![(0, 1, 0), (1, 2, 0)]);

    // Step 3: x = 1.0, C = 1.75.
    // d_0 = ½·0.91² + ½·1.66² = 1.79185, d_1 = ½·0.045² + ½·0.795² = 0.317025,
    // d_2 = ½·1.2² + ½·0.75² = 1.00125, d_3 = ½·0.5² + ½·3.25² = 5.40625 → r = 1, s = 2.
    let d = m.core().distances(&[1.0]);
    assert_close!(d[0], 1.79185);
    assert_close!(d[1], 0.317025);
    assert_close!(d[2], 1.00125);
    assert_close!(d[3], 5.40625);
    m.present(&[1.0], false);
    // Refreshed (1,2) stays 0; the other edge at r, (0,1), ages to 1.
    assert_eq!(edges(&m), vec![(0, 1, 1), (1, 2, 0)]);
    // w_1 = 1.045 + ½(1 − 1.045) = 1.0225, c_1 = 0.955 + ½(1.75 − 0.955) = 1.3525;
    // neighbours: w_0 = 0.09 + 0.1·0.91 = 0.181, c_0 = 0.09 + 0.1·1.66 = 0.256,
    // w_2 = 2.2 − 0.1·1.2 = 2.08, c_2 = 1 + 0.1·0.75 = 1.075.
    assert_close!(w(&m, 1), 1.0225);
    assert_close!(c(&m, 1), 1.3525);
    assert_close!(w(&m, 0), 0.181);
    assert_close!(c(&m, 0), 0.256);
    assert_close!(w(&m, 2), 2.08);
    assert_close!(c(&m, 2), 1.075);
    // C_4 = ½·1.045 + ½·0.955 = 1.
    assert_close!(m.core().context().global_k(1)[0], 1.0);
    // e_1 = (0.25 + 1)·½ = 0.625, e_2 = 0.5·½ = 0.25.
    assert_close!(e(&m, 1), 0.625);
    assert_close!(e(&m, 2), 0.25);
    assert_eq!(m.steps(), 3);
    assert_eq!(m.n_neurons(), 4);
    assert_eq!(m.n_edges(), 2);
}

#[test]
fn mgng_insertion_at_t_mod_lambda() {
    let p = MgngParams {
        lambda: 3,
        ..hand_params()
    };
    let mut m = hand_net(&p);
    m.present(&[0.9], true);
    m.present(&[1.9], false);
    assert_eq!(m.n_neurons(), 4, "no insertion at t = 1, 2");
    m.present(&[1.0], false);
    // Before decay at t = 3: e = (0, 1.25, 0.5, 0) → q = 1, f = argmax over N(1) = {0, 2} → 2.
    // e_l = δ(e_q + e_f) = 0.3·1.75 = 0.525, e_q = 0.7·1.25 = 0.875, e_f = 0.7·0.5 = 0.35,
    // then all ·η = ½.
    assert_eq!(m.n_neurons(), 5);
    assert_close!(e(&m, 1), 0.4375);
    assert_close!(e(&m, 2), 0.175);
    assert_close!(e(&m, 4), 0.2625);
    // w_l = ½(1.0225 + 2.08), c_l = ½(1.3525 + 1.075).
    assert_close!(w(&m, 4), 1.55125);
    assert_close!(c(&m, 4), 1.21375);
    // (1,2) replaced by (1,4) and (2,4) at age 0.
    assert_eq!(edges(&m), vec![(0, 1, 1), (1, 4, 0), (2, 4, 0)]);
}

#[test]
fn mgng_deletes_neurons_that_lost_their_last_edge() {
    let p = MgngParams {
        max_edge_age: 0,
        ..hand_params()
    };
    let mut m = hand_net(&p);
    m.present(&[0.9], true);
    m.present(&[1.9], false);
    assert_eq!(m.n_neurons(), 4);
    m.present(&[1.0], false);
    // (0,1) aged to 1 > 0 → removed; neuron 0 had no other edge → deleted.
    // Neuron 3 never had an edge and survives. Indices shift down: old 1,2,3 → 0,1,2.
    assert_eq!(m.n_neurons(), 3);
    assert_close!(w(&m, 0), 1.0225);
    assert_close!(w(&m, 1), 2.08);
    assert_close!(w(&m, 2), 1.5);
    assert_eq!(edges(&m), vec![(0, 1, 0)]);
}

#[test]
fn mgng_context_reset_policies() {
    // Two neurons with equal weights: only the context decides.
    // w = (1, 1), c = (1, 0); x = 1 starts a trajectory.
    let run = |reset| {
        let p = MgngParams {
            context_reset: reset,
            ..hand_params()
        };
        let mut m =
            Mgng::with_neurons(&p, 1, &[vec![1.0], vec![1.0]], &[vec![1.0], vec![0.0]]).unwrap();
        m.present(&[1.0], true);
        // The winner's counter is 1·η = 0.5.
        if e(&m, 0) > 0.0 {
            0
        } else {
            1
        }
    };
    // First: C := x = 1 → d = (0, ½·1) → neuron 0.
    assert_eq!(run(ContextReset::First), 0);
    // Zero: C := 0 → d = (½, 0) → neuron 1.
    assert_eq!(run(ContextReset::Zero), 1);
    // CarryOver: C keeps its initial 0 → neuron 1.
    assert_eq!(run(ContextReset::CarryOver), 1);

    // A later trajectory start resets again: a start at x = 5 makes C = 5.
    let mut m = hand_net(&hand_params());
    m.present(&[0.9], true);
    m.present(&[5.0], true);
    // C = 5: d_3 = ½·3.5² + 0 = 6.125 beats d_2 = ½·2.5² + ½·4² = 11.125 → r = 3,
    // and C_next = ½·1.5 + ½·5 = 3.25.
    assert_close!(m.core().context().global_k(1)[0], 3.25);
}

#[test]
fn mgng_blocking_bars_the_last_winner_from_s1_only() {
    let p = MgngParams {
        blocked: 1,
        ..hand_params()
    };
    let mut m = hand_net(&p);
    m.present(&[0.9], true); // r = 1, s = 0
                             // Same x again: neuron 1 is blocked, so r = 0 and s = 1 (blocked neurons may be s2).
    m.present(&[0.9], false);
    // e_0 = 1·½, e_1 = ½·½.
    assert_close!(e(&m, 0), 0.5);
    assert_close!(e(&m, 1), 0.25);
    // (0,1) refreshed, still the only edge.
    assert_eq!(edges(&m), vec![(0, 1, 0)]);
}

#[test]
fn euclid_cos_distance_matches_definition() {
    // x = (1, 0), w = (0, 1), c = w, C = x (start): Dw = √2 + 1; context term ‖x − w‖² = 2.
    let p = MgngParams {
        norm: Norm::EuclidCos,
        ..hand_params()
    };
    let mut m = Mgng::with_neurons(
        &p,
        2,
        &[vec![0.0, 1.0], vec![3.0, 0.0]],
        &[vec![0.0, 1.0], vec![3.0, 0.0]],
    )
    .unwrap();
    let d = m.core().distances(&[1.0, 0.0]);
    // Before any step C = 0: d_0 = ½(√2+1)² + ½·1, d_1 = ½·2² + ½·9.
    let s2 = 2f64.sqrt();
    assert_close!(d[0], 0.5 * (s2 + 1.0) * (s2 + 1.0) + 0.5);
    assert_close!(d[1], 0.5 * 4.0 + 0.5 * 9.0);
    m.present(&[1.0, 0.0], true);
    // With C = x: d_0 = ½(√2+1)² + ½·2 = 3.914…, d_1 = ½·2² + ½·4 = 4 → r = 0,
    // so C_2 = ½w_0 + ½c_0 = (0, 1).
    let g = m.core().context().global_k(1).to_vec();
    assert_close!(g[0], 0.0);
    assert_close!(g[1], 1.0);
    // Neuron 1 moved by ε_n toward x: w = c = (2.8, 0), same direction as x → cos term 0.
    let d = m.core().distances(&[1.0, 0.0]);
    let w1 = 3.0 + 0.1 * (1.0 - 3.0);
    let dw1 = w1 - 1.0;
    let ctx1 = w1 * w1 + 1.0; // ‖(0,1) − (w1,0)‖²
    assert_close!(d[1], 0.5 * dw1 * dw1 + 0.5 * ctx1);
}

fn synthetic(n_traj: usize, len: usize, dof: usize) -> Dataset {
    let trajs: Vec<Vec<Vec<f64>>> = (0..n_traj)
        .map(|t| {
            (0..len)
                .map(|s| {
                    (0..dof)
                        .map(|d| {
                            ((t * 7 + d * 3) as f64 * 0.37).sin() + s as f64 * 0.02 * (d + 1) as f64
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    Dataset::from_trajectories(dof, &trajs).unwrap()
}

fn train(m: &mut impl Model, data: &Dataset, runs: usize) {
    for _ in 0..runs {
        for s in data.iter() {
            m.present(s.q, s.is_trajectory_start());
        }
    }
}

#[test]
fn mgng_neuron_count_formula_without_deletion() {
    // 10 trajectories × 15 samples, R = 2: T = 300, λ = 20 → 4 + 15 = 19 neurons.
    let data = synthetic(10, 15, 3);
    let p = MgngParams {
        max_edge_age: 1_000_000,
        ..Default::default()
    };
    let init = Init {
        data: &data,
        total_steps: 300,
        seed: 7,
    };
    let mut m = Mgng::new(&p, &init).unwrap();
    assert_eq!(m.n_neurons(), 4);
    assert_eq!(m.n_edges(), 0, "growing models start without edges");
    train(&mut m, &data, 2);
    assert_eq!(m.steps(), 300);
    assert_eq!(m.n_neurons(), 4 + 300 / 20);
    assert_eq!(m.kind(), ModelKind::Mgng);
    let g = m.graph();
    assert_eq!(g.n_neurons(), m.n_neurons());
    assert_eq!(g.n_edges(), m.n_edges());
}

/// The MGNG listing (SPEC §5, lines 6–16), written out on plain vectors and an edge
/// map, independently of `growing::ContextGng`: Euclidean weight term, squared merged
/// distance, win counters, context reset to the first sample, refreshed edge kept at 0.
struct ListingMgng {
    p: MgngParams,
    w: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    e: Vec<f64>,
    edges: std::collections::BTreeMap<(usize, usize), u32>,
    global: Vec<f64>,
    t: u64,
}

fn key(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

fn sq(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

impl ListingMgng {
    fn neighbours(&self, i: usize) -> Vec<usize> {
        self.edges
            .keys()
            .filter_map(|&(a, b)| (a == i).then_some(b).or((b == i).then_some(a)))
            .collect()
    }

    fn step(&mut self, x: &[f64], start: bool) {
        let (a, b) = (self.p.alpha, self.p.beta);
        self.t += 1;
        if start {
            self.global = x.to_vec();
        }
        // (6) winner r and second winner s (lowest index on ties).
        let d: Vec<f64> = (0..self.w.len())
            .map(|n| (1.0 - a) * sq(x, &self.w[n]) + a * sq(&self.global, &self.c[n]))
            .collect();
        let r = (0..d.len()).fold(0, |m, n| if d[n] < d[m] { n } else { m });
        let s = (0..d.len()).filter(|&n| n != r).fold(usize::MAX, |m, n| {
            if m == usize::MAX || d[n] < d[m] {
                n
            } else {
                m
            }
        });
        // (7) next global context from r's values before the update.
        let next: Vec<f64> = self.w[r]
            .iter()
            .zip(&self.c[r])
            .map(|(w, c)| (1.0 - b) * w + b * c)
            .collect();
        // (8–9) edge (r, s) at age 0; (10) win counter.
        self.edges.insert(key(r, s), 0);
        self.e[r] += 1.0;
        // (11) r and all its neighbours toward x and C_t.
        let ct = self.global.clone();
        let mv = |v: &mut Vec<f64>, target: &[f64], eps: f64| {
            for (vi, ti) in v.iter_mut().zip(target) {
                *vi += eps * (ti - *vi);
            }
        };
        mv(&mut self.w[r], x, self.p.eta_bmu);
        mv(&mut self.c[r], &ct, self.p.eta_bmu);
        for n in self.neighbours(r) {
            mv(&mut self.w[n], x, self.p.eta_n);
            mv(&mut self.c[n], &ct, self.p.eta_n);
        }
        // (12) age r's edges except (r, s); (13) expire; (14) drop neurons left without edges.
        for n in self.neighbours(r) {
            if n != s {
                *self.edges.get_mut(&key(r, n)).unwrap() += 1;
            }
        }
        let old: Vec<(usize, usize)> = self
            .edges
            .iter()
            .filter(|(_, &age)| age > self.p.max_edge_age)
            .map(|(&k, _)| k)
            .collect();
        for k in &old {
            self.edges.remove(k);
        }
        let mut gone: Vec<usize> = old
            .iter()
            .flat_map(|&(a, b)| [a, b])
            .filter(|&i| self.neighbours(i).is_empty())
            .collect();
        gone.sort_unstable();
        gone.dedup();
        for &i in gone.iter().rev() {
            self.w.remove(i);
            self.c.remove(i);
            self.e.remove(i);
            self.edges = std::mem::take(&mut self.edges)
                .into_iter()
                .map(|((a, b), age)| ((a - usize::from(a > i), b - usize::from(b > i)), age))
                .collect();
        }
        // (15) insertion between the max-counter neuron q and its max-counter neighbour f.
        if self.t.is_multiple_of(self.p.lambda) {
            let q = (0..self.e.len()).fold(0, |m, n| if self.e[n] > self.e[m] { n } else { m });
            let f = self
                .neighbours(q)
                .into_iter()
                .fold(None, |m: Option<usize>, n| match m {
                    Some(m) if self.e[m] >= self.e[n] => Some(m),
                    _ => Some(n),
                });
            if let Some(f) = f {
                let half = |u: &[f64], v: &[f64]| -> Vec<f64> {
                    u.iter().zip(v).map(|(x, y)| 0.5 * (x + y)).collect()
                };
                let l = self.w.len();
                let (wl, cl) = (half(&self.w[q], &self.w[f]), half(&self.c[q], &self.c[f]));
                self.w.push(wl);
                self.c.push(cl);
                let dl = self.p.delta;
                self.e.push(dl * (self.e[q] + self.e[f]));
                self.edges.remove(&key(q, f));
                self.edges.insert(key(q, l), 0);
                self.edges.insert(key(l, f), 0);
                self.e[q] *= 1.0 - dl;
                self.e[f] *= 1.0 - dl;
            }
        }
        // (16) decay; the context for step t+1.
        for e in &mut self.e {
            *e *= self.p.counter_decay;
        }
        self.global = next;
    }
}

/// MGNG, and γ-GNG with depth 1 and win counters, against the listing above, step by
/// step. (The two share `growing::ContextGng`, so comparing them with each other
/// would only check their parameter plumbing.)
#[test]
fn mgng_step_matches_independent_listing() {
    let data = synthetic(12, 20, 6);
    // Small λ and max age so that insertions and deletions both happen.
    let mp = MgngParams {
        lambda: 7,
        max_edge_age: 6,
        norm: Norm::Euclid,
        ..Default::default()
    };
    let gp = GammaGngParams {
        depth: 1,
        lambda: 7,
        max_edge_age: 6,
        norm: Norm::Euclid,
        insertion: Insertion::WinCounter,
        ..Default::default()
    };
    let w0: Vec<Vec<f64>> = [0, 33, 101, 170]
        .iter()
        .map(|&k| data.sample(k).to_vec())
        .collect();
    let mut m = Mgng::with_neurons(&mp, 6, &w0, &w0).unwrap();
    let mut g = GammaGng::with_neurons(&gp, 6, &w0, &w0).unwrap();
    let mut l = ListingMgng {
        p: mp.clone(),
        w: w0.clone(),
        c: w0.clone(),
        e: vec![0.0; 4],
        edges: Default::default(),
        global: vec![0.0; 6],
        t: 0,
    };
    let mut deleted = false;
    for _ in 0..2 {
        for s in data.iter() {
            let before = l.w.len();
            l.step(s.q, s.is_trajectory_start());
            deleted |= l.w.len() < before;
            m.present(s.q, s.is_trajectory_start());
            g.present(s.q, s.is_trajectory_start());
            let want_edges: Vec<(u32, u32, u32)> = l
                .edges
                .iter()
                .map(|(&(a, b), &age)| (a as u32, b as u32, age))
                .collect();
            for (name, core) in [("MGNG", m.core()), ("γ-GNG K=1", g.core())] {
                let t = l.t;
                let nn = core.neurons();
                assert_eq!(nn.len(), l.w.len(), "{name}: neurons at t = {t}");
                for i in 0..nn.len() {
                    for (got, want) in [(nn.weight(i), &l.w[i]), (nn.contexts(i), &l.c[i])] {
                        for (a, b) in got.iter().zip(want.iter()) {
                            assert!((a - b).abs() < 1e-12, "{name}: neuron {i} at t = {t}");
                        }
                    }
                    assert!(
                        (nn.e[i] - l.e[i]).abs() < 1e-12,
                        "{name}: counter {i} at t = {t}"
                    );
                }
                assert_eq!(
                    core.edges().pairs_with_ages(),
                    want_edges,
                    "{name}: edges at t = {t}"
                );
                for (a, b) in core.context().global.iter().zip(&l.global) {
                    assert!((a - b).abs() < 1e-12, "{name}: global context at t = {t}");
                }
            }
        }
    }
    assert!(l.w.len() > 20, "insertions happened");
    assert!(deleted, "the test should exercise deletion too");
    assert_eq!(g.kind(), ModelKind::GammaGng);
}

#[test]
fn gamma_gng_depth_two_context_by_hand() {
    // 1-D, K = 2, α = 0.3 → α_0 = 0.7, α_1 = 0.3·2/3 = 0.2, α_2 = 0.3·1/3 = 0.1; β = ½.
    let p = GammaGngParams {
        depth: 2,
        alpha: 0.3,
        beta: 0.5,
        eta_bmu: 0.5,
        eta_n: 0.1,
        lambda: 1000,
        counter_decay: 0.5,
        norm: Norm::Euclid,
        ..Default::default()
    };
    // Neuron 0: w = 0, c¹ = 2, c² = 4. Neuron 1: w = 3, c¹ = 3, c² = 3.
    let mut g = GammaGng::with_neurons(
        &p,
        1,
        &[vec![0.0], vec![3.0]],
        &[vec![2.0, 4.0], vec![3.0, 3.0]],
    )
    .unwrap();
    // Start at x = 1: C_1 = C_2 = 1.
    // d_0 = 0.7·1 + 0.2·1 + 0.1·9 = 1.8; d_1 = 0.7·4 + 0.2·4 + 0.1·4 = 4.0 → r = 0.
    g.present(&[1.0], true);
    // C_1 = β c¹ + (1−β) w = 1, C_2 = β c² + (1−β) c¹ = 3 (pre-update).
    let ctx = g.core().context();
    assert_close!(ctx.global_k(1)[0], 1.0);
    assert_close!(ctx.global_k(2)[0], 3.0);
    // r's contexts move toward the old C (1, 1): c¹ = 2 − ½ = 1.5, c² = 4 − 1.5 = 2.5.
    let c0 = g.core().neurons().contexts(0);
    assert_close!(c0[0], 1.5);
    assert_close!(c0[1], 2.5);
    // Next distances at x = 2 with C = (1, 3); w_0 = 0.5; neuron 1 (neighbour) moved by 0.1
    // toward x = 1 and C = (1, 1): w_1 = c_1¹ = c_1² = 2.8.
    let d = g.core().distances(&[2.0]);
    assert_close!(d[0], 0.7 * 2.25 + 0.2 * 0.25 + 0.1 * 0.25);
    assert_close!(d[1], 0.7 * 0.64 + 0.2 * 3.24 + 0.1 * 0.04);
}

#[test]
fn gamma_gng_error_insertion_uses_fritzke_rule() {
    let p = GammaGngParams {
        depth: 1,
        alpha: 0.5,
        beta: 0.5,
        eta_bmu: 0.5,
        eta_n: 0.1,
        lambda: 3,
        counter_decay: 0.5,
        delta: 0.3,
        norm: Norm::Euclid,
        insertion: Insertion::GngError,
        ..Default::default()
    };
    let w = vec![vec![0.0], vec![1.0], vec![2.5], vec![1.5]];
    let c = vec![vec![0.0], vec![1.0], vec![1.0], vec![5.0]];
    let mut g = GammaGng::with_neurons(&p, 1, &w, &c).unwrap();
    // Same winners as the MGNG hand example; errors add the context distance d_r:
    // t=1: e_1 = 0.01 → ·½ = 0.005; t=2: e_2 = 0.18 → 0.09, e_1 = 0.0025;
    // t=3: e_1 = 0.0025 + 0.317025 = 0.319525, e_2 = 0.09 → q = 1, f = 2;
    // e_q = 0.3·0.319525, e_f = 0.3·0.09, e_l = e_q; then ·½.
    g.present(&[0.9], true);
    g.present(&[1.9], false);
    g.present(&[1.0], false);
    let e = &g.core().neurons().e;
    assert_eq!(e.len(), 5);
    assert_close!(e[1], 0.5 * 0.3 * 0.319525);
    assert_close!(e[2], 0.5 * 0.3 * 0.09);
    assert_close!(e[4], 0.5 * 0.3 * 0.319525);
}

#[test]
fn params_out_of_range_name_the_key() {
    let data = synthetic(2, 3, 2);
    let init = Init {
        data: &data,
        total_steps: 6,
        seed: 0,
    };
    let p = MgngParams {
        counter_decay: 1.5,
        ..Default::default()
    };
    match Mgng::new(&p, &init) {
        Err(ParamError::OutOfRange { key, .. }) => assert_eq!(key, "counter_decay"),
        other => panic!("expected OutOfRange, got {other:?}"),
    }
    let p = GammaGngParams {
        depth: 0,
        ..Default::default()
    };
    assert!(matches!(
        GammaGng::new(&p, &init),
        Err(ParamError::OutOfRange { key: "depth", .. })
    ));
    // Too few samples for n0 = 4 distinct starts.
    let tiny = synthetic(1, 3, 2);
    let init = Init {
        data: &tiny,
        total_steps: 3,
        seed: 0,
    };
    assert!(matches!(
        Mgng::new(&Default::default(), &init),
        Err(ParamError::Data(_))
    ));
}

#[test]
fn entropy_alpha_option_starts_at_zero_and_adapts() {
    use sonnplan::sonn::EntropyAlphaParams;
    // Hand case: the four hand neurons, window W = 2. With α = 0 only weights count.
    let p = MgngParams {
        entropy_alpha: Some(EntropyAlphaParams {
            window: 2,
            ..Default::default()
        }),
        ..hand_params()
    };
    let mut m = hand_net(&p);
    assert_eq!(m.core().alpha(), 0.0, "the controller starts from α = 0");
    // Window 1: x = 0.9 twice → neuron 1 (w = 1, then 0.95) wins both: H = 0. The first
    // window has no previous entropy, so α stays 0.
    m.present(&[0.9], true);
    m.present(&[0.9], false);
    assert_eq!(m.core().alpha(), 0.0, "the first window only records H");
    // Window 2: x = 0.9 → neuron 1; x = 2.5 → neuron 2 (w = 2.5, never moved):
    // p = (½, ½), H = ln 2, Δα = 0.9·0 + 0.1·(ln 2 − 0).
    m.present(&[0.9], false);
    m.present(&[2.5], false);
    assert_close!(m.core().alpha(), 0.1 * 2f64.ln());
    // Without the option α stays the preset's constant.
    let mut c = hand_net(&hand_params());
    c.present(&[0.9], true);
    c.present(&[1.9], false);
    assert_close!(c.core().alpha(), 0.5);
}
