//! Neuron insertion of the growing models (SPEC §4 step 7, §5 line 15, §7 step 6): where
//! the new unit goes, how the errors or counters are split, how the edges are rewired.

use super::edges::Edges;

/// Index of the largest value, ties → lowest index.
pub fn argmax(v: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &x) in v.iter().enumerate() {
        if best.is_none_or(|b| x > v[b]) {
            best = Some(i);
        }
    }
    best
}

/// `q = argmax e` and `f` = the neighbour of q with the largest `e` (ties → lowest
/// index); `None` when q has no neighbour, and the insertion is skipped [D].
pub fn insertion_pair(e: &[f64], edges: &Edges) -> Option<(usize, usize)> {
    let q = argmax(e)?;
    let mut f: Option<usize> = None;
    for &(n, _) in edges.neighbors(q) {
        let n = n as usize;
        if f.is_none_or(|b| e[n] > e[b] || (e[n] == e[b] && n < b)) {
            f = Some(n);
        }
    }
    f.map(|f| (q, f))
}

/// How the errors (or win counters) of q and f are split with the new unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// Fritzke (§4): `e_q, e_f ← δ·e`, then `e_new = e_q`.
    Fritzke,
    /// neupy 0.8.2: `e_q, e_f ← δ·e`, `e_new = 0`.
    Zero,
    /// MGNG (§5): `e_new = δ(e_q + e_f)`, `e_q, e_f ← (1−δ)·e`.
    Transfer,
}

/// Applies `rule` to `e[q]`, `e[f]` with `delta`; returns the new unit's value.
pub fn split(e: &mut [f64], q: usize, f: usize, delta: f64, rule: Split) -> f64 {
    let (eq, ef) = (e[q], e[f]);
    match rule {
        Split::Transfer => {
            e[q] = (1.0 - delta) * eq;
            e[f] = (1.0 - delta) * ef;
            delta * (eq + ef)
        }
        Split::Fritzke | Split::Zero => {
            e[q] = delta * eq;
            e[f] = delta * ef;
            if rule == Split::Zero {
                0.0
            } else {
                e[q]
            }
        }
    }
}

/// Replaces edge `{q, f}` by `{q, l}` and `{l, f}`, both at age 0.
pub fn rewire(edges: &mut Edges, q: usize, f: usize, l: usize) {
    edges.disconnect(q, f);
    edges.connect(q, l);
    edges.connect(l, f);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pair_split_and_rewire() {
        assert_eq!(argmax(&[1.0, 5.0, 5.0]), Some(1));
        let mut g = Edges::new(4);
        g.connect(1, 3);
        g.connect(1, 2);
        let mut e = vec![0.0, 4.0, 2.0, 2.0];
        // Tie between neighbours 3 and 2 → the lower index.
        assert_eq!(insertion_pair(&e, &g), Some((1, 2)));
        assert_eq!(split(&mut e, 1, 2, 0.5, Split::Fritzke), 2.0);
        assert_eq!(split(&mut e, 1, 2, 0.5, Split::Transfer), 1.5);
        assert_eq!(e, vec![0.0, 1.0, 0.5, 2.0]);
        g.push_node();
        rewire(&mut g, 1, 2, 4);
        assert_eq!(g.pairs(), vec![[1, 3], [1, 4], [2, 4]]);
        assert_eq!(insertion_pair(&[1.0, 0.0], &Edges::new(2)), None);
    }
}
