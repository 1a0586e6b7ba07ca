//! The sphere model of the arm: a conservative cover of every collision
//! capsule by a few spheres, the geometry the vectorized checker
//! ([`crate::scene::simd`]) tests.
//!
//! # The rule
//! A capsule with axis `a → b` (length `L`) and radius `r` is covered by
//! `n ≥ 2` spheres centred on the axis at `a + i/(n−1)·(b − a)`, spaced
//! `s = L/(n−1)`, each of radius `R = √(r² + (s/2)²)`; `n` is the smallest
//! count with `R ≤ r + excess`. A capsule of length 0 is one sphere of radius
//! `r`. The model keeps each capsule's axis and radius too: the checker
//! first compares the capsule's axis-aligned box with an obstacle's, so most
//! capsule/obstacle pairs are cleared without a sphere.
//!
//! # Why it covers
//! Take a point `p` of the capsule and its closest axis point `x`. If `x` is
//! an end (`a` or `b`), `p` lies within `r` of that end, which is a centre.
//! Otherwise `p − x` is perpendicular to the axis and the nearest centre `c`
//! lies on the axis within `s/2` of `x`, so
//! `|p − c|² = |p − x|² + |x − c|² ≤ r² + (s/2)² = R²`. Every point of the
//! capsule lies in some sphere; the spheres reach at most `excess` beyond the
//! capsule (`R − r ≤ excess`), which is the model's only extra conservatism.

use super::Robot;

/// Default largest distance (m) a covering sphere reaches beyond its capsule.
pub const SPHERE_EXCESS_M: f64 = 0.004;

/// A sphere in a link frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre in the frame of the capsule's link.
    pub center: [f64; 3],
    /// Radius.
    pub radius: f64,
}

/// The spheres of one capsule (order of [`Robot::capsules`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CapsuleSpheres {
    /// Index of the capsule's link along the chain (0 = root).
    pub link_index: usize,
    /// The capsule's axis end points in the link frame.
    pub axis: [[f64; 3]; 2],
    /// The capsule's radius.
    pub radius: f64,
    /// Cover the capsule (see the module doc).
    pub cover: Vec<Sphere>,
}

/// Every capsule's spheres, tool last.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereModel {
    /// Per capsule.
    pub capsules: Vec<CapsuleSpheres>,
    /// The largest reach of a sphere beyond its capsule (m).
    pub excess: f64,
}

impl SphereModel {
    /// Total covering spheres.
    pub fn n_spheres(&self) -> usize {
        self.capsules.iter().map(|c| c.cover.len()).sum()
    }
}

/// Covering spheres of the capsule `a → b`, radius `r` (see the module doc).
pub fn cover_capsule(a: [f64; 3], b: [f64; 3], r: f64, excess: f64) -> Vec<Sphere> {
    let d: [f64; 3] = std::array::from_fn(|k| b[k] - a[k]);
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if len <= 0.0 {
        return vec![Sphere {
            center: a,
            radius: r,
        }];
    }
    // Largest spacing with √(r² + (s/2)²) ≤ r + excess.
    let excess = excess.max(1e-6);
    let half = ((r + excess).powi(2) - r * r).sqrt();
    let n = ((len / (2.0 * half)).ceil() as usize + 1).max(2);
    let s = len / (n - 1) as f64;
    let radius = (r * r + 0.25 * s * s).sqrt();
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            Sphere {
                center: std::array::from_fn(|k| a[k] + t * d[k]),
                radius,
            }
        })
        .collect()
}

impl Robot {
    /// The sphere model of the collision capsules, each covering sphere at most
    /// `excess` metres beyond its capsule.
    pub fn sphere_model(&self, excess: f64) -> SphereModel {
        let capsules = self
            .capsules
            .iter()
            .map(|c| {
                let (a, b) = ([c.a.x, c.a.y, c.a.z], [c.b.x, c.b.y, c.b.z]);
                CapsuleSpheres {
                    link_index: c.link_index,
                    axis: [a, b],
                    radius: c.radius,
                    cover: cover_capsule(a, b, c.radius, excess),
                }
            })
            .collect();
        SphereModel {
            capsules,
            excess: excess.max(1e-6),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist_to_segment(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
        let d: [f64; 3] = std::array::from_fn(|k| b[k] - a[k]);
        let dd = d.iter().map(|x| x * x).sum::<f64>();
        let t = if dd > 0.0 {
            ((0..3).map(|k| (p[k] - a[k]) * d[k]).sum::<f64>() / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (0..3)
            .map(|k| (p[k] - a[k] - t * d[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    #[test]
    fn every_capsule_point_is_in_a_sphere_and_no_sphere_reaches_far() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let robot = Robot::ur3();
        let model = robot.sphere_model(SPHERE_EXCESS_M);
        for (c, caps) in robot.capsules.iter().zip(&model.capsules) {
            let (a, b) = ([c.a.x, c.a.y, c.a.z], [c.b.x, c.b.y, c.b.z]);
            for s in &caps.cover {
                // A sphere's farthest point from the axis segment.
                assert!(
                    dist_to_segment(s.center, a, b) + s.radius
                        <= c.radius + SPHERE_EXCESS_M + 1e-12
                );
            }
            for _ in 0..4000 {
                // A random point of the capsule (rejection sampling in its box).
                let p: [f64; 3] = std::array::from_fn(|k| {
                    rng.random_range(a[k].min(b[k]) - c.radius..=a[k].max(b[k]) + c.radius)
                });
                if dist_to_segment(p, a, b) > c.radius {
                    continue;
                }
                let inside = |s: &Sphere| {
                    (0..3).map(|k| (p[k] - s.center[k]).powi(2)).sum::<f64>()
                        <= s.radius * s.radius + 1e-12
                };
                assert!(caps.cover.iter().any(inside), "{p:?} of {}", c.link);
            }
        }
        assert!(model.n_spheres() < 64, "{}", model.n_spheres());
    }
}
