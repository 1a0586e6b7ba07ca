//! The SOM (SPEC §1) against MiniSom 2.3.6, the implementation whose schedules and
//! initialisation the spec adopts: same initial weights, same samples in the same
//! order, `train(data, T, random_order=False)`. MiniSom is installed by the test.

use crate::support;
use sonnplan::metrics::quantization_error;
use sonnplan::sonn::som::{Som, SomParams};
use sonnplan::sonn::Model;

/// Per-coordinate agreement of the weights, and of the QE. Both programs do the
/// same arithmetic in a different order (numpy's einsum vs a loop per neuron), so
/// they differ by rounding only: ~1e-15 a step, far below this after T steps.
const TOL: f64 = 1e-9;

#[test]
fn som_matches_minisom_on_the_same_data_and_order() {
    support::python::ensure_package("minisom", "2.3.6");
    let data = support::synthetic(6, 25, 31);
    let (rows, cols, dof) = (5usize, 4usize, data.dof());
    let params = SomParams {
        rows,
        cols,
        sigma0: 1.5,
        eta0: 0.4,
        ..SomParams::default()
    };
    let runs = 2;
    let total = runs * data.n_samples() as u64;
    // Initial weights: distinct samples, row-major (MiniSom's weights[row, col]).
    let init: Vec<f64> = (0..rows * cols)
        .flat_map(|i| data.sample(i * 7 % data.n_samples()).to_vec())
        .collect();
    let mut som = Som::from_weights(&params, dof, &init, total, 0).unwrap();
    for _ in 0..runs {
        for s in data.iter() {
            som.present(s.q, s.is_trajectory_start());
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let xp = support::python::write_rows(&dir.path().join("x.txt"), data.flat(), dof);
    let wp = support::python::write_rows(&dir.path().join("w.txt"), &init, dof);
    let out = support::python::run(
        &format!(
            "import numpy as np\n\
from minisom import MiniSom\n\
x = np.loadtxt({x:?}, ndmin=2)\n\
w = np.loadtxt({w:?}, ndmin=2).reshape({rows}, {cols}, {dof})\n\
som = MiniSom({rows}, {cols}, {dof}, sigma={s}, learning_rate={e}, neighborhood_function='gaussian', topology='rectangular')\n\
som._weights = w.copy()\n\
som.train(x, {total}, random_order=False, use_epochs=False)\n\
print(repr(float(som.quantization_error(x))))\n\
for r in som.get_weights().reshape(-1, {dof}):\n    print(' '.join(repr(float(v)) for v in r))\n",
            x = xp,
            w = wp,
            s = params.sigma0,
            e = params.eta0,
        ),
        None,
    );
    let mut lines = out.lines();
    let qe_py = support::python::numbers(lines.next().unwrap())[0];
    let g = som.graph();
    let qe = quantization_error(&g, &data);
    assert!((qe - qe_py).abs() < TOL, "QE ours {qe} vs MiniSom {qe_py}");
    let mut moved = 0.0f64;
    for i in 0..rows * cols {
        let want = support::python::numbers(lines.next().unwrap());
        let got = som.weight(i);
        for d in 0..dof {
            assert!(
                (got[d] - want[d]).abs() < TOL,
                "neuron {i} coordinate {d}: ours {} vs MiniSom {}",
                got[d],
                want[d]
            );
            moved = moved.max((got[d] - init[i * dof + d]).abs());
        }
    }
    // The comparison means something only if training moved the weights.
    assert!(moved > 0.1, "weights moved by at most {moved}");
    assert_eq!(
        g.n_edges(),
        2 * rows * cols - rows - cols,
        "4-neighbour lattice"
    );
}
