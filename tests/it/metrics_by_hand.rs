//! QE, TE, CM and path measures on tiny graphs computed by hand (SPEC §10).

use sonnplan::data::Dataset;
use sonnplan::graph::Graph;
use sonnplan::metrics::{c_measure, quantization_error, topographic_error, PathMetrics, Query};
use sonnplan::plan::IndexedGraph;

fn line() -> Graph {
    // 1-D neurons at 0, 1, 3, 10; path 0–1–2, neuron 3 isolated.
    Graph::new(1, vec![0.0, 1.0, 3.0, 10.0], vec![[0, 1], [1, 2]]).unwrap()
}

#[test]
fn c_measure_by_hand() {
    // Reachable unordered pairs: (0,1) 1·1, (0,2) 3·2, (1,2) 2·1 → sum 9 over 3 → CM 3.
    // Ordered pairs: 4·3 = 12, reachable 6, unreachable 6; components {0,1,2}, {3}.
    let r = c_measure(&line());
    assert!((r.cm - 3.0).abs() < 1e-12, "{r:?}");
    assert_eq!(r.pairs, 6);
    assert_eq!(r.unreachable_pairs, 6);
    assert_eq!(r.components, 2);
    // Adding edge {0,2}: (0,2) becomes 3·1 → sum 6 over 3 → CM 2.
    let g = Graph::new(1, vec![0.0, 1.0, 3.0], vec![[0, 1], [1, 2], [0, 2]]).unwrap();
    assert!((c_measure(&g).cm - 2.0).abs() < 1e-12);
}

#[test]
fn qe_and_te_by_hand() {
    let g = line();
    // Samples 0.5 (0.5 from neurons 0 and 1), 2.9 (0.1 from 2), 10 (0 from 3): QE 0.6/3.
    let d = Dataset::from_trajectories(1, &[vec![vec![0.5], vec![2.9]], vec![vec![10.0]]]).unwrap();
    assert!((quantization_error(&g, &d) - 0.2).abs() < 1e-12);
    // TE: 0.4 → (0,1) adjacent; 2.1 → (2,1) adjacent; 7 → (3,2) not adjacent → 1/3.
    let d = Dataset::from_trajectories(1, &[vec![vec![0.4], vec![2.1], vec![7.0]]]).unwrap();
    assert!((topographic_error(&g, &d) - 1.0 / 3.0).abs() < 1e-12);
}

#[test]
fn path_measures_by_hand() {
    let ig = IndexedGraph::new(line());
    // Path 0 → 1 → 2: length 1 + 2 = 3, largest step 2 rad, both steps > 10°, straight 3.
    let m = PathMetrics::of(&ig, &[0, 1, 2]);
    assert_eq!(m.neurons, 3);
    assert!((m.length - 3.0).abs() < 1e-12);
    assert!((m.max_jump - 2.0).abs() < 1e-12);
    assert_eq!(m.jumps_over_10deg, 2);
    assert!((m.detour - 1.0).abs() < 1e-12);
    let single = PathMetrics::of(&ig, &[1]);
    assert_eq!(
        (single.neurons, single.length, single.detour),
        (1, 0.0, 1.0)
    );
}

#[test]
fn queries_are_seeded_and_cross_trajectories() {
    let d = Dataset::from_trajectories(
        1,
        &[
            vec![vec![0.0], vec![1.0]],
            vec![vec![2.0], vec![3.0]],
            vec![vec![4.0], vec![5.0]],
        ],
    )
    .unwrap();
    let a = Query::from_trajectories(&d, 20, 7);
    assert_eq!(a, Query::from_trajectories(&d, 20, 7));
    for q in &a {
        // Starts are first samples (even values), goals last samples of another trajectory.
        assert_eq!(q.start[0] as i64 % 2, 0);
        assert_eq!(q.goal[0] as i64 % 2, 1);
        assert_ne!(q.start[0] + 1.0, q.goal[0]);
    }
}

#[test]
fn path_statistics_are_planned_as_the_service_plans() {
    use sonnplan::metrics::{path_metrics, EvalOptions, PathPlanner};
    // eval and study snap like the service.
    let served = sonnplan::service::ServiceConfig::default().snap_distance;
    assert_eq!(EvalOptions::default().max_snap, served as f64);
    let ig = IndexedGraph::new(line());
    let q = |s: f64, g: f64| Query {
        start: vec![s],
        goal: vec![g],
    };
    // Start 0.5 before neuron 0: within the service's 0.6 rad (the spec wavefront's π/9
    // would refuse it); 1.3 before it: beyond the reach radius (1.2 rad) the
    // service falls back to; the isolated neuron 3: no path.
    let queries = [q(-0.5, 3.0), q(-1.3, 3.0), q(0.0, 10.2), q(1.1, 0.2)];
    let s = path_metrics(&ig, &queries, served as f64);
    assert_eq!(s.queries, 4);
    assert_eq!(s.success_rate, 0.5);
    assert_eq!(s.failures.get("start-too-far"), Some(&1));
    assert_eq!(s.failures.get("no-path"), Some(&1));
    let mut p = PathPlanner::new(&ig, served as f64).unwrap();
    assert_eq!(p.plan(&queries[0]), Ok(&[0u32, 1, 2][..]));
    assert_eq!(p.plan(&queries[3]), Ok(&[1u32, 0][..]));
    // Median of the two paths' neuron counts (3 and 2).
    assert_eq!(s.resolution_median, 2.5);
}
