//! The paper style's timing: a C¹ Catmull–Rom spline with chord-length knots and the
//! minimum-jerk law.

/// Chord-length knots of a joint-space polyline: the parameter advances with the
/// Euclidean joint distance, so the speed stays even along the path whatever the
/// spacing of the waypoints.
pub(super) fn chord_knots(pts: &[Vec<f64>]) -> Vec<f64> {
    let mut t = vec![0.0];
    for w in pts.windows(2) {
        let d: f64 = w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).powi(2)).sum();
        // A tiny floor keeps knots strictly increasing for repeated waypoints.
        t.push(t.last().copied().unwrap_or(0.0) + d.sqrt().max(1e-6));
    }
    let total = *t.last().unwrap_or(&1.0);
    t.iter().map(|v| v / total).collect()
}

/// Cubic Hermite spline through `pts` at knots `knots` (Catmull–Rom tangents by finite
/// differences, one-sided at the ends), evaluated at `s ∈ [0, 1]`. C¹ continuous.
pub(super) fn catmull_rom(pts: &[Vec<f64>], knots: &[f64], s: f64, out: &mut [f64]) {
    let n = pts.len() - 1;
    let s = s.clamp(0.0, 1.0);
    let i = (0..n).rev().find(|&i| knots[i] <= s).unwrap_or(0);
    let h = knots[i + 1] - knots[i];
    let t = ((s - knots[i]) / h).clamp(0.0, 1.0);
    let (t2, t3) = (t * t, t * t * t);
    let (h00, h10, h01, h11) = (
        2.0 * t3 - 3.0 * t2 + 1.0,
        t3 - 2.0 * t2 + t,
        -2.0 * t3 + 3.0 * t2,
        t3 - t2,
    );
    for (k, o) in out.iter_mut().enumerate() {
        let p = |m: usize| pts[m][k];
        let tangent = |m: usize| {
            if m == 0 {
                (p(1) - p(0)) / (knots[1] - knots[0])
            } else if m == n {
                (p(n) - p(n - 1)) / (knots[n] - knots[n - 1])
            } else {
                (p(m + 1) - p(m - 1)) / (knots[m + 1] - knots[m - 1])
            }
        };
        *o = h00 * p(i) + h10 * h * tangent(i) + h01 * p(i + 1) + h11 * h * tangent(i + 1);
    }
}

pub(super) fn min_jerk(t: f64) -> f64 {
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}
