//! The conservative motion bound: how far any capsule point can move along a straight
//! joint-space segment.

use super::Robot;

impl Robot {
    /// Upper bound (m) on how far any point of any capsule moves along the straight
    /// joint-space segment `qa → qb`.
    ///
    /// A point at distance `r` from a revolute axis moves at `r·|q̇|`; along the segment
    /// every joint turns monotonically, so the path length of any capsule point is at most
    /// `Σ_j |Δq_j| · R_j`, where `R_j` bounds the distance from joint `j`'s origin to any
    /// point of a capsule that joint `j` moves (chain offsets beyond `j`, plus the capsule's
    /// farthest end point, plus its radius). `R_j` does not depend on `q`, so the bound is
    /// exact-conservative for every segment.
    pub fn max_point_displacement(&self, qa: &[f64], qb: &[f64]) -> f64 {
        qa.iter()
            .zip(qb)
            .zip(&self.reach)
            .map(|((a, b), r)| (b - a).abs() * r)
            .sum()
    }

    /// The per-joint reach `R_j` used by [`Robot::max_point_displacement`] (m).
    pub fn joint_reach(&self) -> &[f64] {
        &self.reach
    }

    /// Per-capsule form of [`Robot::max_point_displacement`]: `out[c]` bounds how far any
    /// point of capsule `c` moves along `qa → qb`, `Σ_j |Δq_j| · R_jc` with `R_jc` the
    /// reach of joint `j` to capsule `c` alone (0 for joints that do not move it), so
    /// `out[c] <= max_point_displacement(qa, qb)`. Allocates nothing.
    ///
    /// # Panics
    /// If `out` is shorter than [`Robot::n_capsules`].
    pub fn capsule_displacements(&self, qa: &[f64], qb: &[f64], out: &mut [f64]) {
        let nc = self.capsules.len();
        out[..nc].fill(0.0);
        for (j, (a, b)) in qa.iter().zip(qb).enumerate().take(self.dof()) {
            let d = (b - a).abs();
            for (o, r) in out[..nc]
                .iter_mut()
                .zip(&self.capsule_reach[j * nc..(j + 1) * nc])
            {
                *o += d * r;
            }
        }
    }
}
