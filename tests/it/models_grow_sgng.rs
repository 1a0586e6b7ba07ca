//! SGNG (SPEC §7, reconstructed): portion selection, segment distance, edges,
//! deletion, insertion and the planning graph on hand-computed cases.

use sonnplan::data::Dataset;
use sonnplan::sonn::sgng::{planning_edges, portion_tau, Sgng, SgngParams, TemporalAging};
use sonnplan::sonn::{Init, Model, ModelKind};

use crate::assert_close;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

fn v2(x: f64, y: f64) -> Vec<f64> {
    vec![x, y]
}

#[test]
fn portion_tau_straight_vs_bent() {
    // Straight 1-D run 0,1,2,3,4: chord = arc for every τ → τ = 4 (history limit).
    let s: Vec<Vec<f64>> = (0..5).map(|k| vec![k as f64]).collect();
    let h: Vec<&[f64]> = s.iter().map(|v| v.as_slice()).collect();
    assert_eq!(portion_tau(&h, 0.99, 8), 4);
    // ... and τ_max caps it.
    assert_eq!(portion_tau(&h, 0.99, 3), 3);
    // Right-angle bend (0,0),(1,0),(2,0),(2,1): τ = 2 has chord √2 over arc 2 → 0.707 < 0.99.
    let b = [v2(0., 0.), v2(1., 0.), v2(2., 0.), v2(2., 1.)];
    let h: Vec<&[f64]> = b.iter().map(|v| v.as_slice()).collect();
    assert_eq!(portion_tau(&h, 0.99, 8), 1);
    // A slight bend (3, 0.1): τ = 2: 2.00250/2.00499 = 0.99876; τ = 3: 3.00167/3.00499 =
    // 0.99889, both ≥ 0.99 → τ = 3.
    let b = [v2(0., 0.), v2(1., 0.), v2(2., 0.), v2(3., 0.1)];
    let h: Vec<&[f64]> = b.iter().map(|v| v.as_slice()).collect();
    assert_eq!(portion_tau(&h, 0.99, 8), 3);
    // With ρ = 0.999 the same bend stops at τ = 1.
    assert_eq!(portion_tau(&h, 0.999, 8), 1);
}

#[test]
fn segment_distance_by_hand() {
    let p = SgngParams::default();
    // S0 (0,0)→(2,0), S1 reversed (2,0)→(0,0).
    let s =
        Sgng::with_segments(&p, 2, &[(v2(0., 0.), v2(2., 0.)), (v2(2., 0.), v2(0., 0.))]).unwrap();
    // Portion (1,1)→(1,3): m_P = (1,2), u = (0,2); d_close = 2, perpendicular → d_par = 1,
    // scale ½‖u‖ = 1 → d = 3 for both directions.
    let d = s.distances(&[1., 1.], &[1., 3.]);
    assert_close!(d[0], 3.0);
    assert_close!(d[1], 3.0);
    // Portion (0,1)→(2,1): m_P = (1,1), d_close = 1; S0 parallel → 1; S1 antiparallel:
    // d_par = 2 → 1 + 1·2 = 3.
    let d = s.distances(&[0., 1.], &[2., 1.]);
    assert_close!(d[0], 1.0);
    assert_close!(d[1], 3.0);
    // Undirected option: antiparallel counts as parallel.
    let pu = SgngParams {
        directed: false,
        ..p.clone()
    };
    let s = Sgng::with_segments(
        &pu,
        2,
        &[(v2(0., 0.), v2(2., 0.)), (v2(2., 0.), v2(0., 0.))],
    )
    .unwrap();
    let d = s.distances(&[0., 1.], &[2., 1.]);
    assert_close!(d[1], 1.0);
    // Fixed scale option: d = d_close + 0.5·d_par = 2 + 0.5.
    let pf = SgngParams {
        parallel_scale: Some(0.5),
        ..p
    };
    let s = Sgng::with_segments(
        &pf,
        2,
        &[(v2(0., 0.), v2(2., 0.)), (v2(5., 5.), v2(6., 5.))],
    )
    .unwrap();
    assert_close!(s.distances(&[1., 1.], &[1., 3.])[0], 2.5);
}

fn hand_params() -> SgngParams {
    SgngParams {
        eta_bmu: 0.5,
        eta_n: 0.1,
        lambda: 1000,
        error_decay: 0.5,
        delta: 0.3,
        ..Default::default()
    }
}

#[test]
fn sgng_steps_topological_and_temporal_edges() {
    // S0 (0,0)→(1,0), S1 (0,1)→(1,1), S2 (5,5)→(6,5).
    let segs = [
        (v2(0., 0.), v2(1., 0.)),
        (v2(0., 1.), v2(1., 1.)),
        (v2(5., 5.), v2(6., 5.)),
    ];
    for aging in [TemporalAging::OnNewLink, TemporalAging::EveryWin] {
        let p = SgngParams {
            temporal_aging: aging,
            ..hand_params()
        };
        let mut s = Sgng::with_segments(&p, 2, &segs).unwrap();
        // t = 1: the trajectory's first sample has no portion: nothing moves.
        s.present(&[0., 0.1], true);
        assert_eq!(s.last_tau(), 0);
        assert!(s.topological().is_empty());
        // t = 2: portion (0,0.1)→(1,0.1), m_P = (0.5,0.1), u = (1,0), scale ½:
        // d = (0.1, 0.9, √49.01) → s1 = S0, s2 = S1.
        s.present(&[1., 0.1], false);
        assert_eq!(s.last_tau(), 1);
        // S0's nodes move halfway to p⁻ and p⁺: a = (0,0.05), b = (1,0.05); S1 was not a
        // neighbour yet and stays.
        assert_eq!(s.a(0), v2(0., 0.05));
        assert_eq!(s.b(0), v2(1., 0.05));
        assert_eq!(s.a(1), v2(0., 1.));
        // e_0 = 0.1² · ½ = 0.005.
        assert_close!(s.errors()[0], 0.005);
        assert_eq!(s.topological(), vec![(0, 1, 0)]);
        assert!(s.temporal().is_empty(), "no previous BMLS at the start");
        // t = 3: x = (1,1); τ = 2 fails (chord 1.345 < 0.99·1.9) → portion (1,0.1)→(1,1),
        // m_P = (1,0.55), u = (0,0.9), scale 0.45, both segments perpendicular:
        // d_0 = √0.5 + 0.45 = 1.157107, d_1 = √0.4525 + 0.45 = 1.122681 → s1 = S1, s2 = S0.
        let d = s.distances(&[1., 0.1], &[1., 1.]);
        assert_close!(d[0], 1.157107);
        assert_close!(d[1], 1.122681);
        s.present(&[1., 1.], false);
        assert_eq!(s.last_tau(), 1);
        // S1: a = (0,1) + ½((1,0.1) − (0,1)) = (0.5,0.55), b = (1,1).
        // S0 is a topological neighbour now: a = (0,0.05) + 0.1·(1,0.05) = (0.1,0.055),
        // b = (1,0.05) + 0.1·(0,0.95) = (1,0.145).
        assert!(close(s.a(1)[0], 0.5) && close(s.a(1)[1], 0.55));
        assert!(close(s.a(0)[0], 0.1) && close(s.a(0)[1], 0.055));
        assert!(close(s.b(0)[0], 1.0) && close(s.b(0)[1], 0.145));
        // e_1 = 1.122681² · ½ = 0.630206, e_0 = 0.0025.
        assert_close!(s.errors()[1], 0.630206);
        assert_close!(s.errors()[0], 0.0025);
        // (0,1) aged to 1 and refreshed to 0; temporal S0 → S1 created at 0.
        assert_eq!(s.topological(), vec![(0, 1, 0)]);
        assert_eq!(s.temporal(), vec![(0, 1, 0)]);
        // t = 4: x = (1,2); τ = 2 (chord 1.9 = arc 1.9), τ = 3 fails → portion (1,0.1)→(1,2).
        // S1 wins again (d_1 = 0.686 < d_0 = 1.907): no new temporal link.
        s.present(&[1., 2.], false);
        assert_eq!(s.last_tau(), 2);
        assert_eq!(s.topological(), vec![(0, 1, 0)]);
        let age = match aging {
            TemporalAging::OnNewLink => 0,
            TemporalAging::EveryWin => 1,
        };
        assert_eq!(s.temporal(), vec![(0, 1, age)]);
    }
}

/// Three horizontal segments that never move (ε = 0): S0 at y = 0, S1 at y = 1, S2 at y = 3.
/// Two-sample trajectories at height y give the portion (0,y)→(1,y): d_par = 0 and
/// d = |y − y_S|; a fresh trajectory has no previous BMLS, so no temporal edges.
fn still(p: SgngParams) -> Sgng {
    let p = SgngParams {
        eta_bmu: 0.0,
        eta_n: 0.0,
        ..p
    };
    Sgng::with_segments(
        &p,
        2,
        &[
            (v2(0., 0.), v2(1., 0.)),
            (v2(0., 1.), v2(1., 1.)),
            (v2(0., 3.), v2(1., 3.)),
        ],
    )
    .unwrap()
}

fn traj(s: &mut Sgng, y: f64) {
    s.present(&[0., y], true);
    s.present(&[1., y], false);
}

#[test]
fn sgng_deletes_segments_that_lost_their_last_connection() {
    let mut s = still(SgngParams {
        max_edge_age: 0,
        ..hand_params()
    });
    traj(&mut s, 0.2); // d = (0.2, 0.8, 2.8): S0, S1 → topo (0,1)
    traj(&mut s, 2.2); // d = (2.2, 1.2, 0.8): S2, S1 → topo (1,2)
    assert_eq!(s.topological(), vec![(0, 1, 0), (1, 2, 0)]);
    assert_eq!(s.n_neurons(), 6);
    // y = 1.4: d = (1.4, 0.4, 1.6): S1 wins, S0 second. S1's edges age to 1, (0,1) is
    // refreshed to 0, (1,2) has age 1 > 0 → removed; S2 has no connection left → deleted
    // with its two nodes.
    traj(&mut s, 1.4);
    assert_eq!(s.n_segments(), 2);
    assert_eq!(s.n_neurons(), 4);
    assert_eq!(s.deleted_neurons(), 2);
    assert_eq!(s.topological(), vec![(0, 1, 0)]);
    assert_eq!(s.a(1), v2(0., 1.));
    // Errors with ζ = ½, counting skipped first samples as steps:
    // e_0: 0.04 at t = 2, then ·½ at t = 2..6 → 0.04/2⁵; e_1: 0.16 at t = 6 → 0.08.
    assert_close!(s.errors()[0], 0.04 / 32.0);
    assert_close!(s.errors()[1], 0.08);
}

#[test]
fn sgng_insertion_creates_a_segment_with_two_nodes() {
    let mut s = still(SgngParams {
        lambda: 4,
        ..hand_params()
    });
    traj(&mut s, 0.2); // t = 1, 2: e_0 = 0.04 → 0.02 → 0.01 at t = 3
    traj(&mut s, 2.2); // t = 4: e_2 = 0.64; insertion before the decay
                       // q = S2 (0.64), f = its only topological neighbour S1 (e = 0).
                       // New S3: a = ½((0,3)+(0,1)) = (0,2), b = (1,2). e_q = 0.3·0.64 = 0.192 = e_l, e_f = 0;
                       // then ·½.
    assert_eq!(s.n_segments(), 4);
    assert_eq!(s.n_neurons(), 8);
    assert_eq!(s.a(3), v2(0., 2.));
    assert_eq!(s.b(3), v2(1., 2.));
    assert_close!(s.errors()[2], 0.096);
    assert_close!(s.errors()[3], 0.096);
    assert_close!(s.errors()[1], 0.0);
    // (1,2) replaced by (1,3) and (2,3).
    assert_eq!(s.topological(), vec![(0, 1, 0), (1, 3, 0), (2, 3, 0)]);
}

#[test]
fn planning_graph_construction() {
    // Pure construction: S0 (0,0)→(1,0), S1 (0,1)→(1,1); nodes a0 = 0, b0 = 1, a1 = 2, b1 = 3.
    let a = [v2(0., 0.), v2(0., 1.)];
    let b = [v2(1., 0.), v2(1., 1.)];
    // Topological S0–S1: a0–a1 and b0–b1 both at distance 1 → the first (aa) = (0,2).
    // Temporal S1 → S0: (b1, a0) = (3, 0).
    let e = planning_edges(&a, &b, &[[0, 1]], &[(1, 0)]);
    assert_eq!(e, vec![[0, 1], [2, 3], [0, 2], [3, 0]]);

    // From training: τ_max = 1 makes every portion one sample step.
    // S0 (0,0)→(1,0), S1 (2.1,0)→(3.1,0), S2 (0,3)→(1,3); trajectory (0,0),(1,0),(2,0),(3,0):
    // t=2: m_P = (0.5,0) → S0 (0), S1 (2.1) → topo (0,1);
    // t=3: m_P = (1.5,0) → S0 (1) beats S1 (1.1);
    // t=4: m_P = (2.5,0) → S1 (0.1), S0 second → temporal S0 → S1.
    let p = SgngParams {
        eta_bmu: 0.0,
        eta_n: 0.0,
        tau_max: 1,
        ..hand_params()
    };
    let mut s = Sgng::with_segments(
        &p,
        2,
        &[
            (v2(0., 0.), v2(1., 0.)),
            (v2(2.1, 0.), v2(3.1, 0.)),
            (v2(0., 3.), v2(1., 3.)),
        ],
    )
    .unwrap();
    for (k, x) in [0., 1., 2., 3.].iter().enumerate() {
        s.present(&[*x, 0.], k == 0);
    }
    assert_eq!(s.topological(), vec![(0, 1, 0)]);
    assert_eq!(s.temporal(), vec![(0, 1, 0)]);
    let g = s.graph();
    assert_eq!(g.n_neurons(), 6);
    // Segments (0,1), (2,3), (4,5); topological closest pair b0–a1 = (1,2); the temporal
    // (b0, a1) = (1,2) is the same edge and is merged.
    assert_eq!(g.edges(), &[[0, 1], [1, 2], [2, 3], [4, 5]]);
    assert_eq!(s.n_edges(), 4);
    assert_eq!(g.weight(3), &[3.1, 0.]);
}

#[test]
fn sgng_starts_with_two_segments_from_consecutive_samples() {
    let trajs: Vec<Vec<Vec<f64>>> = (0..5)
        .map(|t| {
            (0..6)
                .map(|s| vec![t as f64 * 10.0 + s as f64, 0.0])
                .collect()
        })
        .collect();
    let data = Dataset::from_trajectories(2, &trajs).unwrap();
    let init = Init {
        data: &data,
        total_steps: 30,
        seed: 3,
    };
    let s = Sgng::new(&SgngParams::default(), &init).unwrap();
    assert_eq!(s.kind(), ModelKind::Sgng);
    assert_eq!(s.n_segments(), 2);
    assert_eq!(s.n_neurons(), 4);
    assert_eq!(s.n_edges(), 2, "only the two segments, no connections yet");
    for i in 0..2 {
        // b is the sample after a inside one trajectory: x coordinate +1, same decade.
        let (a, b) = (s.a(i)[0], s.b(i)[0]);
        assert_eq!(b, a + 1.0);
        assert_eq!((a / 10.0).floor(), (b / 10.0).floor());
    }
}

/// Whole runs with the pruned and the full BMLS search end in identical states.
#[test]
fn pruned_bmls_search_equals_full_scan() {
    let trajs: Vec<Vec<Vec<f64>>> = (0..80)
        .map(|t| {
            (0..41)
                .map(|k| {
                    (0..6)
                        .map(|d| {
                            ((t * 11 + d * 5) as f64 * 0.29).sin()
                                + k as f64 * 0.02 * ((d % 3) as f64 - 1.0)
                                + (k as f64 * 0.2).sin() * 0.05
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let data = Dataset::from_trajectories(6, &trajs).unwrap();
    let init = Init {
        data: &data,
        total_steps: 0,
        seed: 4,
    };
    let p = SgngParams {
        max_edge_age: 30,
        ..Default::default()
    };
    let mut fast = Sgng::new(&p, &init).unwrap();
    let mut full = Sgng::new(&p, &init).unwrap();
    full.set_exhaustive_search(true);
    for _ in 0..2 {
        for s in data.iter() {
            fast.present(s.q, s.is_trajectory_start());
            full.present(s.q, s.is_trajectory_start());
        }
    }
    assert!(fast.n_segments() > 100);
    assert_eq!(fast.graph(), full.graph());
    assert_eq!(fast.topological(), full.topological());
    assert_eq!(fast.temporal(), full.temporal());
    assert_eq!(fast.errors(), full.errors());
}
