//! The temporal context shared by the merge and γ models (SPEC §0.3, §3, §5, §6, §8, §9).
//!
//! The merge context is the γ-context with depth K = 1, so one mechanism
//! serves MNG, MSOM, MGNG (K = 1) and γ-SOM, γ-GNG (K ≥ 1):
//! `C_k(t) = β·c^k_{I(t−1)} + (1−β)·c^{k−1}_{I(t−1)}`, `c^0 ≡ w`, built from the
//! previous winner's pre-update values, and the distance
//! `d = α_0·Dw(x, w)² + Σ_k α_k·‖C_k − c^k‖²` with `α_0 = 1 − α`,
//! `α_k = α·(K−k+1)/Σ_{j=1..K} j`.

use super::distance::{dist2, Norm};

/// What the global context becomes at the first sample of a trajectory (SPEC §0.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContextReset {
    /// `C_k := x_first` (default: trajectories start at rest).
    #[default]
    First,
    /// `C_k := 0` (the MGNG listing's `C_1 := 0`).
    Zero,
    /// Never reset (samples treated as one long sequence).
    CarryOver,
}

/// The γ-context parameters and the global context state.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GammaContext {
    /// Depth K (1 = merge context).
    pub depth: usize,
    /// Weight of the context terms in the distance.
    pub alpha: f64,
    /// Memory weight β of the recursion.
    pub beta: f64,
    /// Reset policy at trajectory starts.
    pub reset: ContextReset,
    /// Global contexts `C_1..C_K`, flat `K × dof`.
    pub global: Vec<f64>,
    /// Joints per vector.
    dof: usize,
}

impl GammaContext {
    /// A context of depth `depth` for `dof` joints, global context zero.
    pub fn new(depth: usize, alpha: f64, beta: f64, reset: ContextReset, dof: usize) -> Self {
        assert!(depth >= 1, "context depth K must be >= 1");
        GammaContext {
            depth,
            alpha,
            beta,
            reset,
            global: vec![0.0; depth * dof],
            dof,
        }
    }

    /// Weight `α_k` of context term k (k = 0 is the weight term).
    pub fn alpha_k(&self, k: usize) -> f64 {
        if k == 0 {
            return 1.0 - self.alpha;
        }
        let kk = self.depth as f64;
        let sum = kk * (kk + 1.0) / 2.0;
        self.alpha * (kk - k as f64 + 1.0) / sum
    }

    /// Global context `C_k` (k in 1..=K).
    pub fn global_k(&self, k: usize) -> &[f64] {
        &self.global[(k - 1) * self.dof..k * self.dof]
    }

    /// Applies the reset policy at the first sample `x` of a trajectory.
    pub fn reset_at_trajectory_start(&mut self, x: &[f64]) {
        match self.reset {
            ContextReset::First => {
                for c in self.global.chunks_exact_mut(self.dof) {
                    c.copy_from_slice(x);
                }
            }
            ContextReset::Zero => self.global.iter_mut().for_each(|v| *v = 0.0),
            ContextReset::CarryOver => {}
        }
    }

    /// Context-aware distance of a neuron with weight `w` and contexts `c` (flat `K × dof`).
    #[inline]
    pub fn distance(&self, norm: Norm, x: &[f64], w: &[f64], c: &[f64]) -> f64 {
        let dw = norm.dw(x, w);
        let mut d = self.alpha_k(0) * dw * dw;
        for k in 1..=self.depth {
            d += self.alpha_k(k) * dist2(self.global_k(k), &c[(k - 1) * self.dof..k * self.dof]);
        }
        d
    }

    /// Builds the next global context from the winner's pre-update weight `w` and contexts `c`:
    /// `C_k = β·c^k + (1−β)·c^{k−1}`, `c^0 = w`.
    pub fn advance(&mut self, w: &[f64], c: &[f64]) {
        let dof = self.dof;
        for k in 1..=self.depth {
            let prev = if k == 1 {
                w
            } else {
                &c[(k - 2) * dof..(k - 1) * dof]
            };
            let ck = &c[(k - 1) * dof..k * dof];
            for d in 0..dof {
                self.global[(k - 1) * dof + d] = self.beta * ck[d] + (1.0 - self.beta) * prev[d];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_weights_sum_to_one() {
        let g = GammaContext::new(3, 0.3, 0.7, ContextReset::First, 2);
        let s: f64 = (0..=3).map(|k| g.alpha_k(k)).sum();
        assert!((s - 1.0).abs() < 1e-12);
        // K = 3: ω = 3/6, 2/6, 1/6.
        assert!((g.alpha_k(1) - 0.3 * 0.5).abs() < 1e-12);
        assert!((g.alpha_k(3) - 0.3 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn depth_one_is_the_merge_context() {
        let mut g = GammaContext::new(1, 0.3, 0.7, ContextReset::First, 2);
        g.advance(&[1.0, 0.0], &[0.0, 1.0]);
        // (1−β)w + βc
        assert!((g.global_k(1)[0] - 0.3).abs() < 1e-12);
        assert!((g.global_k(1)[1] - 0.7).abs() < 1e-12);
        let d = g.distance(Norm::Euclid, &[1.0, 0.0], &[0.0, 0.0], &[0.3, 0.7]);
        assert!((d - 0.7).abs() < 1e-12); // (1−α)·1 + α·0
    }
}
