//! Connection reduction (SPEC §11) and wavefront (§12) against independent references.

use proptest::prelude::*;
use sonnplan::graph::Graph;
use sonnplan::plan::reduction::{reduce, DEFAULT_THRESHOLD};
use sonnplan::plan::wavefront::{PlanError, Wavefront};
use sonnplan::plan::{GraphView, IndexedGraph};
use std::collections::VecDeque;

/// Reference BFS: hop distances from `src` (None = unreachable).
fn bfs(g: &Graph, src: usize) -> Vec<Option<u32>> {
    let n = g.n_neurons();
    let mut adj = vec![Vec::new(); n];
    for &[a, b] in g.edges() {
        adj[a as usize].push(b as usize);
        adj[b as usize].push(a as usize);
    }
    let mut d = vec![None; n];
    d[src] = Some(0);
    let mut q = VecDeque::from([src]);
    while let Some(v) = q.pop_front() {
        for &u in &adj[v] {
            if d[u].is_none() {
                d[u] = Some(d[v].unwrap() + 1);
                q.push_back(u);
            }
        }
    }
    d
}

fn components(g: &Graph) -> Vec<usize> {
    let n = g.n_neurons();
    let mut c = vec![usize::MAX; n];
    for s in 0..n {
        if c[s] == usize::MAX {
            for (i, d) in bfs(g, s).iter().enumerate() {
                if d.is_some() {
                    c[i] = s;
                }
            }
        }
    }
    c
}

fn random_graph() -> impl Strategy<Value = Graph> {
    (2usize..25).prop_flat_map(|n| {
        (
            prop::collection::vec(-1.0f64..1.0, n * 2),
            prop::collection::vec((0..n as u32, 0..n as u32), 0..(3 * n)),
        )
            .prop_map(move |(w, e)| {
                let edges = e
                    .into_iter()
                    .filter(|(a, b)| a != b)
                    .map(|(a, b)| [a, b])
                    .collect();
                Graph::new(2, w, edges).unwrap()
            })
    })
}

proptest! {
    #[test]
    fn reduction_never_disconnects(g in random_graph(), th in 0.0f64..1.0) {
        let (r, rep) = reduce(&g, th);
        prop_assert_eq!(components(&g), components(&r));
        prop_assert_eq!(rep.edges_before - rep.removed, r.n_edges());
        prop_assert!(rep.remaining_are_bridges);
        // Every remaining long edge is a bridge of the reduced graph.
        for &[a, b] in &rep.remaining_long {
            let without: Vec<[u32; 2]> = r.edges().iter().copied().filter(|e| *e != [a, b]).collect();
            let h = r.with_edges(without).unwrap();
            prop_assert!(bfs(&h, a as usize)[b as usize].is_none());
        }
        // Short edges are never touched.
        for &[a, b] in g.edges() {
            let l = sonnplan::sonn::distance::chebyshev(g.weight(a as usize), g.weight(b as usize));
            if l <= th { prop_assert!(r.edges().contains(&[a, b])); }
        }
    }

    #[test]
    fn wavefront_is_a_shortest_path(g in random_graph(), s in 0usize..25, t in 0usize..25) {
        let n = g.n_neurons();
        let (s, t) = (s % n, t % n);
        let ig = IndexedGraph::new(g.clone());
        let mut wf = Wavefront::new(n).with_max_snap(f64::INFINITY);
        let mut out = Vec::new();
        let d = bfs(&g, t);
        match wf.plan_neurons(&ig, s as u32, t as u32, &[], &mut out) {
            Ok((h, _)) => {
                prop_assert_eq!(Some(h), d[s]);
                prop_assert_eq!(out.len() as u32, h + 1);
                prop_assert_eq!(out[0] as usize, s);
                prop_assert_eq!(*out.last().unwrap() as usize, t);
                for p in out.windows(2) {
                    prop_assert!(g.edges().contains(&[p[0].min(p[1]), p[0].max(p[1])]));
                }
            }
            Err(PlanError::NoPath { .. }) => prop_assert!(d[s].is_none()),
            Err(e) => prop_assert!(false, "{e}"),
        }
    }
}

/// The spec's wavefront written out plainly: full BFS from the goal (ascending
/// neighbours), then descent to label − 1, ties by smallest Euclidean step, then index.
fn spec_path(g: &Graph, s: usize, t: usize, excluded: &[[u32; 2]]) -> Option<Vec<u32>> {
    let n = g.n_neurons();
    let skip = |a: usize, b: usize| {
        excluded.iter().any(|e| {
            (e[0] as usize, e[1] as usize) == (a, b) || (e[1] as usize, e[0] as usize) == (a, b)
        })
    };
    let csr = g.csr();
    let mut label = vec![u32::MAX; n];
    label[t] = 0;
    let mut q = VecDeque::from([t]);
    while let Some(v) = q.pop_front() {
        for &u in csr.neighbors(v) {
            let u = u as usize;
            if label[u] == u32::MAX && !skip(v, u) {
                label[u] = label[v] + 1;
                q.push_back(u);
            }
        }
    }
    if label[s] == u32::MAX {
        return None;
    }
    let mut path = vec![s as u32];
    let mut cur = s;
    while label[cur] > 0 {
        let mut best: Option<(f64, usize)> = None;
        for &u in csr.neighbors(cur) {
            let u = u as usize;
            if label[u] != u32::MAX && label[u] + 1 == label[cur] && !skip(cur, u) {
                let d = sonnplan::sonn::distance::dist2(g.weight(cur), g.weight(u));
                if best.is_none_or(|(bd, bi)| d < bd || (d == bd && u < bi)) {
                    best = Some((d, u));
                }
            }
        }
        cur = best.unwrap().1;
        path.push(cur as u32);
    }
    Some(path)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    #[test]
    fn wavefront_equals_spec_reference(
        g in random_graph(), s in 0usize..25, t in 0usize..25, ex in prop::collection::vec((0u32..25, 0u32..25), 0..4),
        snap in any::<bool>(),
    ) {
        let n = g.n_neurons();
        let (s, t) = (s % n, t % n);
        // Coarse weights make equal-length steps (tie-breaks) common.
        let w: Vec<f64> = g.weights().iter().map(|v| (v * 2.0).round()).collect();
        let g = Graph::new(2, w, g.edges().to_vec()).unwrap();
        let excluded: Vec<[u32; 2]> = ex.into_iter().map(|(a, b)| [a % n as u32, b % n as u32]).collect();
        let ig = IndexedGraph::new(g.clone());
        let mut wf = Wavefront::new(1).with_max_snap(f64::INFINITY);
        let mut out = Vec::new();
        let want = spec_path(&g, s, t, &excluded);
        let got = if snap {
            // Through snapping: query exactly at the weights (nearest = lowest index at that point).
            let (bs, bg) = (ig.nearest(g.weight(s)).0, ig.nearest(g.weight(t)).0);
            let want = spec_path(&g, bs, bg, &excluded);
            let r = wf.plan(&ig, g.weight(s), g.weight(t), &excluded, &mut out).ok().map(|_| out.clone());
            prop_assert_eq!(r, want);
            return Ok(());
        } else {
            wf.plan_neurons(&ig, s as u32, t as u32, &excluded, &mut out).ok().map(|_| out.clone())
        };
        prop_assert_eq!(&got, &want);
    }
}

#[test]
fn removes_longest_first() {
    // Triangle 0-1-2 plus a long parallel route: weights on a line.
    // Edges {0,1} (L∞ 1), {1,2} (L∞ 1), {0,2} (L∞ 2). Threshold 0.5: all three are
    // candidates; the longest {0,2} goes first (0 and 2 still connect via 1); then
    // {0,1} and {1,2} are bridges and stay.
    let g = Graph::new(1, vec![0.0, 1.0, 2.0], vec![[0, 1], [1, 2], [0, 2]]).unwrap();
    let (r, rep) = reduce(&g, 0.5);
    assert_eq!(r.edges(), &[[0, 1], [1, 2]]);
    assert_eq!(rep.removed, 1);
    assert_eq!(rep.candidates, 3);
    assert_eq!(rep.remaining_long, vec![[0, 1], [1, 2]]);
    // Equal lengths: a 4-cycle of unit edges; ties by (min, max): {0,1} is removed first,
    // then every other edge is a bridge.
    let sq = Graph::new(
        2,
        vec![0., 0., 1., 0., 1., 1., 0., 1.],
        vec![[0, 1], [1, 2], [2, 3], [0, 3]],
    )
    .unwrap();
    let (r, _) = reduce(&sq, 0.5);
    assert_eq!(r.edges(), &[[0, 3], [1, 2], [2, 3]]);
    // Default threshold is 10°.
    assert!((DEFAULT_THRESHOLD - 10f64.to_radians()).abs() < 1e-15);
}

#[test]
fn descent_ties_smallest_step_then_index() {
    // 0 = goal at origin; 1 and 2 both one hop from 0, both neighbours of 3 (start).
    // 3 is at (2, 0); 1 at (1, 0.5), 2 at (1, 0.1): from 3, step to 2 is shorter → 2.
    let g = Graph::new(
        2,
        vec![0., 0., 1., 0.5, 1., 0.1, 2., 0.],
        vec![[0, 1], [0, 2], [1, 3], [2, 3]],
    )
    .unwrap();
    let ig = IndexedGraph::new(g);
    let mut wf = Wavefront::new(4);
    let mut out = Vec::with_capacity(8);
    let info = wf
        .plan(&ig, &[2.0, 0.0], &[0.0, 0.0], &[], &mut out)
        .unwrap();
    assert_eq!(out, vec![3, 2, 0]);
    assert_eq!(info.hops, 2);
    // Mirror 1 and 2 so both steps are equal: (1, ±0.3) → the lower index, 1.
    let g = Graph::new(
        2,
        vec![0., 0., 1., 0.3, 1., -0.3, 2., 0.],
        vec![[0, 1], [0, 2], [1, 3], [2, 3]],
    )
    .unwrap();
    let ig = IndexedGraph::new(g);
    wf.plan(&ig, &[2.0, 0.0], &[0.0, 0.0], &[], &mut out)
        .unwrap();
    assert_eq!(out, vec![3, 1, 0]);
    // Excluding {1,3} forces the other branch; excluding both disconnects.
    wf.plan(&ig, &[2.0, 0.0], &[0.0, 0.0], &[[3, 1]], &mut out)
        .unwrap();
    assert_eq!(out, vec![3, 2, 0]);
    let e = wf
        .plan(&ig, &[2.0, 0.0], &[0.0, 0.0], &[[3, 1], [2, 3]], &mut out)
        .unwrap_err();
    assert_eq!(e, PlanError::NoPath { start: 3, goal: 0 });
    // start == goal: a path of one neuron.
    wf.plan(&ig, &[1.0, 0.29], &[1.01, 0.3], &[], &mut out)
        .unwrap();
    assert_eq!(out, vec![1]);
    // Too far.
    assert!(matches!(
        wf.plan(&ig, &[9.0, 9.0], &[0.0, 0.0], &[], &mut out),
        Err(PlanError::StartTooFar { .. })
    ));
    assert!(matches!(
        wf.plan(&ig, &[0.0, 0.0], &[0.0, 9.0], &[], &mut out),
        Err(PlanError::GoalTooFar { .. })
    ));
    assert_eq!(ig.nearest(&[1.0, 0.29]).0, 1);
}
