//! NG and MNG: ranks and rank-based updates on hand cases, schedules, ties,
//! exact prefix ranking against a full sort, merge context, CHL, no-edge reason.

use crate::support::numeric::{assert_vec, close, random_data};
use sonnplan::sonn::distance::dist2;
use sonnplan::sonn::mng::{Mng, MngParams};
use sonnplan::sonn::ng::{exp_schedule, Ng, NgParams};
use sonnplan::sonn::{Init, Model, ModelKind};

#[test]
fn ng_ranks_and_update_by_hand() {
    // w = (0, 1, 3) in 1-D, x = 0.9: d² = 0.81, 0.01, 4.41 → ranks k = 1, 0, 2.
    // T = 2, t = 1: ε = 0.5·(0.05/0.5)^(1/2) = 0.15811388, λ = 1·(0.1/1)^(1/2) = 0.31622777.
    // factors: k=0 → 1, k=1 → e^(−3.16227766) = 0.04232921, k=2 → e^(−6.32455532) = 0.00179176.
    // w1 = 1 + 0.15811388·(−0.1) = 0.98418861
    // w0 = 0 + 0.15811388·0.04232921·0.9 = 0.00602355
    // w2 = 3 + 0.15811388·0.00179176·(−2.1) = 2.99940506
    let p = NgParams {
        eps_i: 0.5,
        eps_f: 0.05,
        lambda_i: 1.0,
        lambda_f: 0.1,
        ..NgParams::default()
    };
    let mut ng = Ng::from_weights(&p, 1, &[0.0, 1.0, 3.0], 2, 0).unwrap();
    ng.present(&[0.9], true);
    assert_eq!(ng.last_bmu(), Some(1));
    assert_vec(
        ng.graph().weights(),
        &[0.00602355, 0.98418861, 2.99940506],
        1e-8,
        "weights",
    );
    assert_eq!(ng.steps(), 1);
}

#[test]
fn ng_ties_rank_by_lowest_index() {
    // x = 0 is equidistant from neurons 0 (w = 1) and 1 (w = −1): 0 gets rank 0, 1 rank 1.
    // ε = 0.5 and λ = 1 constant: w0 → 1 − 0.5 = 0.5, w1 → −1 + 0.5·e^-1 = −0.81606028.
    let p = NgParams {
        eps_i: 0.5,
        eps_f: 0.5,
        lambda_i: 1.0,
        lambda_f: 1.0,
        ..NgParams::default()
    };
    let mut ng = Ng::from_weights(&p, 1, &[1.0, -1.0, 5.0], 10, 0).unwrap();
    ng.present(&[0.0], true);
    assert_eq!(ng.last_bmu(), Some(0));
    let w = ng.graph().weights().to_vec();
    assert!(
        close(w[0], 0.5, 1e-12) && close(w[1], -0.81606028, 1e-8),
        "{w:?}"
    );
}

#[test]
fn ng_schedules() {
    // t = 0 → initial; t = T/2 → geometric mean; t = T → final.
    assert!(close(exp_schedule(0.5, 0.005, 0, 100), 0.5, 1e-15));
    assert!(close(exp_schedule(0.5, 0.005, 50, 100), 0.05, 1e-15));
    assert!(close(
        exp_schedule(10.0, 0.01, 50, 100),
        0.1f64.sqrt(),
        1e-14
    ));
    assert!(close(exp_schedule(10.0, 0.01, 100, 100), 0.01, 1e-15));
    let d = NgParams::default();
    assert_eq!(
        (d.n_neurons, d.eps_i, d.eps_f, d.lambda_i, d.lambda_f, d.chl),
        (10_000, 0.5, 0.005, 10.0, 0.01, false)
    );
}

#[test]
fn ng_prefix_ranking_equals_a_full_sort() {
    // λ small enough that the exact prefix (exp(−k/λ) ≠ 0) is shorter than M.
    let data = random_data(2, 4, 50, 3);
    let p = NgParams {
        n_neurons: 150,
        lambda_i: 0.15,
        lambda_f: 0.01,
        ..NgParams::default()
    };
    let total = data.n_samples() as u64;
    let init = Init {
        data: &data,
        total_steps: total,
        seed: 6,
    };
    let mut ng = Ng::new(&p, &init).unwrap();
    assert!(ng.core.active_ranks(0.15) < 150);
    let mut w: Vec<Vec<f64>> = (0..150).map(|i| ng.core.vector(0, i).to_vec()).collect();
    for (t, s) in data.iter().enumerate() {
        let t = t as u64 + 1;
        let eps = exp_schedule(0.5, 0.005, t, total);
        let lambda = exp_schedule(0.15, 0.01, t, total);
        let mut order: Vec<usize> = (0..150).collect();
        order.sort_by(|&a, &b| {
            dist2(s.q, &w[a])
                .total_cmp(&dist2(s.q, &w[b]))
                .then(a.cmp(&b))
        });
        for (k, &i) in order.iter().enumerate() {
            let g = eps * (-(k as f64) / lambda).exp();
            for (v, x) in w[i].iter_mut().zip(s.q) {
                *v += g * (x - *v);
            }
        }
        ng.present(s.q, s.is_trajectory_start());
        assert_eq!(ng.last_bmu(), Some(order[0]));
    }
    // Bit-identical: the skipped ranks had a factor of exactly 0.
    assert_eq!(ng.graph().weights(), w.concat().as_slice());
}

#[test]
fn ng_truncation_stops_early() {
    let p = NgParams {
        rank_cutoff: 1e-9,
        ..NgParams::default()
    };
    let ng = Ng::from_weights(&p, 1, &vec![0.0; 1000], 10, 0).unwrap();
    // exp(−k/10) < 1e-9 ⇔ k > 207.2
    assert_eq!(ng.core.active_ranks(10.0), 208);
    let exact = Ng::from_weights(&NgParams::default(), 1, &vec![0.0; 10_000], 10, 0).unwrap();
    // Exact: every rank whose factor is a non-zero f64 (k/λ up to ≈ 745.13).
    let k0 = exact.core.active_ranks(10.0);
    assert!((-((k0 - 1) as f64) / 10.0).exp() > 0.0 && (-(k0 as f64) / 10.0).exp() == 0.0);
}

#[test]
fn ng_without_chl_has_no_edges_and_says_why() {
    let data = random_data(1, 2, 10, 2);
    let init = Init {
        data: &data,
        total_steps: 20,
        seed: 0,
    };
    let p = NgParams {
        n_neurons: 8,
        ..NgParams::default()
    };
    let mut ng = Ng::new(&p, &init).unwrap();
    for s in data.iter() {
        ng.present(s.q, s.is_trajectory_start());
    }
    assert_eq!(ng.n_edges(), 0);
    assert_eq!(ng.graph().n_edges(), 0);
    assert!(ng.no_edges_reason().unwrap().contains("chl"));
    assert_eq!(ng.kind(), ModelKind::Ng);
    // With CHL: edges appear and the reason is gone.
    let mut chl = Ng::new(
        &NgParams {
            chl: true,
            ..p.clone()
        },
        &init,
    )
    .unwrap();
    for s in data.iter() {
        chl.present(s.q, s.is_trajectory_start());
    }
    assert!(chl.n_edges() > 0);
    assert_eq!(chl.n_edges(), chl.graph().n_edges());
    assert_eq!(chl.no_edges_reason(), None);
}

#[test]
fn chl_connects_the_two_best_and_ages_out() {
    // 1-D, w = (0, 1, 10), ε tiny so weights barely move; max age 1 (T_i = T_f = 1).
    let p = NgParams {
        eps_i: 1e-9,
        eps_f: 1e-9,
        chl: true,
        age_i: 1.0,
        age_f: 1.0,
        ..NgParams::default()
    };
    let mut ng = Ng::from_weights(&p, 1, &[0.0, 1.0, 10.0, 11.0], 10, 0).unwrap();
    ng.present(&[0.1], true); // s1 = 0, s2 = 1 → edge (0,1) age 0
    assert_eq!(ng.graph().edges(), &[[0, 1]]);
    ng.present(&[10.1], false); // s1 = 2, s2 = 3 → edge (2,3)
    assert_eq!(ng.graph().edges(), &[[0, 1], [2, 3]]);
    ng.present(&[0.4], false); // s1 = 0, s2 = 1: refresh (0,1)
    ng.present(&[0.2], false); // again
    assert_eq!(ng.n_edges(), 2);
    // x = 5.6: |x−10| = 4.4 < |x−1| = 4.6 → s1 = 2, s2 = 1: new edge (1,2);
    // the other edge of s1, (2,3), ages to 1 (kept: not > 1).
    ng.present(&[5.6], false);
    assert_eq!(ng.graph().edges(), &[[0, 1], [1, 2], [2, 3]]);
    ng.present(&[5.6], false); // (2,3) ages to 2 > 1: removed
    assert_eq!(ng.graph().edges(), &[[0, 1], [1, 2]]);
}

fn mng_1d() -> Mng {
    // w = c = (0, 1), α = β = 0.5, ε = 0.5 and λ = 1 constant.
    let p = MngParams {
        eps_i: 0.5,
        eps_f: 0.5,
        lambda_i: 1.0,
        lambda_f: 1.0,
        alpha: 0.5,
        beta: 0.5,
        ..MngParams::default()
    };
    Mng::from_weights(&p, 1, &[0.0, 1.0], 10, 10, 0).unwrap()
}

#[test]
fn mng_two_steps_by_hand() {
    let mut m = mng_1d();
    // Step 1, trajectory start: C := 0.2. d = ½(x−w)² + ½(C−c)² = 0.04, 0.64 → ranks 0, 1.
    // g = 0.5, 0.5·e^-1 = 0.18393972.
    // w0 = c0 = 0.1; w1 = c1 = 1 − 0.18393972·0.8 = 0.85284822. Next C = ½·0 + ½·0 = 0.
    m.present(&[0.2], true);
    assert_eq!(m.last_bmu(), Some(0));
    assert_vec(m.core.neuron(0), &[0.1, 0.1], 1e-12, "neuron 0");
    assert_vec(
        m.core.neuron(1),
        &[0.85284822, 0.85284822],
        1e-8,
        "neuron 1",
    );
    assert_vec(&m.ctx.global, &[0.0], 1e-15, "C after step 1");
    // Step 2, x = 0.6, C = 0: d = 0.13, 0.39564116 → neuron 0 wins (a plain NG would pick 1).
    // w0 = 0.1 + 0.5·0.5 = 0.35, c0 = 0.1 + 0.5·(0 − 0.1) = 0.05
    // w1 = 0.85284822 − 0.18393972·0.25284822 = 0.80633939
    // c1 = 0.85284822 − 0.18393972·0.85284822 = 0.69597556
    // Next C = ½·0.1 + ½·0.1 = 0.1 (pre-update winner values).
    m.present(&[0.6], false);
    assert_eq!(m.last_bmu(), Some(0));
    assert_vec(m.core.neuron(0), &[0.35, 0.05], 1e-12, "neuron 0");
    assert_vec(
        m.core.neuron(1),
        &[0.80633939, 0.69597556],
        1e-8,
        "neuron 1",
    );
    assert_vec(&m.ctx.global, &[0.1], 1e-15, "C after step 2");
    // Step 3 starts a trajectory: C := x (0.9), not the carried 0.1. Winner's context
    // moves by 0.5·(0.9 − c_b).
    let c_pre: Vec<f64> = (0..2).map(|i| m.core.neuron(i)[1]).collect();
    m.present(&[0.9], true);
    let b = m.last_bmu().unwrap();
    assert!(close(
        m.core.neuron(b)[1] - c_pre[b],
        0.5 * (0.9 - c_pre[b]),
        1e-12
    ));
    assert_eq!(m.kind(), ModelKind::Mng);
    assert!(m.no_edges_reason().is_some());
}

#[test]
fn mng_defaults_and_key_checks() {
    let d = MngParams::default();
    assert_eq!((d.alpha, d.beta, d.n_neurons), (0.3, 0.7, 10_000));
    assert!(toml::from_str::<MngParams>("alpha = 0.3\ngamma = 1").is_err());
    let bad = MngParams {
        beta: 1.5,
        ..MngParams::default()
    };
    match bad.validate() {
        Err(sonnplan::sonn::ParamError::OutOfRange { key, .. }) => assert_eq!(key, "beta"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn zero_total_steps_is_an_error_naming_runs() {
    let data = random_data(1, 2, 10, 2);
    let init = Init {
        data: &data,
        total_steps: 0,
        seed: 0,
    };
    let p = NgParams {
        n_neurons: 4,
        ..NgParams::default()
    };
    match Ng::new(&p, &init) {
        Err(sonnplan::sonn::ParamError::OutOfRange { key, .. }) => assert_eq!(key, "runs"),
        other => panic!("{other:?}"),
    }
    let sp = sonnplan::sonn::som::SomParams {
        rows: 2,
        cols: 2,
        ..Default::default()
    };
    assert!(sonnplan::sonn::som::Som::new(&sp, &init).is_err());
}
