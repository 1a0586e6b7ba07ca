//! Hostile bytes never make the reader panic: mutated valid images (with and
//! without recomputed checksums), truncations and random bytes. Bounded cases.
//! What it accepts is refused when it must be (any change without a new
//! checksum, any truncation, bytes without the magic) and, when accepted,
//! holds only in-range indices.

use crate::support;
use proptest::prelude::*;
use sonnplan::graph::file::format::reseal;
use sonnplan::graph::file::{GraphFile, ReadOptions};

fn image() -> &'static [u8] {
    static IMG: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    IMG.get_or_init(|| support::synth_image(60, 9))
}

/// Opens and, if accepted, exercises every accessor; whether it was accepted.
fn exercise(bytes: &[u8]) -> bool {
    let Ok(f) = GraphFile::from_bytes(bytes, ReadOptions::default()) else {
        return false;
    };
    {
        let _ = f.stats();
        let v = f.view();
        let (n, m) = (f.n_neurons(), f.n_edges());
        for i in 0..n {
            let _ = (f.tool_ball(i), f.weight_f32(i));
            assert!(v
                .neighbors_of(i)
                .iter()
                .all(|&j| (j as usize) < n && j as usize != i));
            assert!(v.edge_ids_of(i).iter().all(|&e| (e as usize) < m));
        }
        for e in 0..f.n_edges() {
            let _ = (f.edge_sweep(e), f.edge_lengths()[e]);
        }
        let q = vec![0.1; f.dof()];
        assert_eq!(v.nearest_neuron(&q), v.nearest_brute(&q));
    }
    true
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
        let changed = img != image();
        let cut_short = img.len() < image().len();
        if seal {
            reseal(&mut img);
        }
        let accepted = exercise(&img);
        // The checksums catch every change they were not recomputed for, and
        // the header's length every cut.
        prop_assert!(!(accepted && changed && !seal), "an unsealed change was accepted");
        prop_assert!(!(accepted && cut_short), "a truncated image was accepted");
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
        // The same edit without a new checksum never gets through.
        let mut raw = image().to_vec();
        raw[at..at + 4].copy_from_slice(&v.to_le_bytes());
        prop_assert!(raw == image() || !exercise(&raw), "an unsealed edit was accepted");
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..4096), magic in any::<bool>()) {
        let mut bytes = bytes;
        if magic && bytes.len() >= 12 {
            bytes[..8].copy_from_slice(b"SONNGRPH");
            bytes[8..12].copy_from_slice(&1u32.to_le_bytes());
            reseal(&mut bytes);
        }
        // No random 4 KiB holds a whole valid graph (its sections alone are larger).
        prop_assert!(!exercise(&bytes), "random bytes were accepted as a graph");
    }
}
