//! Merge Neural Gas, MNG (SPEC §3): NG ranking and schedules (shared with
//! `ng.rs`) on the merge distance of the shared [`GammaContext`] (K = 1), with the
//! shared entropy-controlled α option (`entropy.rs`).

use super::context::{ContextReset, GammaContext};
use super::distance::{dist2, Norm};
use super::entropy::{self, EntropyAlpha, EntropyAlphaParams};
use super::lattice;
use super::ng::{whole_vectors, GasCore, NgParams};
use super::params::{self, ParamError};
use super::{Init, Model, ModelCore, ModelKind};
use rand_chacha::ChaCha8Rng;

/// MNG parameters (preset `[params]` keys): [`NgParams`]' keys, in their order and
/// documented there, then the merge context. `Default` = the literature values, NG's
/// included (NG's `Default` is these narrowed). The field order is the order of the
/// bincode encoding in checkpoints: append, never reorder.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MngParams {
    pub n_neurons: usize,
    pub eps_i: f64,
    pub eps_f: f64,
    pub lambda_i: f64,
    pub lambda_f: f64,
    pub rank_cutoff: f64,
    pub chl: bool,
    pub age_i: f64,
    pub age_f: f64,
    pub norm: Norm,
    /// Context weight α (0.3, §13.6).
    pub alpha: f64,
    /// Merge weight β (0.7).
    pub beta: f64,
    /// Global-context reset at trajectory starts: `first` (default), `zero`, `carry-over`.
    pub reset: ContextReset,
    /// Entropy-controlled α (off by default). When on, α starts at 0.
    #[serde(with = "entropy::setting")]
    pub entropy_alpha: Option<EntropyAlphaParams>,
}

impl Default for MngParams {
    fn default() -> Self {
        MngParams {
            n_neurons: 10_000,
            eps_i: 0.5,
            eps_f: 0.005,
            lambda_i: 10.0,
            lambda_f: 0.01,
            rank_cutoff: 0.0,
            chl: false,
            age_i: 20.0,
            age_f: 200.0,
            norm: Norm::Euclid,
            alpha: 0.3,
            beta: 0.7,
            reset: ContextReset::First,
            entropy_alpha: None,
        }
    }
}

/// NG's defaults: MNG's NG keys (here, so that the values are written once and `ng.rs`
/// does not depend on this file).
impl Default for NgParams {
    fn default() -> Self {
        MngParams::default().narrow()
    }
}

impl MngParams {
    /// The NG keys of these parameters.
    pub fn narrow(&self) -> NgParams {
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

    /// Range checks; the error names the offending key.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.narrow().validate()?;
        params::unit("alpha", self.alpha)?;
        params::unit("beta", self.beta)?;
        EntropyAlphaParams::validate_option(&self.entropy_alpha)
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
        let (w, rng) = lattice::start_from_samples(init, params.n_neurons)?;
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
        let mut p = params.clone();
        p.n_neurons = whole_vectors(dof, weights)?;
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
        let alpha = entropy::initial_alpha(&p.entropy_alpha, p.alpha);
        Mng {
            params: p.clone(),
            core: GasCore::new(&p.narrow(), 2, dof, w, total),
            ctx: GammaContext::new(1, alpha, p.beta, p.reset, dof),
            entropy: EntropyAlpha::from_setting(&p.entropy_alpha, n, run_len),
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

impl Mng {
    /// One MNG step: merge distances, NG ranking and update, next global context.
    fn merge_step(&mut self, x: &[f64], trajectory_start: bool) {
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
}

impl Model for Mng {
    fn kind(&self) -> ModelKind {
        ModelKind::Mng
    }
    fn present(&mut self, x: &[f64], trajectory_start: bool) {
        self.merge_step(x, trajectory_start)
    }
    fn core(&self) -> &dyn ModelCore {
        &self.core
    }
}

#[cfg(test)]
mod tests {
    use super::super::context::ContextReset;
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
