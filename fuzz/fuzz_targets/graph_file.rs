//! Any bytes, as given and with recomputed checksums (so mutations reach the
//! structural checks), must be refused or read without a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sonnplan::graph::file::format::reseal;
use sonnplan::graph::file::{GraphFile, ReadOptions};

fn exercise(bytes: &[u8]) {
    if let Ok(f) = GraphFile::from_bytes(bytes, ReadOptions::default()) {
        let _ = f.stats();
        let v = f.view();
        for i in 0..f.n_neurons() {
            let _ = (v.neighbors_of(i), v.edge_ids_of(i), f.tool_ball(i));
        }
        for e in 0..f.n_edges() {
            let _ = f.edge_sweep(e);
        }
        let q = vec![0.0; f.dof()];
        assert_eq!(v.nearest_neuron(&q), v.nearest_brute(&q));
    }
}

fuzz_target!(|data: &[u8]| {
    exercise(data);
    let mut sealed = data.to_vec();
    reseal(&mut sealed);
    exercise(&sealed);
});
