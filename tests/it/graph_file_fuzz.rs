//! Hostile bytes never make the reader panic: mutated valid images (with and
//! without recomputed checksums), truncations and random bytes. Bounded cases.

use crate::support;
use proptest::prelude::*;
use sonnplan::graph::file::format::reseal;
use sonnplan::graph::file::{GraphFile, ReadOptions};

fn image() -> &'static [u8] {
    static IMG: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    IMG.get_or_init(|| support::synth_image(60, 9))
}

/// Opens and, if accepted, exercises every accessor.
fn exercise(bytes: &[u8]) {
    if let Ok(f) = GraphFile::from_bytes(bytes, ReadOptions::default()) {
        let _ = f.stats();
        let v = f.view();
        for i in 0..f.n_neurons() {
            let _ = (
                v.neighbors_of(i),
                v.edge_ids_of(i),
                f.tool_ball(i),
                f.weight_f32(i),
            );
        }
        for e in 0..f.n_edges() {
            let _ = (f.edge_sweep(e), f.edge_lengths()[e]);
        }
        let q = vec![0.1; f.dof()];
        assert_eq!(v.nearest_neuron(&q), v.nearest_brute(&q));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn mutated_images_never_panic(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8),
        seal in any::<bool>(),
        cut in proptest::option::of(any::<usize>()),
    ) {
        let mut img = image().to_vec();
        for (at, v) in edits {
            let at = at % img.len();
            img[at] = v;
        }
        if let Some(c) = cut {
            img.truncate(c % (img.len() + 1));
        }
        if seal {
            reseal(&mut img);
        }
        exercise(&img);
    }

    #[test]
    fn u32_edits_in_the_payload_never_panic(
        word in 48usize..2000,
        v in prop_oneof![Just(0u32), Just(1), Just(u32::MAX), Just(0x7fc0_0000), any::<u32>()],
    ) {
        // Word-sized edits with a valid checksum reach the structural checks.
        let mut img = image().to_vec();
        let at = (word * 4) % (img.len() - 4);
        img[at..at + 4].copy_from_slice(&v.to_le_bytes());
        reseal(&mut img);
        exercise(&img);
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..4096), magic in any::<bool>()) {
        let mut bytes = bytes;
        if magic && bytes.len() >= 12 {
            bytes[..8].copy_from_slice(b"SONNGRPH");
            bytes[8..12].copy_from_slice(&1u32.to_le_bytes());
            reseal(&mut bytes);
        }
        exercise(&bytes);
    }
}
