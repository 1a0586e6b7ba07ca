//! Tolerant comparisons and random data for the model tests.

use rand::{Rng, SeedableRng};
use sonnplan::data::Dataset;

/// `|a - b| <= tol`.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Asserts equal lengths and every element within `tol`, naming `what[k]`.
pub fn assert_vec(got: &[f64], want: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(close(*g, *w, tol), "{what}[{k}]: got {g}, want {w}");
    }
}

/// Random trajectories in `dof`-D (values in [-1, 1]).
pub fn random_data(seed: u64, trajs: usize, len: usize, dof: usize) -> Dataset {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let t: Vec<Vec<Vec<f64>>> = (0..trajs)
        .map(|_| {
            (0..len)
                .map(|_| (0..dof).map(|_| rng.random_range(-1.0..1.0)).collect())
                .collect()
        })
        .collect();
    Dataset::from_trajectories(dof, &t).unwrap()
}

/// Asserts `close(a, b)`, naming the expression; `close` is the calling
/// module's own (each test file picks its tolerance).
#[macro_export]
macro_rules! assert_close {
    ($a:expr, $b:expr) => {
        assert!(
            close($a, $b),
            "{} = {} but expected {}",
            stringify!($a),
            $a,
            $b
        )
    };
}
