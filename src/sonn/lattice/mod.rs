//! The 2-D SOM lattice shared by SOM, MSOM and γ-SOM (SPEC §1, §8, §9).
//!
//! [`LatticeCore`] holds the neuron state as a flat structure of arrays
//! ("planes": one `n`-long array per weight joint, then one per context joint),
//! so that the per-step work — the BMU search over all neurons and the update
//! of every neuron — runs as contiguous loops the compiler vectorises.
//! SOM is the core with no context planes; MSOM and γ-SOM add `K·dof` planes.

mod pass;

use super::distance::Norm;
use super::params::{self, ParamError};
use super::ModelCore;
use pass::{run_pass, Pass};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// An `rows × cols` grid with unit spacing and row-major indices `i = row·cols + col`
/// (so BMU ties resolve like numpy's `argmin` over MiniSom's weight array, §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Lattice {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
}

impl Lattice {
    /// Number of neurons.
    pub fn n(&self) -> usize {
        self.rows * self.cols
    }

    /// Grid coordinate `(row, col)` of neuron `i`.
    pub fn coord(&self, i: usize) -> (usize, usize) {
        (i / self.cols, i % self.cols)
    }

    /// Number of 4-neighbour edges: `rows·(cols−1) + cols·(rows−1)` (= 2·n·(n−1) for n × n).
    pub fn n_edges(&self) -> usize {
        self.rows * self.cols.saturating_sub(1) + self.cols * self.rows.saturating_sub(1)
    }

    /// The 4-neighbour lattice edges as `[min, max]`, ascending.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let mut e = Vec::with_capacity(self.n_edges());
        for r in 0..self.rows {
            for c in 0..self.cols {
                let i = (r * self.cols + c) as u32;
                if c + 1 < self.cols {
                    e.push([i, i + 1]);
                }
                if r + 1 < self.rows {
                    e.push([i, i + self.cols as u32]);
                }
            }
        }
        e
    }

    /// Manhattan grid distance between neurons `i` and `j` (the lattice hop count).
    pub fn manhattan(&self, i: usize, j: usize) -> usize {
        let (ri, ci) = self.coord(i);
        let (rj, cj) = self.coord(j);
        ri.abs_diff(rj) + ci.abs_diff(cj)
    }
}

/// MiniSom's `asymptotic_decay`: `x0 / (1 + τ/(T/2))`, with the 0-based step `τ = t − 1`.
#[inline]
pub fn asymptotic_decay(x0: f64, tau: u64, total_steps: u64) -> f64 {
    x0 / (1.0 + tau as f64 / (total_steps as f64 / 2.0))
}

/// One axis of the separable Gaussian: `out[r] = exp(−(r − center)² / (2σ²))`.
/// MiniSom builds its neighbourhood the same way (outer product of two axis
/// Gaussians), so `h = row[r]·col[c]` reproduces it exactly with `rows + cols` exps.
pub fn gaussian_axis(center: usize, sigma: f64, out: &mut [f64]) {
    let d = 2.0 * sigma * sigma;
    for (r, o) in out.iter_mut().enumerate() {
        let dr = r as f64 - center as f64;
        *o = (-(dr * dr) / d).exp();
    }
}

/// Checks the map shape (the `rows`, `cols` keys).
pub(crate) fn check_shape(rows: usize, cols: usize) -> Result<Lattice, ParamError> {
    params::check("rows", rows, rows >= 1, "an integer >= 1")?;
    params::check("cols", cols, cols >= 1, "an integer >= 1")?;
    params::check(
        "cols",
        cols,
        rows * cols >= 2,
        "an integer with rows·cols >= 2 (a map needs two neurons)",
    )?;
    Ok(Lattice { rows, cols })
}

/// Checks the schedule keys shared by the SOM-family presets.
pub(crate) fn check_schedule(sigma0: f64, eta0: f64, cutoff: f64) -> Result<(), ParamError> {
    params::positive("sigma0", sigma0)?;
    params::rate("eta0", eta0)?;
    params::below_one(
        "neighbourhood_cutoff",
        cutoff,
        "in [0, 1) (0 = exact, no truncation; e.g. 1e-9)",
    )
}

/// The SOM/NG schedules decay over all T steps, so T must be known and positive.
pub(crate) fn check_total_steps(total_steps: u64) -> Result<(), ParamError> {
    params::check(
        "runs",
        "T = 0 steps",
        total_steps >= 1,
        "at least one step (T = runs·N >= 1): SOM/NG schedules decay over all T steps, give Init::total_steps",
    )
}

/// Checks given start weights: row-major `n × dof` for the lattice, and T ≥ 1 steps.
fn check_start(
    lat: &Lattice,
    dof: usize,
    weights: &[f64],
    total_steps: u64,
) -> Result<(), ParamError> {
    check_total_steps(total_steps)?;
    if dof == 0 || weights.len() != lat.n() * dof {
        return Err(ParamError::Data(format!(
            "{} weights given, a {}×{} map in {dof}-D needs {}",
            weights.len(),
            lat.rows,
            lat.cols,
            lat.n() * dof
        )));
    }
    Ok(())
}

/// Start weights of a model with `m` neurons, drawn from random distinct samples of
/// `init.data` (§0.5), with the model's generator that drew them; checks T ≥ 1 first.
pub(crate) fn start_from_samples(
    init: &crate::sonn::Init,
    m: usize,
) -> Result<(Vec<f64>, ChaCha8Rng), ParamError> {
    check_total_steps(init.total_steps)?;
    let mut rng = rng_from_seed(init.seed);
    let w = init_from_samples(init.data, m, &mut rng)?;
    Ok((w, rng))
}

/// Where a SOM-family map starts: its grid, row-major `n × dof` start weights, the T
/// of its schedules and the model's generator.
pub(crate) struct MapStart {
    lat: Lattice,
    dof: usize,
    weights: Vec<f64>,
    total_steps: u64,
    rng: ChaCha8Rng,
}

impl MapStart {
    /// Start weights from random distinct samples of `init.data` (§0.5).
    pub(crate) fn from_samples(lat: Lattice, init: &crate::sonn::Init) -> Result<Self, ParamError> {
        let (weights, rng) = start_from_samples(init, lat.n())?;
        Ok(MapStart {
            lat,
            dof: init.data.dof(),
            weights,
            total_steps: init.total_steps,
            rng,
        })
    }

    /// Given start weights (checked against the grid), the generator from `seed`.
    pub(crate) fn from_weights(
        lat: Lattice,
        dof: usize,
        weights: &[f64],
        total_steps: u64,
        seed: u64,
    ) -> Result<Self, ParamError> {
        check_start(&lat, dof, weights, total_steps)?;
        Ok(MapStart {
            lat,
            dof,
            weights: weights.to_vec(),
            total_steps,
            rng: rng_from_seed(seed),
        })
    }

    /// The core with `groups` vector groups (1 + K) on the schedule `σ0`, `η0`, `cutoff`,
    /// and the generator.
    pub(crate) fn core(
        self,
        groups: usize,
        sigma0: f64,
        eta0: f64,
        cutoff: f64,
    ) -> (LatticeCore, ChaCha8Rng) {
        let schedule = SomSchedule {
            sigma0,
            eta0,
            cutoff,
            total_steps: self.total_steps,
        };
        let core = LatticeCore::new(self.lat, self.dof, groups, &self.weights, schedule);
        (core, self.rng)
    }
}

/// `m` random distinct training samples (distinct sample indices), row-major `m × dof` (§0.5).
fn init_from_samples(
    data: &crate::data::Dataset,
    m: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<f64>, ParamError> {
    let n = data.n_samples();
    if n < m {
        return Err(ParamError::Data(format!(
            "{m} neurons need {m} distinct samples, the data set has {n}: \
             use a smaller map or more (or interpolated) data"
        )));
    }
    let idx = rand::seq::index::sample(rng, n, m);
    let mut w = Vec::with_capacity(m * data.dof());
    for k in idx.iter() {
        w.extend_from_slice(data.sample(k));
    }
    Ok(w)
}

/// A fresh generator for model `seed`.
pub(crate) fn rng_from_seed(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// The SOM schedule settings: `η(τ)`, `σ(τ)` decay asymptotically over `total_steps`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SomSchedule {
    /// Initial neighbourhood radius σ0 (grid units).
    pub sigma0: f64,
    /// Initial learning rate η0.
    pub eta0: f64,
    /// Neighbourhood truncation (0 = exact).
    pub cutoff: f64,
    /// Total steps T.
    pub total_steps: u64,
}

/// The update of one step, applied lazily: it is fused with the next step's BMU
/// search (one pass over the planes instead of two). Readers see it applied.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pending {
    /// Winner of the step.
    pub bmu: u32,
    /// `η(τ)` of the step.
    pub eta: f64,
    /// `σ(τ)` of the step.
    pub sigma: f64,
    /// Plane targets of the step (`x`, then `C_1..C_K`).
    pub targets: Vec<f64>,
}

/// The SOM-family state: lattice, schedules and the neuron planes.
///
/// Planes `0..dof` are the weights; planes `dof·k .. dof·(k+1)` for `k = 1..=K` the
/// contexts `c^k`. The distance of neuron i to the targets `t` (the sample, then the
/// global contexts) is `Σ_g a_g · Σ_{d} (t_{g,d} − plane_{g,d}[i])²` with group weights
/// `a_g` (SOM: `a_0 = 1`; merge/γ: `α_0..α_K`).
///
/// A step's update `v_i ← v_i + (h_{bmu,i}·η)·(t − v_i)` is kept in [`Pending`] and
/// applied row by row during the next step's BMU search, while the row is in L1.
/// The arithmetic per value is the same as an eager update, so results are identical;
/// [`LatticeCore::get`] and the other readers include the pending update.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LatticeCore {
    /// The grid.
    pub lattice: Lattice,
    /// Joints per vector.
    pub dof: usize,
    /// Number of vector groups: 1 (weights) + K (contexts).
    pub groups: usize,
    /// `groups·dof` planes of `n` values each, flat (without the pending update).
    planes: Vec<f64>,
    /// The last step's update, not yet written into `planes`.
    pending: Option<Pending>,
    /// Initial neighbourhood radius σ0 (grid units).
    pub sigma0: f64,
    /// Initial learning rate η0.
    pub eta0: f64,
    /// Neighbourhood truncation: skip neurons with `h < cutoff` (0 = exact, the default).
    pub cutoff: f64,
    /// Total steps `T` of the schedules.
    pub total_steps: u64,
    /// Global 1-based step of the last update (0 before training).
    pub t: u64,
    /// Winner of the last step.
    pub last_bmu: Option<u32>,
    #[serde(skip)]
    scratch: Scratch,
}

/// Per-step buffers (not part of the state).
#[derive(Debug, Clone, Default, PartialEq)]
struct Scratch {
    hr: Vec<f64>,
    hc: Vec<f64>,
    grow: Vec<f64>,
    acc: Vec<f64>,
    s: Vec<f64>,
}

/// What the fused pass needs to know about the pending update.
struct PendingView<'a> {
    bc: usize,
    eta: f64,
    targets: &'a [f64],
    hr: &'a [f64],
    hc: &'a [f64],
}

impl LatticeCore {
    /// A core with row-major `n × dof` weights; every context plane starts equal to
    /// the weights (`c_i := w_i`, §0.3).
    pub fn new(
        lattice: Lattice,
        dof: usize,
        groups: usize,
        weights: &[f64],
        schedule: SomSchedule,
    ) -> Self {
        let n = lattice.n();
        assert_eq!(weights.len(), n * dof, "weights must be n × dof");
        let mut planes = vec![0.0; groups * dof * n];
        for g in 0..groups {
            for d in 0..dof {
                let p = &mut planes[(g * dof + d) * n..(g * dof + d + 1) * n];
                for (i, v) in p.iter_mut().enumerate() {
                    *v = weights[i * dof + d];
                }
            }
        }
        LatticeCore {
            lattice,
            dof,
            groups,
            planes,
            pending: None,
            sigma0: schedule.sigma0,
            eta0: schedule.eta0,
            cutoff: schedule.cutoff,
            total_steps: schedule.total_steps.max(1),
            t: 0,
            last_bmu: None,
            scratch: Scratch::default(),
        }
    }

    /// Number of neurons.
    pub fn n(&self) -> usize {
        self.lattice.n()
    }

    /// The neighbourhood factor `h·η` of neuron `i` under the pending update, or `None`
    /// when it is skipped (truncation) or nothing is pending. Same operations as the pass.
    fn pending_gain(&self, i: usize) -> Option<(f64, &Pending)> {
        let p = self.pending.as_ref()?;
        let (br, bc) = self.lattice.coord(p.bmu as usize);
        let (r, c) = self.lattice.coord(i);
        let d = 2.0 * p.sigma * p.sigma;
        let axis = |a: usize, b: usize| {
            let x = a as f64 - b as f64;
            (-(x * x) / d).exp()
        };
        let h = axis(r, br) * axis(c, bc);
        if self.cutoff > 0.0 && h < self.cutoff {
            return None;
        }
        Some((h * p.eta, p))
    }

    /// Value of plane `(group, d)` for neuron `i` (with the pending update applied).
    #[inline]
    pub fn get(&self, group: usize, d: usize, i: usize) -> f64 {
        let p = group * self.dof + d;
        let v = self.planes[p * self.n() + i];
        match self.pending_gain(i) {
            Some((g, pend)) => v + g * (pend.targets[p] - v),
            None => v,
        }
    }

    /// Vector `group` of neuron `i` as stored, without the pending update: right after
    /// [`LatticeCore::step`] this is the step's pre-update value (§0.3).
    pub fn raw_vector(&self, group: usize, i: usize) -> Vec<f64> {
        let n = self.n();
        (0..self.dof)
            .map(|d| self.planes[(group * self.dof + d) * n + i])
            .collect()
    }

    /// Vector `group` (0 = weight, k = context k) of neuron `i`.
    pub fn vector(&self, group: usize, i: usize) -> Vec<f64> {
        (0..self.dof).map(|d| self.get(group, d, i)).collect()
    }

    /// All contexts `c^1..c^K` of neuron `i`, flat `K × dof` (the layout of `GammaContext`).
    pub fn contexts(&self, i: usize) -> Vec<f64> {
        (1..self.groups).flat_map(|g| self.vector(g, i)).collect()
    }

    /// All planes with the pending update applied (`groups·dof` planes of `n`).
    pub fn planes(&self) -> Vec<f64> {
        let mut c = self.clone();
        c.flush();
        c.planes
    }

    /// Row-major `n × dof` weights.
    pub fn weights_row_major(&self) -> Vec<f64> {
        let n = self.n();
        let mut c = self.clone();
        c.flush();
        let mut w = vec![0.0; n * self.dof];
        for d in 0..self.dof {
            let p = &c.planes[d * n..(d + 1) * n];
            for (i, v) in p.iter().enumerate() {
                w[i * self.dof + d] = *v;
            }
        }
        w
    }

    /// The planning graph: row-major weights and the 4-neighbour lattice.
    pub fn planning_graph(&self) -> crate::graph::Graph {
        crate::graph::Graph::new(self.dof, self.weights_row_major(), self.lattice.edges())
            .expect("lattice edges are valid by construction")
    }

    /// `η(τ)` and `σ(τ)` for the 0-based step `tau`.
    pub fn schedule(&self, tau: u64) -> (f64, f64) {
        (
            asymptotic_decay(self.eta0, tau, self.total_steps),
            asymptotic_decay(self.sigma0, tau, self.total_steps),
        )
    }

    /// Writes the pending update into the planes.
    pub fn flush(&mut self) {
        self.pass(None, &[], Norm::Euclid);
    }

    /// The BMU of `targets` on the current state (lowest index on ties), without a step.
    /// Works on a copy (the pending update must be applied first): for inspection and
    /// tests, not for the training loop, which uses [`LatticeCore::step`].
    pub fn bmu(&self, targets: &[f64], group_weights: &[f64], norm: Norm) -> usize {
        let mut c = self.clone();
        c.pass(Some(targets), group_weights, norm)
            .expect("a search pass returns a BMU")
    }

    /// One step: applies the pending update, finds the BMU of `targets`
    /// (`Σ_g a_g Σ_d (t_{g,d} − plane)²`; with `EuclidCos` the weight term is
    /// `(‖x−w‖ + 1 − cos)²`), and schedules this step's update toward `targets`.
    /// Returns the BMU. Read the winner's pre-update values with [`LatticeCore::get`]
    /// right after (they are this step's pre-update state).
    pub fn step(&mut self, targets: &[f64], group_weights: &[f64], norm: Norm) -> usize {
        debug_assert_eq!(targets.len(), self.groups * self.dof);
        debug_assert_eq!(group_weights.len(), self.groups);
        let b = self
            .pass(Some(targets), group_weights, norm)
            .expect("a search pass returns a BMU");
        self.t += 1;
        self.last_bmu = Some(b as u32);
        let (eta, sigma) = self.schedule(self.t - 1);
        self.pending = Some(Pending {
            bmu: b as u32,
            eta,
            sigma,
            targets: targets.to_vec(),
        });
        b
    }

    /// Applies the pending update (if any) and, with `search`, finds the BMU, row by row.
    fn pass(&mut self, search: Option<&[f64]>, gw: &[f64], norm: Norm) -> Option<usize> {
        let Lattice { rows, cols } = self.lattice;
        let pending = self.pending.take();
        let mut sc = std::mem::take(&mut self.scratch);
        sc.hr.resize(rows, 0.0);
        sc.hc.resize(cols, 0.0);
        sc.grow.resize(cols, 0.0);
        sc.acc.resize(cols, 0.0);
        sc.s.resize(cols, 0.0);
        let view = pending.as_ref().map(|p| {
            let (br, bc) = self.lattice.coord(p.bmu as usize);
            gaussian_axis(br, p.sigma, &mut sc.hr);
            gaussian_axis(bc, p.sigma, &mut sc.hc);
            (bc, p.eta)
        });
        let Scratch {
            hr,
            hc,
            grow,
            acc,
            s,
        } = &mut sc;
        let pv = match (&pending, view) {
            (Some(p), Some((bc, eta))) => Some(PendingView {
                bc,
                eta,
                targets: &p.targets,
                hr,
                hc,
            }),
            _ => None,
        };
        let best = run_pass(Pass {
            core: self,
            pv: pv.as_ref(),
            search,
            gw,
            norm,
            grow,
            acc,
            s,
        });
        self.scratch = sc;
        best
    }
}

impl ModelCore for LatticeCore {
    fn n_neurons(&self) -> usize {
        self.n()
    }
    fn n_edges(&self) -> usize {
        self.lattice.n_edges()
    }
    fn graph(&self) -> crate::graph::Graph {
        self.planning_graph()
    }
    fn steps(&self) -> u64 {
        self.t
    }
    fn dof(&self) -> usize {
        self.dof
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_count_and_coords() {
        let l = Lattice { rows: 3, cols: 4 };
        assert_eq!(l.edges().len(), l.n_edges());
        assert_eq!(l.n_edges(), 3 * 3 + 4 * 2);
        assert_eq!(l.coord(7), (1, 3));
        assert_eq!(l.manhattan(0, 11), 5);
    }
}
