//! Growing Neural Gas (Fritzke 1995), SPEC §4, in two variants:
//! [`GngVariant::Fritzke`] (canonical, default) and [`GngVariant::NeupyCompat`]
//! (neupy 0.8.2 `one_training_update`, probably what the paper's authors ran).
//!
//! GNG runs on the growing models' shared stores ([`Neurons`] without contexts,
//! [`Edges`]) and their winner search and insertion. Neuron indices stay in insertion
//! order; a deleted neuron shifts the later ones down (like neupy's node list), so
//! "lowest index wins ties" keeps meaning "oldest".

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::distance::{norm, Norm};
use super::growing::insertion::{self, Split};
use super::growing::winners;
use super::growing::{Net, Neurons};
use super::params::{self, ParamError};
use super::{Init, Model, ModelCore, ModelKind};

/// Which GNG step to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GngVariant {
    /// Fritzke's step (SPEC §4, steps 1–8): squared error, age before adapt,
    /// `e_r = e_q` after reduction, initial neurons distinct samples.
    #[default]
    Fritzke,
    /// neupy 0.8.2: plain error, winner moves first, ages after refresh
    /// (refreshed edge ends at 1), `e_r = 0`, initial neurons drawn with replacement.
    NeupyCompat,
}

/// GNG parameters (preset `[params]`); `Default` is the paper's test 9.4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GngParams {
    /// Which step rule.
    pub variant: GngVariant,
    /// Start size n0 (paper: 4).
    pub start_size: usize,
    /// η_BMU = ε_b (paper: 0.06).
    pub eta_bmu: f64,
    /// η_n = ε_n (paper: 0.005).
    pub eta_n: f64,
    /// λ: insert every λ steps (paper: 20).
    pub lambda: u64,
    /// ζ = d: global error decay per step (paper: 0.995).
    pub error_decay: f64,
    /// δ = α: error multiplier of q and f at insertion (paper: 0.3).
    pub delta: f64,
    /// a_max: edges older than this are removed (paper: 100).
    pub max_edge_age: u32,
    /// Cap on neurons; absent = unlimited (SPEC §13.12).
    pub max_nodes: Option<usize>,
    /// Weight distance `Dw` (paper 1.1: euclid, others euclid+cos).
    pub norm: Norm,
    /// #B: number of recent winners barred from being BMU (§0.2).
    pub blocked: usize,
    /// Experiment (not the spec): blocked neurons may not be the second BMU either.
    /// Default false = SPEC §0.2 (they may be s2).
    pub block_second: bool,
}

impl Default for GngParams {
    fn default() -> Self {
        GngParams {
            variant: GngVariant::Fritzke,
            start_size: 4,
            eta_bmu: 0.06,
            eta_n: 0.005,
            lambda: 20,
            error_decay: 0.995,
            delta: 0.3,
            max_edge_age: 100,
            max_nodes: None,
            norm: Norm::EuclidCos,
            blocked: 0,
            block_second: false,
        }
    }
}

impl GngParams {
    /// Checks every value's range; the error names the key.
    pub fn validate(&self) -> Result<(), ParamError> {
        params::check(
            "start_size",
            self.start_size,
            self.start_size >= 2,
            ">= 2 (a GNG needs two neurons)",
        )?;
        params::growth(
            self.eta_bmu,
            self.eta_n,
            self.lambda,
            ("error_decay", self.error_decay),
            self.delta,
        )?;
        params::check(
            "max_edge_age",
            self.max_edge_age,
            self.max_edge_age >= 1,
            ">= 1",
        )?;
        params::max_nodes(self.max_nodes, self.start_size)?;
        params::check(
            "blocked",
            self.blocked,
            self.blocked + 2 <= self.start_size,
            "<= start_size - 2 (a BMU must stay selectable)",
        )
    }
}

/// A Growing Neural Gas: the full training state (serialisable for checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gng {
    params: GngParams,
    /// Weights and accumulated errors `e_i` (no contexts), edges, counters.
    net: Net,
    rng: ChaCha8Rng,
    /// Scratch: distances of the current sample (not state; skipped in checkpoints).
    #[serde(skip)]
    scratch: Vec<f64>,
}

impl Gng {
    /// A GNG with `start_size` neurons at random samples of `init.data` (SPEC §0.5), no edges.
    pub fn new(params: &GngParams, init: &Init) -> Result<Self, ParamError> {
        params.validate()?;
        let data = init.data;
        let n_samples = data.n_samples();
        let mut rng = ChaCha8Rng::seed_from_u64(init.seed);
        let picks: Vec<usize> = match params.variant {
            GngVariant::Fritzke => {
                if n_samples < params.start_size {
                    return Err(ParamError::Data(format!(
                        "{n_samples} samples, but start_size = {} distinct samples are needed: give more data or lower start_size",
                        params.start_size
                    )));
                }
                rand::seq::index::sample(&mut rng, n_samples, params.start_size).into_vec()
            }
            GngVariant::NeupyCompat => {
                if n_samples == 0 {
                    return Err(ParamError::Data(
                        "the data set has no samples: give at least one trajectory".into(),
                    ));
                }
                (0..params.start_size)
                    .map(|_| rng.random_range(0..n_samples))
                    .collect()
            }
        };
        let w: Vec<Vec<f64>> = picks.iter().map(|&k| data.sample(k).to_vec()).collect();
        Ok(Self::from_weights(params, data.dof(), &w, rng))
    }

    /// A GNG with the given initial weights and no edges (tests pin the initial state here).
    pub fn with_weights(
        params: &GngParams,
        weights: &[Vec<f64>],
        seed: u64,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        let dof = weights.first().map(|w| w.len()).unwrap_or(0);
        if weights.len() < 2 || dof == 0 || weights.iter().any(|w| w.len() != dof) {
            return Err(ParamError::Data(
                "need at least two initial weights of equal, non-zero length".into(),
            ));
        }
        Ok(Self::from_weights(
            params,
            dof,
            weights,
            ChaCha8Rng::seed_from_u64(seed),
        ))
    }

    fn from_weights(params: &GngParams, dof: usize, w: &[Vec<f64>], rng: ChaCha8Rng) -> Self {
        let mut neurons = Neurons::new(dof, 0);
        for wi in w {
            neurons.push(wi, &[], 0.0);
        }
        Gng {
            params: params.clone(),
            net: Net::new(dof, neurons, params.blocked),
            rng,
            scratch: Vec::new(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &GngParams {
        &self.params
    }

    /// Weight of neuron i (copied out of the columns).
    pub fn weight(&self, i: usize) -> Vec<f64> {
        self.net.neurons.weight(i)
    }

    /// Accumulated error of neuron i.
    pub fn error(&self, i: usize) -> f64 {
        self.net.neurons.e[i]
    }

    /// All accumulated errors.
    pub fn errors(&self) -> &[f64] {
        &self.net.neurons.e
    }

    /// Age of edge {a, b}, if it exists.
    pub fn edge_age(&self, a: usize, b: usize) -> Option<u32> {
        self.net.edges.age(a, b)
    }

    /// Edges as sorted `(min, max, age)` triples.
    pub fn edges_with_ages(&self) -> Vec<(u32, u32, u32)> {
        self.net.edges.pairs_with_ages()
    }

    /// Neurons deleted so far (they lost their last edge, step 6).
    pub fn deleted(&self) -> u64 {
        self.net.deleted
    }

    /// One step: Fritzke's or neupy's rule.
    fn step(&mut self, x: &[f64]) {
        debug_assert_eq!(x.len(), self.net.dof);
        self.net.t += 1;
        match self.params.variant {
            GngVariant::Fritzke => self.step_fritzke(x),
            GngVariant::NeupyCompat => self.step_neupy(x),
        }
    }

    /// `(s1, s2, Dw(x, w_s1))` with blocking: s1 skips the recent winners, s2 does not
    /// (unless `block_second`).
    ///
    /// Exact, by the shared pruned search: squared Euclidean distances of all neurons
    /// (vectorised over the columns) are lower bounds, since `Dw ≥ ‖x − w‖` for both
    /// norms; only neurons within the bound get the full `Dw`, compared in index order.
    fn bmu2(&mut self, x: &[f64]) -> (usize, usize, f64) {
        let mut lb = std::mem::take(&mut self.scratch);
        self.net.neurons.weight_d2(x, &mut lb);
        let blocked = self.net.blocking(self.params.block_second);
        let nx = norm(x);
        let (neurons, norm) = (&self.net.neurons, self.params.norm);
        let exact = |i| neurons.dw(i, norm, x, nx);
        // Slack for rounding between `sqrt(d2)` and `d2 ≤ U²`.
        let threshold = |u: f64| u * u * (1.0 + 1e-9) + 1e-300;
        let found = winners::pruned(&lb, &[], &blocked, exact, threshold);
        let n = lb.len();
        self.scratch = lb;
        match found {
            Some(((s1, d1), (s2, _))) => (s1, s2, d1),
            None => {
                let (s1, s2) = winners::full_scan(n, &blocked, exact);
                (s1, s2, exact(s1))
            }
        }
    }

    /// Removes the orphans (neurons that lost their last edge), highest first so the
    /// lower indices stay valid.
    fn remove_orphans(&mut self, mut orphans: Vec<usize>) {
        orphans.sort_unstable();
        for &n in orphans.iter().rev() {
            self.net.remove_neuron(n);
        }
    }

    /// Insertion at `t mod λ = 0` below the size cap, then the global error decay.
    fn insert_and_decay(&mut self, rule: Split) {
        let can = self.net.t.is_multiple_of(self.params.lambda)
            && params::room_for(self.params.max_nodes, self.net.neurons.len(), 1);
        if let Some((q, f)) = can
            .then(|| insertion::insertion_pair(&self.net.neurons.e, &self.net.edges))
            .flatten()
        {
            let (w, _) = self.net.neurons.midpoint(q, f);
            let er = insertion::split(&mut self.net.neurons.e, q, f, self.params.delta, rule);
            self.net.insert_between(q, f, &w, &[], er);
        }
        let d = self.params.error_decay;
        self.net.neurons.e.iter_mut().for_each(|e| *e *= d);
    }

    fn step_fritzke(&mut self, x: &[f64]) {
        let (s1, s2, d1) = self.bmu2(x);
        self.net.last_dist = Some(self.net.neurons.euclid(s1, x));
        self.net.note_winner(s1);
        // 2. age the edges of s1.
        self.net.edges.age_incident(s1, None);
        // 3. squared error.
        self.net.neurons.e[s1] += d1 * d1;
        // 4. move s1 and its current neighbours.
        self.net.neurons.adapt(s1, self.params.eta_bmu, x, &[]);
        for k in 0..self.net.edges.degree(s1) {
            let n = self.net.edges.neighbors(s1)[k].0 as usize;
            self.net.neurons.adapt(n, self.params.eta_n, x, &[]);
        }
        // 5. refresh / create (s1, s2).
        self.net.edges.connect(s1, s2);
        // 6. only s1's edges aged, so only they can expire; s1 keeps its edge to s2
        // (age 0), so it never becomes an orphan here.
        let orphans = self.net.edges.expire_incident(s1, self.params.max_edge_age);
        self.remove_orphans(orphans);
        // 7. insertion, 8. decay.
        self.insert_and_decay(Split::Fritzke);
    }

    fn step_neupy(&mut self, x: &[f64]) {
        let (s1, s2, d1) = self.bmu2(x);
        self.net.last_dist = Some(self.net.neurons.euclid(s1, x));
        self.net.note_winner(s1);
        // 2. plain error, winner moves first.
        self.net.neurons.e[s1] += d1;
        self.net.neurons.adapt(s1, self.params.eta_bmu, x, &[]);
        // 3. refresh / create (s1, s2).
        self.net.edges.connect(s1, s2);
        // 4. expire or age-and-move every neighbour (s2 included).
        let amax = self.params.max_edge_age;
        let neighbours: Vec<(u32, u32)> = self.net.edges.neighbors(s1).to_vec();
        let mut orphans = Vec::new();
        for (n, age) in neighbours {
            let n = n as usize;
            if age >= amax {
                self.net.edges.disconnect(s1, n);
                if self.net.edges.degree(n) == 0 {
                    orphans.push(n);
                }
            } else {
                self.net.edges.bump_age(s1, n);
                self.net.neurons.adapt(n, self.params.eta_n, x, &[]);
            }
        }
        self.remove_orphans(orphans);
        // 5. insertion with e_r = 0, 6. decay.
        self.insert_and_decay(Split::Zero);
    }
}

impl Model for Gng {
    fn kind(&self) -> ModelKind {
        ModelKind::Gng
    }
    fn present(&mut self, x: &[f64], _trajectory_start: bool) {
        self.step(x)
    }
    fn core(&self) -> &dyn ModelCore {
        &self.net
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    /// The reference: `Norm::dw` on every neuron, strict `<` in index order.
    fn brute(g: &Gng, x: &[f64]) -> (usize, usize, f64) {
        let d: Vec<f64> = (0..g.net.neurons.len())
            .map(|i| g.params.norm.dw(x, &g.weight(i)))
            .collect();
        let mut s1 = usize::MAX;
        for i in 0..d.len() {
            if !g.net.recent.contains(&i) && (s1 == usize::MAX || d[i] < d[s1]) {
                s1 = i;
            }
        }
        let mut s2 = usize::MAX;
        for i in 0..d.len() {
            if i != s1 && (s2 == usize::MAX || d[i] < d[s2]) {
                s2 = i;
            }
        }
        (s1, s2, d[s1])
    }

    #[test]
    fn pruned_bmu_search_equals_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for norm in [Norm::Euclid, Norm::EuclidCos] {
            for blocked in [0usize, 2] {
                let p = GngParams {
                    norm,
                    blocked,
                    ..GngParams::default()
                };
                let mut w: Vec<Vec<f64>> = (0..300)
                    .map(|_| (0..6).map(|_| rng.random_range(-2.0..2.0)).collect())
                    .collect();
                // Exact duplicates and a zero vector exercise ties and the cos guard.
                w[17] = w[3].clone();
                w[40] = vec![0.0; 6];
                let mut g = Gng::with_weights(&p, &w, 1).unwrap();
                g.net.recent.extend([5usize, 3]);
                g.net.recent.truncate(blocked);
                for k in 0..2000 {
                    let x: Vec<f64> = if k % 7 == 0 {
                        w[3].clone()
                    } else {
                        (0..6).map(|_| rng.random_range(-2.0..2.0)).collect()
                    };
                    let want = brute(&g, &x);
                    let got = g.bmu2(&x);
                    assert_eq!(got.0, want.0, "{norm:?} B={blocked}");
                    assert_eq!(got.1, want.1, "{norm:?} B={blocked}");
                    assert_eq!(got.2.to_bits(), want.2.to_bits());
                }
            }
        }
    }
}
