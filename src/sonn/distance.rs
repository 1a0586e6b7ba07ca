//! Distances and BMU selection shared by all models (SPEC §0.2).

/// The weight part of a distance, `Dw(x, w)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Norm {
    /// `‖x − w‖`.
    #[default]
    Euclid,
    /// `‖x − w‖ + (1 − cos∠(x, w))`, the cosine term 0 when a norm is below 1e-12.
    #[serde(rename = "euclid+cos", alias = "euclid-cos")]
    EuclidCos,
}

/// Euclidean norm.
#[inline]
pub fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Squared Euclidean distance.
#[inline]
pub fn dist2(x: &[f64], w: &[f64]) -> f64 {
    x.iter().zip(w).map(|(a, b)| (a - b) * (a - b)).sum()
}

/// `1 − cos∠(x, w)`, 0 when either norm is below 1e-12.
#[inline]
pub fn one_minus_cos(x: &[f64], w: &[f64]) -> f64 {
    let nx = norm(x);
    let nw = norm(w);
    if nx < 1e-12 || nw < 1e-12 {
        return 0.0;
    }
    let dot: f64 = x.iter().zip(w).map(|(a, b)| a * b).sum();
    1.0 - dot / (nx * nw)
}

impl Norm {
    /// `Dw(x, w)`.
    #[inline]
    pub fn dw(self, x: &[f64], w: &[f64]) -> f64 {
        match self {
            Norm::Euclid => dist2(x, w).sqrt(),
            Norm::EuclidCos => dist2(x, w).sqrt() + one_minus_cos(x, w),
        }
    }
}

/// Chebyshev distance `max_d |a_d − b_d|` (the edge length of connection reduction).
#[inline]
pub fn chebyshev(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euclid_cos_by_hand() {
        // x = (1,0), w = (0,1): distance √2, cos 0 → √2 + 1.
        let d = Norm::EuclidCos.dw(&[1.0, 0.0], &[0.0, 1.0]);
        assert!((d - (2f64.sqrt() + 1.0)).abs() < 1e-12);
        // Zero vector: cosine term dropped.
        let d0 = Norm::EuclidCos.dw(&[0.0, 0.0], &[3.0, 4.0]);
        assert!((d0 - 5.0).abs() < 1e-12);
        assert!((chebyshev(&[0.0, 1.0], &[0.5, -1.0]) - 2.0).abs() < 1e-12);
    }
}
