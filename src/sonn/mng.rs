//! Merge Neural Gas, MNG (SPEC §3): NG ranking and schedules (shared with
//! `ng.rs`) on the merge distance of the shared [`GammaContext`] (K = 1), with the
//! shared entropy-controlled α option (`entropy.rs`).

use super::context::GammaContext;
use super::distance::{dist2, Norm};
use super::entropy::{self, EntropyAlpha, EntropyAlphaParams};
use super::lattice;
use super::ng::{whole_vectors, GasCore};
use super::params::{self, ParamError};
use super::{impl_model, Init, ModelKind};
use rand_chacha::ChaCha8Rng;

pub use super::ng::MngParams;

impl MngParams {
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

impl_model!(Mng, ModelKind::Mng, core, |m, x, start| m
    .merge_step(x, start));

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
