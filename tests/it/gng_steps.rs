//! GNG steps computed by hand (SPEC §4), for both variants, plus the growth rules.

use crate::support;
use sonnplan::sonn::distance::Norm;
use sonnplan::sonn::gng::{Gng, GngParams, GngVariant};
use sonnplan::sonn::Model;

fn small(variant: GngVariant) -> GngParams {
    GngParams {
        variant,
        start_size: 3,
        eta_bmu: 0.5,
        eta_n: 0.1,
        lambda: 2,
        error_decay: 0.5,
        delta: 0.5,
        max_edge_age: 1,
        max_nodes: None,
        norm: Norm::Euclid,
        blocked: 0,
        block_second: false,
    }
}

fn w(g: &Gng) -> Vec<f64> {
    (0..g.n_neurons()).map(|i| g.weight(i)[0]).collect()
}

fn close(a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() < 1e-12, "{a:?} vs {b:?}");
    }
}

#[test]
fn fritzke_by_hand() {
    // 1-D, weights [0, 1, 3]; ε_b 0.5, ε_n 0.1, λ 2, d 0.5, α 0.5, a_max 1.
    let mut g = Gng::with_weights(
        &small(GngVariant::Fritzke),
        &[vec![0.0], vec![1.0], vec![3.0]],
        0,
    )
    .unwrap();
    // t=1, x=0.2: D = 0.2, 0.8, 2.8 → s1=0, s2=1. e0 += 0.2² = 0.04; w0 = 0.1;
    // edge {0,1} created at age 0; decay → e0 = 0.02.
    g.present(&[0.2], true);
    close(&w(&g), &[0.1, 1.0, 3.0]);
    close(g.errors(), &[0.02, 0.0, 0.0]);
    assert_eq!(g.edges_with_ages(), vec![(0, 1, 0)]);
    // t=2, x=2.6: D = 2.5, 1.6, 0.4 → s1=2, s2=1. e2 += 0.16; w2 = 2.8; edge {1,2}:0.
    // t mod λ = 0: q = 2 (0.16), f = 1. e2 = 0.08, e1 = 0, new r=3 at (2.8+1)/2 = 1.9
    // with e3 = e2 = 0.08; {1,2} → {2,3},{1,3}. Decay: [0.01, 0, 0.04, 0.04].
    g.present(&[2.6], false);
    close(&w(&g), &[0.1, 1.0, 2.8, 1.9]);
    close(g.errors(), &[0.01, 0.0, 0.04, 0.04]);
    assert_eq!(g.edges_with_ages(), vec![(0, 1, 0), (1, 3, 0), (2, 3, 0)]);
    // t=3, x=1.2: D = 1.1, 0.2, 1.6, 0.7 → s1=1, s2=3. Age s1's edges: {0,1}:1, {1,3}:1.
    // e1 += 0.04; w1 = 1.1; neighbours: w0 = 0.1 + 0.1·1.1 = 0.21, w3 = 1.9 − 0.07 = 1.83.
    // {1,3} → 0. Nothing older than 1. Decay: [0.005, 0.02, 0.02, 0.02].
    g.present(&[1.2], false);
    close(&w(&g), &[0.21, 1.1, 2.8, 1.83]);
    close(g.errors(), &[0.005, 0.02, 0.02, 0.02]);
    assert_eq!(g.edges_with_ages(), vec![(0, 1, 1), (1, 3, 0), (2, 3, 0)]);
    // t=4, x=1.2: D = 0.99, 0.1, 1.6, 0.63 → s1=1, s2=3. Ages {0,1}:2, {1,3}:1.
    // e1 += 0.01 → 0.03; w1 = 1.15; w0 = 0.21 + 0.099 = 0.309; w3 = 1.83 − 0.063 = 1.767.
    // {1,3} → 0. {0,1} (age 2 > 1) expires; neuron 0 lost its last edge → deleted, so
    // old 1,2,3 become 0,1,2. Insertion: q = 0 (0.03), f = 2 (its only neighbour, 0.02):
    // e_q = 0.015, e_f = 0.01, r = 3 at (1.15 + 1.767)/2 = 1.4585, e_r = 0.015.
    // Decay: [0.0075, 0.01, 0.005, 0.0075].
    g.present(&[1.2], false);
    close(&w(&g), &[1.15, 2.8, 1.767, 1.4585]);
    close(g.errors(), &[0.0075, 0.01, 0.005, 0.0075]);
    assert_eq!(g.edges_with_ages(), vec![(0, 3, 0), (1, 2, 0), (2, 3, 0)]);
    assert_eq!(g.deleted(), 1);
    assert_eq!(g.steps(), 4);
}

#[test]
fn neupy_by_hand() {
    let mut g = Gng::with_weights(
        &small(GngVariant::NeupyCompat),
        &[vec![0.0], vec![1.0], vec![3.0]],
        0,
    )
    .unwrap();
    // t=1, x=0.2: s1=0, s2=1. e0 += 0.2 (not squared); w0 = 0.1 (moves first);
    // {0,1} created at 0, then as a neighbour: age 0 < 1 → age 1, w1 = 1 − 0.08 = 0.92.
    // Decay: e0 = 0.1.
    g.present(&[0.2], true);
    close(&w(&g), &[0.1, 0.92, 3.0]);
    close(g.errors(), &[0.1, 0.0, 0.0]);
    assert_eq!(g.edges_with_ages(), vec![(0, 1, 1)]);
    // t=2, x=2.6: D = 2.5, 1.68, 0.4 → s1=2, s2=1. e2 += 0.4; w2 = 2.8; {1,2}:0 → 1,
    // w1 = 0.92 + 0.168 = 1.088. Insert: q=2, f=1, e2 = 0.2, e1 = 0, r=3 at 1.944, e_r = 0.
    // Decay: [0.05, 0, 0.1, 0].
    g.present(&[2.6], false);
    close(&w(&g), &[0.1, 1.088, 2.8, 1.944]);
    close(g.errors(), &[0.05, 0.0, 0.1, 0.0]);
    assert_eq!(g.edges_with_ages(), vec![(0, 1, 1), (1, 3, 0), (2, 3, 0)]);
    // t=3, x=1.2: D = 1.1, 0.112, 1.6, 0.744 → s1=1, s2=3. e1 += 0.112; w1 = 1.144;
    // {1,3} refreshed to 0. Neighbours: 0 has age 1 ≥ 1 → edge removed, neuron 0 now
    // isolated → deleted (not moved); 3: age → 1, w3 = 1.944 − 0.0744 = 1.8696.
    // Old 1,2,3 → 0,1,2. Decay: [0.056, 0.05, 0].
    g.present(&[1.2], false);
    close(&w(&g), &[1.144, 2.8, 1.8696]);
    close(g.errors(), &[0.056, 0.05, 0.0]);
    assert_eq!(g.edges_with_ages(), vec![(0, 2, 1), (1, 2, 0)]);
    assert_eq!(g.deleted(), 1);
}

#[test]
fn euclid_cos_selects_by_angle_term() {
    // x = (1, 0). w0 = (0, 1): ‖·‖ = √2 ≈ 1.414, + (1 − 0) = 2.414.
    // w1 = (2.5, 0): ‖·‖ = 1.5, cos term 0 → 1.5. Under euclid w0 (1.414) wins,
    // under euclid+cos w1 wins. s1 gets the edge to s2 either way; check s1 by its error.
    for (norm, winner, err) in [
        (Norm::Euclid, 0usize, 2.0),
        (Norm::EuclidCos, 1usize, 1.5 * 1.5),
    ] {
        let p = GngParams {
            norm,
            start_size: 2,
            lambda: 1000,
            error_decay: 1.0,
            ..GngParams::default()
        };
        let mut g = Gng::with_weights(&p, &[vec![0.0, 1.0], vec![2.5, 0.0]], 0).unwrap();
        g.present(&[1.0, 0.0], true);
        assert!(
            (g.error(winner) - err).abs() < 1e-12,
            "{norm:?}: {:?}",
            g.errors()
        );
        assert_eq!(g.error(1 - winner), 0.0);
    }
}

#[test]
fn blocking_bars_recent_winner_from_bmu_only() {
    // B = 1: the same sample twice; the second time neuron 0 is blocked, so 1 wins
    // and 0 is s2 (still allowed as second).
    let p = GngParams {
        norm: Norm::Euclid,
        blocked: 1,
        start_size: 3,
        lambda: 1000,
        error_decay: 1.0,
        ..GngParams::default()
    };
    let mut g = Gng::with_weights(&p, &[vec![0.0], vec![1.0], vec![5.0]], 0).unwrap();
    g.present(&[0.0], true); // s1 = 0 (d 0), s2 = 1
    g.present(&[0.0], false); // 0 blocked: s1 = 1 (d 1), s2 = 0
    assert!((g.error(1) - 1.0).abs() < 1e-12, "{:?}", g.errors());
    assert_eq!(g.edges_with_ages(), vec![(0, 1, 0)]);
}

#[test]
fn insertion_skipped_when_q_has_no_neighbour() {
    // x exactly on w2: every error stays 0, so q = neuron 0 (lowest index), which is
    // unconnected → no insertion at t = λ = 1.
    let p = GngParams {
        norm: Norm::Euclid,
        lambda: 1,
        ..GngParams::default()
    };
    let mut g = Gng::with_weights(&p, &[vec![0.0], vec![1.0], vec![5.0], vec![6.0]], 0).unwrap();
    g.present(&[5.0], true);
    assert_eq!(g.n_neurons(), 4);
    // Next sample gives neuron 2 an error; q = 2 has neighbour 3 → insertion at 5.5.
    g.present(&[5.2], false);
    assert_eq!(g.n_neurons(), 5);
    assert!((g.weight(4)[0] - 0.5 * (g.weight(2)[0] + g.weight(3)[0])).abs() < 1e-12);
    assert_eq!(g.edge_age(2, 3), None);
    assert_eq!(g.edge_age(2, 4), Some(0));
    assert_eq!(g.edge_age(3, 4), Some(0));
}

#[test]
fn max_nodes_caps_growth() {
    let data = support::synthetic(10, 20, 3);
    let p = GngParams {
        max_nodes: Some(7),
        ..GngParams::default()
    };
    let init = sonnplan::sonn::Init {
        data: &data,
        total_steps: 200,
        seed: 5,
    };
    let mut g = Gng::new(&p, &init).unwrap();
    sonnplan::sonn::trainer::train(&mut g, &data, 1, &Default::default()).unwrap();
    assert!(g.n_neurons() <= 7);
}

#[test]
fn neuron_count_formula_without_deletions() {
    // 4 + ⌊R·N/λ⌋, for both variants, R = 2, N = 37·11 = 407 (⌊814/20⌋ = 40).
    let data = support::synthetic(37, 11, 9);
    for variant in [GngVariant::Fritzke, GngVariant::NeupyCompat] {
        let p = GngParams {
            variant,
            max_edge_age: 1_000_000, // no expiry → no deletion
            ..GngParams::default()
        };
        let init = sonnplan::sonn::Init {
            data: &data,
            total_steps: 814,
            seed: 2,
        };
        let mut g = Gng::new(&p, &init).unwrap();
        sonnplan::sonn::trainer::train(&mut g, &data, 2, &Default::default()).unwrap();
        assert_eq!(g.deleted(), 0);
        assert_eq!(g.n_neurons(), 4 + 814 / 20, "{variant:?}");
        assert_eq!(g.steps(), 814);
    }
    // With the paper's a_max, the count is the formula minus the reported deletions.
    let init = sonnplan::sonn::Init {
        data: &data,
        total_steps: 814,
        seed: 2,
    };
    let mut g = Gng::new(&GngParams::default(), &init).unwrap();
    sonnplan::sonn::trainer::train(&mut g, &data, 2, &Default::default()).unwrap();
    assert_eq!(g.n_neurons() as u64, 4 + 814 / 20 - g.deleted());
}

#[test]
fn params_out_of_range_name_the_key() {
    let p = GngParams {
        eta_bmu: 1.5,
        ..GngParams::default()
    };
    let e = p.validate().unwrap_err().to_string();
    assert!(e.contains("eta_bmu"), "{e}");
}

#[test]
fn block_second_option_bars_blocked_from_s2() {
    // As above with block_second: the second time 0 is blocked for both roles,
    // so s1 = 1 and s2 = 2 (d 5) instead of 0.
    let p = GngParams {
        norm: Norm::Euclid,
        blocked: 1,
        block_second: true,
        start_size: 3,
        lambda: 1000,
        error_decay: 1.0,
        ..GngParams::default()
    };
    let mut g = Gng::with_weights(&p, &[vec![0.0], vec![1.0], vec![5.0]], 0).unwrap();
    g.present(&[0.0], true);
    g.present(&[0.0], false);
    assert_eq!(g.edges_with_ages(), vec![(0, 1, 1), (1, 2, 0)]);
}
