//! Shared by the `graph_file_*` tests and the graph-file benchmark: a simple
//! closed-form arm with a conservative displacement bound, and synthetic graphs.

use sonnplan::graph::Graph;
use sonnplan::plan::export::ToolFk;

/// A 6-joint arm: base yaw `q0`, then a planar chain (`q1..q3`, links 0.25,
/// 0.2, 0.1 m) in the vertical plane; `q4, q5` turn only the tool. The tool is
/// a 0.05 m ball around the chain's end.
pub struct TestArm;

/// Lever arms bounding how far any tool point moves per radian of each joint.
const LEVER: [f64; 6] = [0.6, 0.6, 0.35, 0.15, 0.05, 0.05];

impl ToolFk for TestArm {
    fn dof(&self) -> usize {
        6
    }
    fn tool_ball(&self, q: &[f64]) -> ([f64; 3], f64) {
        let (a1, a2, a3) = (q[1], q[1] + q[2], q[1] + q[2] + q[3]);
        let r = 0.25 * a1.cos() + 0.2 * a2.cos() + 0.1 * a3.cos();
        let z = 0.15 + 0.25 * a1.sin() + 0.2 * a2.sin() + 0.1 * a3.sin();
        ([r * q[0].cos(), r * q[0].sin(), z], 0.05)
    }
    fn max_point_displacement(&self, qa: &[f64], qb: &[f64]) -> f64 {
        qa.iter()
            .zip(qb)
            .zip(LEVER)
            .map(|((a, b), l)| l * (a - b).abs())
            .sum()
    }
}

/// A deterministic generator (no dependency on `rand` versions in tests).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_f64() * n as f64) as usize % n.max(1)
    }
}

/// A GNG-like connected graph: `n` neurons along random-walk "trajectories" in
/// 6-D (step ≈ 0.05 rad, each trajectory branching off an earlier neuron), each
/// joined to the next one of its trajectory and to its
/// `k` nearest neurons (brute force, so keep `n` small in debug tests). Mean
/// degree ≈ 5 for `k = 2`.
pub fn synth_graph(n: usize, k: usize, seed: u64) -> Graph {
    let dof = 6;
    let mut rng = Lcg(seed);
    let mut w = Vec::with_capacity(n * dof);
    let mut edges = Vec::new();
    let traj_len = 50;
    let mut cur = [0.0f64; 6];
    for i in 0..n {
        if i == 0 {
            for c in cur.iter_mut() {
                *c = (rng.next_f64() * 2.0 - 1.0) * 2.5;
            }
        } else if i % traj_len == 0 {
            // A new trajectory branches off a random earlier neuron: the graph stays
            // connected, as a GNG trained on overlapping trajectories is.
            let from = rng.below(i);
            for (d, c) in cur.iter_mut().enumerate() {
                *c = w[from * dof + d] + (rng.next_f64() * 2.0 - 1.0) * 0.05;
            }
            edges.push([from as u32, i as u32]);
        } else {
            for c in cur.iter_mut() {
                *c += (rng.next_f64() * 2.0 - 1.0) * 0.05;
            }
            edges.push([(i - 1) as u32, i as u32]);
        }
        w.extend_from_slice(&cur);
    }
    for i in 0..n {
        let mut best: Vec<(f64, usize)> = Vec::with_capacity(k + 1);
        for j in 0..n {
            if j == i {
                continue;
            }
            let d: f64 = (0..dof)
                .map(|d| (w[i * dof + d] - w[j * dof + d]).powi(2))
                .sum();
            if best.len() < k || d < best[best.len() - 1].0 {
                best.push((d, j));
                best.sort_by(|a, b| a.0.total_cmp(&b.0));
                best.truncate(k);
            }
        }
        for (_, j) in best {
            edges.push([i as u32, j as u32]);
        }
    }
    Graph::new(dof, w, edges).expect("valid synthetic graph")
}

/// Random queries spread like the neurons (some near, some far).
pub fn queries(count: usize, seed: u64) -> Vec<[f64; 6]> {
    let mut rng = Lcg(seed);
    (0..count)
        .map(|_| std::array::from_fn(|_| (rng.next_f64() * 2.0 - 1.0) * 3.0))
        .collect()
}
