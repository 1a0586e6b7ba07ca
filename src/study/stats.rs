//! Spread over seeds: the mean of a few replicates and its 95 % confidence interval
//! (Student t, two-sided, `n − 1` degrees of freedom).

use serde::Serialize;

/// The mean of `n` replicate values and the half-width of its 95 % Student-t interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Mean of the replicates.
    pub mean: f64,
    /// Half-width of the 95 % interval: `t(0.975, n−1) · s / √n`; infinite for one
    /// replicate (no spread known), NaN without values.
    pub half: f64,
    /// Replicates.
    pub n: usize,
}

/// `t(0.975, df)` for df = 1..=30; beyond, the normal quantile's 1.96 is within 2 %.
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// The two-sided 95 % quantile of Student's t with `df` degrees of freedom.
pub fn t975(df: usize) -> f64 {
    match df {
        0 => f64::INFINITY,
        d if d <= 30 => T975[d - 1],
        _ => 1.96,
    }
}

impl Interval {
    /// Mean and 95 % Student-t interval of `xs` (non-finite values are left out).
    pub fn of(xs: &[f64]) -> Interval {
        let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return Interval {
                mean: f64::NAN,
                half: f64::NAN,
                n,
            };
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let half = if n < 2 {
            f64::INFINITY
        } else {
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            t975(n - 1) * (var / n as f64).sqrt()
        };
        Interval { mean, half, n }
    }

    /// Lower end of the interval.
    pub fn lo(&self) -> f64 {
        self.mean - self.half
    }

    /// Upper end of the interval.
    pub fn hi(&self) -> f64 {
        self.mean + self.half
    }

    /// `mean ± half` with `digits` decimals (`mean` alone for one replicate).
    pub fn fmt(&self, digits: usize) -> String {
        if !self.mean.is_finite() {
            "–".into()
        } else if self.half.is_finite() {
            format!("{:.digits$} ± {:.digits$}", self.mean, self.half)
        } else {
            format!("{:.digits$} (1 seed)", self.mean)
        }
    }

    /// Like [`Interval::fmt`], in percent.
    pub fn fmt_pct(&self, digits: usize) -> String {
        Interval {
            mean: self.mean * 100.0,
            half: self.half * 100.0,
            n: self.n,
        }
        .fmt(digits)
            + " %"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_of_known_values() {
        // mean 2, s = 1, n = 3: half = 4.303 / sqrt(3).
        let i = Interval::of(&[1.0, 2.0, 3.0]);
        assert_eq!(i.n, 3);
        assert!((i.mean - 2.0).abs() < 1e-12);
        assert!((i.half - 4.303 / 3f64.sqrt()).abs() < 1e-9, "{i:?}");
        assert!(Interval::of(&[5.0]).half.is_infinite());
        assert!(Interval::of(&[]).mean.is_nan());
        assert_eq!(Interval::of(&[1.0, f64::NAN, 1.0]).n, 2);
        assert_eq!(t975(100), 1.96);
    }
}
