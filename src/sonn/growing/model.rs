//! The growth step shared by MGNG and γ-GNG ([`ContextGng`]): MGNG's 18-step listing
//! (SPEC §5) with the merge context generalised to the γ-context of depth K (§6).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::super::context::GammaContext;
use super::super::distance::dist2;
use super::super::entropy::{self, EntropyAlpha};
use super::super::{params, Init, ParamError};
use super::config::{ContextInit, GrowthConfig, Insertion, MergedDistance, SecondWinner};
use super::edges::Edges;
use super::insertion;
use super::net::Net;
use super::neurons::{DistanceQuery, Neurons};
use super::winners::{self, SearchState};

/// A growing network with γ-context (K = 1: merge context): MGNG's 18-step listing
/// (SPEC §5) generalised to depth K (§6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContextGng {
    cfg: GrowthConfig,
    pub(crate) net: Net,
    ctx: GammaContext,
    rng: ChaCha8Rng,
    entropy: Option<EntropyAlpha>,
    #[serde(skip)]
    search: SearchState,
}

impl ContextGng {
    /// n0 neurons at random distinct samples (`c = w`, counter 0), no edges (SPEC §0.5).
    pub fn new(cfg: GrowthConfig, init: &Init) -> Result<Self, ParamError> {
        cfg.validate()?;
        let data = init.data;
        let dof = data.dof();
        if data.n_samples() < cfg.start_size {
            return Err(ParamError::Data(format!(
                "{} samples, but start_size = {} distinct samples are needed: give more data or lower start_size",
                data.n_samples(),
                cfg.start_size
            )));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(init.seed);
        let picks = rand::seq::index::sample(&mut rng, data.n_samples(), cfg.start_size);
        let mut neurons = Neurons::new(dof, cfg.depth);
        let (mut lo, mut hi) = (vec![f64::INFINITY; dof], vec![f64::NEG_INFINITY; dof]);
        if cfg.context_init == ContextInit::Random {
            for q in data.flat().chunks_exact(dof) {
                for j in 0..dof {
                    lo[j] = lo[j].min(q[j]);
                    hi[j] = hi[j].max(q[j]);
                }
            }
        }
        for k in picks.iter() {
            let w = data.sample(k);
            let c: Vec<f64> = match cfg.context_init {
                ContextInit::Weight => w.iter().copied().cycle().take(cfg.depth * dof).collect(),
                ContextInit::Random => (0..cfg.depth * dof)
                    .map(|m| {
                        use rand::Rng;
                        let j = m % dof;
                        if hi[j] > lo[j] {
                            rng.random_range(lo[j]..=hi[j])
                        } else {
                            lo[j]
                        }
                    })
                    .collect(),
            };
            neurons.push(w, &c, 0.0);
        }
        let run_len = data.n_samples() as u64;
        Ok(Self::assemble(cfg, neurons, rng, run_len))
    }

    /// A network with given neurons (weights and flat `K × dof` contexts, counters 0) and
    /// no edges: pins the initial state for hand-computed examples and tests.
    pub fn with_neurons(
        cfg: GrowthConfig,
        dof: usize,
        weights: &[Vec<f64>],
        contexts: &[Vec<f64>],
        seed: u64,
    ) -> Result<Self, ParamError> {
        let n = weights.len();
        let cfg = GrowthConfig {
            start_size: n,
            max_nodes: cfg.max_nodes.max(n),
            ..cfg
        };
        cfg.validate()?;
        if contexts.len() != n
            || weights.iter().any(|w| w.len() != dof)
            || contexts.iter().any(|c| c.len() != cfg.depth * dof)
        {
            return Err(ParamError::Data(format!(
                "need {n} weights of {dof} values and {n} contexts of depth × dof = {} values",
                cfg.depth * dof
            )));
        }
        let mut neurons = Neurons::new(dof, cfg.depth);
        for (w, c) in weights.iter().zip(contexts) {
            neurons.push(w, c, 0.0);
        }
        // No data here: a window of 0 ("one run") never closes.
        Ok(Self::assemble(
            cfg,
            neurons,
            ChaCha8Rng::seed_from_u64(seed),
            u64::MAX,
        ))
    }

    fn assemble(cfg: GrowthConfig, neurons: Neurons, rng: ChaCha8Rng, run_len: u64) -> Self {
        let dof = neurons.dof();
        let alpha = entropy::initial_alpha(&cfg.entropy_alpha, cfg.alpha);
        ContextGng {
            ctx: GammaContext::new(cfg.depth, alpha, cfg.beta, cfg.reset, dof),
            entropy: EntropyAlpha::from_setting(&cfg.entropy_alpha, neurons.len(), run_len),
            net: Net::new(dof, neurons, cfg.blocked),
            cfg,
            rng,
            search: SearchState::default(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &GrowthConfig {
        &self.cfg
    }

    /// Neuron store (weights, contexts, counters).
    pub fn neurons(&self) -> &Neurons {
        &self.net.neurons
    }

    /// Neurons, edges and counters (steps, deletions: [`crate::sonn::ModelCore`]).
    pub fn net(&self) -> &Net {
        &self.net
    }

    /// Edge store.
    pub fn edges(&self) -> &Edges {
        &self.net.edges
    }

    /// The global context (current `C_1..C_K`, α, β).
    pub fn context(&self) -> &GammaContext {
        &self.ctx
    }

    /// The random generator (kept for checkpoints; growth itself is deterministic).
    pub fn rng(&self) -> &ChaCha8Rng {
        &self.rng
    }

    /// Current α (changes only with the entropy option).
    pub fn alpha(&self) -> f64 {
        self.ctx.alpha
    }

    /// Distances of every neuron to `x` under the current global context (for tests).
    pub fn distances(&self, x: &[f64]) -> Vec<f64> {
        let a: Vec<f64> = (0..=self.cfg.depth).map(|k| self.ctx.alpha_k(k)).collect();
        let mut out = Vec::new();
        self.net
            .neurons
            .distances(self.cfg.norm, x, &self.ctx.global, &a, &mut out);
        out
    }

    /// Use the full scan instead of the pruned search (same results, slower): the
    /// reference the pruned search is tested against.
    pub fn set_exhaustive_search(&mut self, on: bool) {
        self.search.exhaustive = on;
    }

    /// Winner, second winner and the winner's distance for `x` under the current global
    /// context (exact; blocking applies to the winner only). Changes no state.
    pub fn select(&mut self, x: &[f64]) -> (usize, usize, f64) {
        let a: Vec<f64> = (0..=self.cfg.depth).map(|k| self.ctx.alpha_k(k)).collect();
        let plain = self.cfg.merged == MergedDistance::Plain;
        let q = DistanceQuery::new(self.cfg.norm, x, &self.ctx.global, &a, plain);
        let blocked = self.net.blocking(false);
        let mut buf = std::mem::take(&mut self.search.buf);
        let found = if self.search.exhaustive || a[0] <= 0.0 {
            // No weight term, no bound (or the reference scan): full scan.
            None
        } else {
            self.net.neurons.weight_d2(x, &mut buf);
            let hints = winners::hints(self.search.last, &self.net.edges);
            // Squared form: d ≥ a0‖x−w‖²; plain form: d ≥ a0‖x−w‖, i.e. ‖x−w‖² ≤ (U/a0)².
            // The factor is slack for rounding between the bound and the exact formula.
            let threshold = |u: f64| {
                if plain {
                    (u / a[0]).powi(2) * (1.0 + 1e-9) + 1e-300
                } else {
                    u / a[0] * (1.0 + 1e-9) + 1e-300
                }
            };
            let exact = |i| self.net.neurons.distance_one(i, &q);
            winners::pruned(&buf, &hints, &blocked, exact, threshold)
        };
        let (r, mut s, d) = match found {
            Some(((r, d), (s, _))) => (r, s, d),
            None => {
                if plain {
                    buf.clear();
                    buf.extend(
                        (0..self.net.neurons.len()).map(|i| self.net.neurons.distance_one(i, &q)),
                    );
                } else {
                    self.net
                        .neurons
                        .distances(self.cfg.norm, x, &self.ctx.global, &a, &mut buf);
                }
                let (r, s) = winners::full_scan(buf.len(), &blocked, |i| buf[i]);
                (r, s, buf[r])
            }
        };
        if self.cfg.second == SecondWinner::Weight {
            self.net.neurons.weight_d2(x, &mut buf);
            let mut best = f64::INFINITY;
            for (i, &v) in buf.iter().enumerate() {
                if i != r && v < best {
                    best = v;
                    s = i;
                }
            }
        }
        self.search.buf = buf;
        (r, s, d)
    }

    /// One step of the listing with sample `x` (SPEC §5 lines 6–16).
    pub fn present(&mut self, x: &[f64], trajectory_start: bool) {
        assert_eq!(
            x.len(),
            self.net.dof,
            "sample has the wrong number of joints"
        );
        self.net.t += 1;
        if trajectory_start {
            self.ctx.reset_at_trajectory_start(x);
        }
        // (6) winner r and second winner s by the context distance.
        let (r, s, d_r) = self.select(x);
        self.search.last = Some((r, s));
        self.net.note_winner(r);
        // (7) C_{t+1} from r's pre-update values; C_t is still needed for (11).
        let c_t = self.ctx.global.clone();
        let w_r = self.net.neurons.weight(r);
        let c_r = self.net.neurons.contexts(r);
        self.net.last_dist = Some(dist2(x, &w_r).sqrt());
        self.ctx.advance(&w_r, &c_r);
        // (8–9) create or refresh (r, s) at age 0.
        self.net.edges.connect(r, s);
        // (10) win counter (or Fritzke error).
        match self.cfg.insertion {
            Insertion::WinCounter => self.net.neurons.e[r] += 1.0,
            Insertion::GngError => self.net.neurons.e[r] += d_r,
        }
        if let Some(es) = &mut self.entropy {
            es.win(r);
        }
        // (11) adapt r and its neighbours (s included) toward x and C_t.
        self.net.neurons.adapt(r, self.cfg.eta_bmu, x, &c_t);
        for k in 0..self.net.edges.degree(r) {
            let n = self.net.edges.neighbors(r)[k].0 as usize;
            self.net.neurons.adapt(n, self.cfg.eta_n, x, &c_t);
        }
        // (12) age r's other edges; (r, s) stays at 0 [D].
        self.net.edges.age_incident(r, Some(s));
        // (13–14) expire old edges, delete neurons that lost their last edge (highest first,
        // so the lower indices stay valid).
        let lost = self.net.edges.expire_incident(r, self.cfg.max_edge_age);
        for &i in lost.iter().rev() {
            self.remove_neuron(i);
        }
        // (15) insertion.
        if self.net.t.is_multiple_of(self.cfg.lambda)
            && params::room_for(self.cfg.cap(), self.net.neurons.len(), 1)
        {
            self.insert();
        }
        // (16) decay.
        let counter_decay = self.cfg.counter_decay;
        self.net
            .neurons
            .e
            .iter_mut()
            .for_each(|e| *e *= counter_decay);
        if let Some(es) = &mut self.entropy {
            es.end_step(&mut self.ctx.alpha);
        }
    }

    fn remove_neuron(&mut self, i: usize) {
        self.net.remove_neuron(i);
        if let Some(es) = &mut self.entropy {
            es.remove_neuron(i);
        }
    }

    fn insert(&mut self) {
        let Some((q, f)) = insertion::insertion_pair(&self.net.neurons.e, &self.net.edges) else {
            return;
        };
        let (w, c) = self.net.neurons.midpoint(q, f);
        let el = insertion::split(
            &mut self.net.neurons.e,
            q,
            f,
            self.cfg.delta,
            self.cfg.split(),
        );
        self.net.insert_between(q, f, &w, &c, el);
        if let Some(es) = &mut self.entropy {
            es.push_neuron();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::context::ContextReset;
    use super::super::super::distance::Norm;
    use super::super::winners::two_best;
    use super::*;

    fn cfg(depth: usize, norm: Norm, lambda: u64, max_edge_age: u32) -> GrowthConfig {
        GrowthConfig {
            eta_bmu: 0.06,
            eta_n: 0.005,
            lambda,
            counter_decay: 0.995,
            delta: 0.3,
            max_edge_age,
            max_nodes: usize::MAX,
            start_size: 4,
            norm,
            blocked: 0,
            insertion: Insertion::WinCounter,
            depth,
            alpha: 0.3,
            beta: 0.7,
            reset: ContextReset::First,
            entropy_alpha: None,
            second: SecondWinner::Merged,
            merged: MergedDistance::Squared,
            context_init: ContextInit::Weight,
        }
    }

    /// The pruned search picks exactly what the full scan picks, at every step of a
    /// training run (both norms, K = 1 and 3), with its hints.
    #[test]
    fn pruned_search_equals_full_scan() {
        let mut d = crate::data::Dataset::new(6);
        for t in 0..40 {
            let flat: Vec<f64> = (0..30 * 6)
                .map(|k| ((t * 13 + k % 6) as f64 * 0.7).sin() + (k / 6) as f64 * 0.01)
                .collect();
            d.push_trajectory(&flat).unwrap();
        }
        for (depth, norm) in [
            (1, Norm::EuclidCos),
            (3, Norm::EuclidCos),
            (3, Norm::Euclid),
        ] {
            let cfg = cfg(depth, norm, 5, 30);
            let init = Init {
                data: &d,
                total_steps: 0,
                seed: 5,
            };
            let mut m = ContextGng::new(cfg, &init).unwrap();
            let mut checked = 0;
            for s in d.iter() {
                // Hints that repeat neurons (s is also a neighbour of r) must not matter.
                if !s.is_trajectory_start() {
                    let full = m.distances(s.q);
                    let (r, q) = two_best(&full, &[]);
                    let (pr, pq, pd) = m.select(s.q);
                    assert_eq!((pr, pq), (r, q), "step {}", m.net().t + 1);
                    assert_eq!(pd.to_bits(), full[r].to_bits());
                    checked += 1;
                }
                m.present(s.q, s.is_trajectory_start());
            }
            assert!(checked > 1000 && m.neurons().len() > 200);
        }
    }

    /// Whole runs with pruned and with full search end in bit-identical states.
    #[test]
    fn pruned_training_equals_full_training() {
        let mut d = crate::data::Dataset::new(6);
        for t in 0..120 {
            let flat: Vec<f64> = (0..41 * 6)
                .map(|k| ((t * 17 + k % 6) as f64 * 0.31).cos() + (k / 6) as f64 * 0.015)
                .collect();
            d.push_trajectory(&flat).unwrap();
        }
        for depth in [1, 3] {
            let cfg = cfg(depth, Norm::EuclidCos, 20, 100);
            let init = Init {
                data: &d,
                total_steps: 0,
                seed: 9,
            };
            let mut fast = ContextGng::new(cfg.clone(), &init).unwrap();
            let mut full = ContextGng::new(cfg, &init).unwrap();
            full.set_exhaustive_search(true);
            for _ in 0..2 {
                for s in d.iter() {
                    fast.present(s.q, s.is_trajectory_start());
                    full.present(s.q, s.is_trajectory_start());
                }
            }
            assert_eq!(fast.neurons(), full.neurons());
            assert_eq!(fast.edges(), full.edges());
        }
    }
}
