//! Bidirectional breadth-first search: the same hop count as the wavefront
//! (both return shortest paths in hops), but it labels two small balls
//! instead of one large one, which is what the service's latency needs
//! (FACTS: ≈ 15 µs vs ≈ 170 µs at 10k neurons). The path between two
//! equally short ones may differ from the spec's wavefront descent.

use crate::plan::GraphView;

/// Scratch for [`Bidir::search`], sized once.
#[derive(Debug, Clone)]
pub struct Bidir {
    epoch: u32,
    seen: [Vec<u32>; 2],
    parent: [Vec<u32>; 2],
    queue: [Vec<u32>; 2],
}

#[inline]
fn is_excluded(ex: &[[u32; 2]], a: u32, b: u32) -> bool {
    let e = [a.min(b), a.max(b)];
    ex.contains(&e)
}

impl Bidir {
    /// Buffers for graphs of `n` neurons.
    pub fn new(n: usize) -> Self {
        Self {
            epoch: 0,
            seen: [vec![0; n], vec![0; n]],
            parent: [vec![0; n], vec![0; n]],
            queue: [vec![0; n], vec![0; n]],
        }
    }

    /// Shortest path (in hops) `start` → `goal` skipping `excluded` edges
    /// (`[min, max]`), written to `out` (cleared; capacity must be ≥ n to stay
    /// allocation-free). False if not connected.
    pub fn search(
        &mut self,
        g: &impl GraphView,
        start: u32,
        goal: u32,
        excluded: &[[u32; 2]],
        out: &mut Vec<u32>,
    ) -> bool {
        out.clear();
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.seen[0].fill(0);
            self.seen[1].fill(0);
            self.epoch = 1;
        }
        let e = self.epoch;
        if start == goal {
            out.push(start);
            return true;
        }
        let roots = [start, goal];
        // Per side: queue[head..tail] is the current frontier level.
        let mut head = [0usize; 2];
        let mut tail = [1usize; 2];
        for (s, &r) in roots.iter().enumerate() {
            self.seen[s][r as usize] = e;
            self.parent[s][r as usize] = r;
            self.queue[s][0] = r;
        }
        let meet = loop {
            if head[0] == tail[0] || head[1] == tail[1] {
                return false;
            }
            // Expand the smaller frontier by one full level.
            let s = if tail[0] - head[0] <= tail[1] - head[1] {
                0
            } else {
                1
            };
            let o = 1 - s;
            let level_end = tail[s];
            let mut found = None;
            'level: while head[s] < level_end {
                let u = self.queue[s][head[s]];
                head[s] += 1;
                for &v in g.neighbors(u as usize) {
                    if self.seen[s][v as usize] == e || is_excluded(excluded, u, v) {
                        continue;
                    }
                    self.seen[s][v as usize] = e;
                    self.parent[s][v as usize] = u;
                    if self.seen[o][v as usize] == e {
                        found = Some(v);
                        break 'level;
                    }
                    self.queue[s][tail[s]] = v;
                    tail[s] += 1;
                }
            }
            if let Some(v) = found {
                break v;
            }
        };
        // start … meet via the start side's parents (reversed), then on to goal.
        let mut v = meet;
        out.push(v);
        while v != start {
            v = self.parent[0][v as usize];
            out.push(v);
        }
        out.reverse();
        let mut v = meet;
        while v != goal {
            v = self.parent[1][v as usize];
            out.push(v);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{IndexedGraph, Wavefront};

    #[test]
    fn same_hop_count_as_the_wavefront() {
        let g = crate::service::bench::synthetic_graph(600, 3, 3, -1.0, 1.0, 5);
        let ig = IndexedGraph::new(g);
        let mut b = Bidir::new(600);
        let mut w = Wavefront::new(600);
        let (mut p1, mut p2) = (Vec::with_capacity(600), Vec::new());
        let ex = [[0u32, 1], [2, 7]];
        for k in 0..300u32 {
            let (s, t) = (k % 600, (k * 7919 + 13) % 600);
            for excl in [&[][..], &ex[..]] {
                let ok = b.search(&ig, s, t, excl, &mut p1);
                let r = w.plan_neurons(&ig, s, t, excl, &mut p2);
                assert_eq!(ok, r.is_ok(), "{s}->{t}");
                if ok {
                    assert_eq!(p1.len(), p2.len(), "{s}->{t}: {p1:?} vs {p2:?}");
                    assert_eq!((p1[0], *p1.last().unwrap()), (s, t));
                    for w2 in p1.windows(2) {
                        assert!(ig.neighbors(w2[0] as usize).contains(&w2[1]));
                        assert!(!is_excluded(excl, w2[0], w2[1]));
                    }
                }
            }
        }
    }
}
