//! Merge Neural Gas, MNG (SPEC §3): NG ranking and schedules (shared with
//! `ng.rs`) on the merge distance of the shared [`GammaContext`] (K = 1), and
//! the entropy-controlled α option that MNG and MSOM/γ-SOM share.

use super::context::{ContextReset, GammaContext};
use super::distance::{dist2, Norm};
use super::gamma_som::check_unit;
use super::lattice::{self, out_of_range};
use super::ng::{GasCore, NgParams, NO_CHL_REASON};
use super::{Init, Model, ModelKind, ParamError};
use crate::graph::Graph;
use rand_chacha::ChaCha8Rng;

/// Settings of the entropy α controller (§3; reconstructed, §13.7).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EntropyAlphaParams {
    /// Window W in steps (0 = one run, N).
    pub window: u64,
    /// Momentum μ.
    pub momentum: f64,
    /// Gain κ.
    pub gain: f64,
    /// Upper clamp α_max.
    pub alpha_max: f64,
}

impl Default for EntropyAlphaParams {
    fn default() -> Self {
        EntropyAlphaParams {
            window: 0,
            momentum: 0.9,
            gain: 0.1,
            alpha_max: 0.5,
        }
    }
}

impl EntropyAlphaParams {
    /// Range checks (keys as in the presets).
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(0.0..1.0).contains(&self.momentum) {
            return Err(out_of_range(
                "entropy_momentum",
                self.momentum,
                "0 <= momentum < 1",
            ));
        }
        if !(self.gain >= 0.0 && self.gain.is_finite()) {
            return Err(out_of_range(
                "entropy_gain",
                self.gain,
                "a finite number >= 0",
            ));
        }
        check_unit("alpha_max", self.alpha_max)
    }
}

/// The entropy α controller: every W steps, `H = −Σ p_i ln p_i` of the winner
/// frequencies in the window; `Δα ← μΔα + κ(H − H_prev)`, `α ← clamp(α + Δα, 0, α_max)`.
/// The first window only records `H_prev` (there is no previous entropy to compare) [D].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EntropyAlpha {
    /// Controller settings (window resolved to a step count).
    pub params: EntropyAlphaParams,
    counts: Vec<u32>,
    seen: u64,
    h_prev: Option<f64>,
    delta: f64,
}

impl EntropyAlpha {
    /// A controller over `n` neurons; `run_len` = N resolves `window = 0`.
    pub fn new(mut params: EntropyAlphaParams, n: usize, run_len: u64) -> Self {
        if params.window == 0 {
            params.window = run_len.max(1);
        }
        EntropyAlpha {
            params,
            counts: vec![0; n],
            seen: 0,
            h_prev: None,
            delta: 0.0,
        }
    }

    /// Entropy of the window's winner frequencies.
    pub fn entropy(&self) -> f64 {
        let total = self.seen as f64;
        self.counts
            .iter()
            .filter(|&&c| c > 0)
            .map(|&c| {
                let p = c as f64 / total;
                -p * p.ln()
            })
            .sum()
    }

    /// Counts a winner; at the end of a window updates `alpha`.
    pub fn record(&mut self, winner: usize, alpha: &mut f64) {
        self.counts[winner] += 1;
        self.seen += 1;
        if self.seen < self.params.window {
            return;
        }
        let h = self.entropy();
        if let Some(hp) = self.h_prev {
            self.delta = self.params.momentum * self.delta + self.params.gain * (h - hp);
            *alpha = (*alpha + self.delta).clamp(0.0, self.params.alpha_max);
        }
        self.h_prev = Some(h);
        self.counts.iter_mut().for_each(|c| *c = 0);
        self.seen = 0;
    }
}

/// MNG parameters (preset `[model]` keys): NG's, plus the merge context.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MngParams {
    /// Number of neurons M (10000).
    pub n_neurons: usize,
    /// Initial learning rate ε_i (0.5).
    pub eps_i: f64,
    /// Final learning rate ε_f (0.005).
    pub eps_f: f64,
    /// Initial neighbourhood range λ_i (10).
    pub lambda_i: f64,
    /// Final neighbourhood range λ_f (0.01).
    pub lambda_f: f64,
    /// Stop updating at the rank where `exp(−k/λ) < rank_cutoff` (0 = exact, default).
    pub rank_cutoff: f64,
    /// Competitive Hebbian edges (off: no edges).
    pub chl: bool,
    /// Initial maximum CHL edge age (20).
    pub age_i: f64,
    /// Final maximum CHL edge age (200).
    pub age_f: f64,
    /// Weight distance `Dw`: `euclid` (default) or `euclid+cos`.
    pub norm: Norm,
    /// Context weight α (0.3, §13.6).
    pub alpha: f64,
    /// Merge weight β (0.7).
    pub beta: f64,
    /// Global-context reset at trajectory starts: `first` (default), `zero`, `carry-over`.
    pub reset: ContextReset,
    /// Entropy-controlled α (off by default). When on, α starts at 0.
    pub entropy_alpha: bool,
    /// Entropy window in steps (0 = one run, N samples).
    pub entropy_window: u64,
    /// Momentum μ of the α controller.
    pub entropy_momentum: f64,
    /// Gain κ of the α controller.
    pub entropy_gain: f64,
    /// Upper clamp of α under entropy control.
    pub alpha_max: f64,
}

impl Default for MngParams {
    fn default() -> Self {
        let n = NgParams::default();
        let e = EntropyAlphaParams::default();
        MngParams {
            n_neurons: n.n_neurons,
            eps_i: n.eps_i,
            eps_f: n.eps_f,
            lambda_i: n.lambda_i,
            lambda_f: n.lambda_f,
            rank_cutoff: n.rank_cutoff,
            chl: n.chl,
            age_i: n.age_i,
            age_f: n.age_f,
            norm: n.norm,
            alpha: 0.3,
            beta: 0.7,
            reset: ContextReset::First,
            entropy_alpha: false,
            entropy_window: e.window,
            entropy_momentum: e.momentum,
            entropy_gain: e.gain,
            alpha_max: e.alpha_max,
        }
    }
}

impl MngParams {
    /// The NG part.
    pub fn ng(&self) -> NgParams {
        NgParams {
            n_neurons: self.n_neurons,
            eps_i: self.eps_i,
            eps_f: self.eps_f,
            lambda_i: self.lambda_i,
            lambda_f: self.lambda_f,
            rank_cutoff: self.rank_cutoff,
            chl: self.chl,
            age_i: self.age_i,
            age_f: self.age_f,
            norm: self.norm,
        }
    }

    fn entropy_params(&self) -> EntropyAlphaParams {
        EntropyAlphaParams {
            window: self.entropy_window,
            momentum: self.entropy_momentum,
            gain: self.entropy_gain,
            alpha_max: self.alpha_max,
        }
    }

    /// Range checks; the error names the offending key.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.ng().validate()?;
        check_unit("alpha", self.alpha)?;
        check_unit("beta", self.beta)?;
        self.entropy_params().validate()
    }
}

/// Merge Neural Gas.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mng {
    /// Parameters it was built with.
    pub params: MngParams,
    /// Neurons (`[w, c]` each), schedules, edges.
    pub core: GasCore,
    /// Global merge context (depth 1).
    pub ctx: GammaContext,
    /// Entropy α controller, when enabled.
    pub entropy: Option<EntropyAlpha>,
    rng: ChaCha8Rng,
}

impl Mng {
    /// An MNG initialised from random distinct samples; contexts start equal to weights.
    pub fn new(params: &MngParams, init: &Init) -> Result<Mng, ParamError> {
        params.validate()?;
        lattice::check_total_steps(init.total_steps)?;
        let mut rng = lattice::rng_from_seed(init.seed);
        let w = lattice::init_from_samples(init.data, params.n_neurons, &mut rng)?;
        Ok(Mng::build(
            params,
            init.data.dof(),
            &w,
            init.total_steps,
            init.data.n_samples() as u64,
            rng,
        ))
    }

    /// With given row-major `n × dof` initial weights (`n_neurons` is taken from them).
    pub fn from_weights(
        params: &MngParams,
        dof: usize,
        weights: &[f64],
        total_steps: u64,
        run_len: u64,
        seed: u64,
    ) -> Result<Mng, ParamError> {
        if dof == 0 || weights.is_empty() || !weights.len().is_multiple_of(dof) {
            return Err(ParamError::Data(format!(
                "{} weights are not a whole number of {dof}-D vectors",
                weights.len()
            )));
        }
        let mut p = params.clone();
        p.n_neurons = weights.len() / dof;
        p.validate()?;
        lattice::check_total_steps(total_steps)?;
        let rng = lattice::rng_from_seed(seed);
        Ok(Mng::build(&p, dof, weights, total_steps, run_len, rng))
    }

    fn build(
        p: &MngParams,
        dof: usize,
        w: &[f64],
        total: u64,
        run_len: u64,
        rng: ChaCha8Rng,
    ) -> Mng {
        let n = w.len() / dof;
        let alpha = if p.entropy_alpha { 0.0 } else { p.alpha };
        Mng {
            params: p.clone(),
            core: GasCore::new(&p.ng(), 2, dof, w, total),
            ctx: GammaContext::new(1, alpha, p.beta, p.reset, dof),
            entropy: p
                .entropy_alpha
                .then(|| EntropyAlpha::new(p.entropy_params(), n, run_len)),
            rng,
        }
    }

    /// Winner of the last step.
    pub fn last_bmu(&self) -> Option<usize> {
        self.core.last_bmu.map(|b| b as usize)
    }

    /// The random generator (kept for checkpoints; drawn from only at init).
    pub fn rng(&self) -> &ChaCha8Rng {
        &self.rng
    }
}

/// `GammaContext::distance` (K = 1) of every neuron (`[w, c]` rows of `v`) into `out`,
/// with the α weights hoisted out of the loop; the same operations in the same order,
/// so the values are bit-identical (tested).
fn merge_distances(
    ctx: &GammaContext,
    norm: Norm,
    x: &[f64],
    v: &[f64],
    dof: usize,
    out: &mut [f64],
) {
    let a0 = ctx.alpha_k(0);
    let a1 = ctx.alpha_k(1);
    let cg = ctx.global_k(1);
    for (d, nv) in out.iter_mut().zip(v.chunks_exact(2 * dof)) {
        let (w, c) = nv.split_at(dof);
        let dw = norm.dw(x, w);
        let mut e = a0 * dw * dw;
        e += a1 * dist2(cg, c);
        *d = e;
    }
}

impl Model for Mng {
    fn kind(&self) -> ModelKind {
        ModelKind::Mng
    }
    fn present(&mut self, x: &[f64], trajectory_start: bool) {
        if trajectory_start {
            self.ctx.reset_at_trajectory_start(x);
        }
        let dof = self.core.dof;
        let n = self.core.n();
        let norm = self.params.norm;
        let mut dist = std::mem::take(self.core.dist_mut());
        merge_distances(&self.ctx, norm, x, &self.core.v, dof, &mut dist[..n]);
        *self.core.dist_mut() = dist;
        let mut targets = Vec::with_capacity(2 * dof);
        targets.extend_from_slice(x);
        targets.extend_from_slice(self.ctx.global_k(1));
        let mut winner_pre = Vec::with_capacity(2 * dof);
        self.core.adapt(&targets, &mut winner_pre);
        self.ctx.advance(&winner_pre[..dof], &winner_pre[dof..]);
        if let (Some(e), Some(b)) = (self.entropy.as_mut(), self.core.last_bmu) {
            e.record(b as usize, &mut self.ctx.alpha);
        }
    }
    fn n_neurons(&self) -> usize {
        self.core.n()
    }
    fn n_edges(&self) -> usize {
        self.core.n_edges()
    }
    fn graph(&self) -> Graph {
        self.core.graph()
    }
    fn steps(&self) -> u64 {
        self.core.t
    }
    fn no_edges_reason(&self) -> Option<&'static str> {
        self.core.chl.is_none().then_some(NO_CHL_REASON)
    }
    fn dof(&self) -> usize {
        self.core.dof
    }
    fn last_bmu_distance(&self) -> Option<f64> {
        self.core.last_distance
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn hoisted_distance_is_bit_identical() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for norm in [Norm::Euclid, Norm::EuclidCos] {
            let mut ctx = GammaContext::new(1, 0.3, 0.7, ContextReset::First, 6);
            ctx.global
                .iter_mut()
                .for_each(|g| *g = rng.random_range(-2.0..2.0));
            let x: Vec<f64> = (0..6).map(|_| rng.random_range(-2.0..2.0)).collect();
            let v: Vec<f64> = (0..50 * 12).map(|_| rng.random_range(-2.0..2.0)).collect();
            let mut out = vec![0.0; 50];
            merge_distances(&ctx, norm, &x, &v, 6, &mut out);
            for (i, o) in out.iter().enumerate() {
                let nv = &v[i * 12..(i + 1) * 12];
                let want = ctx.distance(norm, &x, &nv[..6], &nv[6..]);
                assert_eq!(o.to_bits(), want.to_bits(), "neuron {i}, {norm:?}");
            }
        }
    }
}
