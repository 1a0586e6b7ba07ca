//! `sonnplan inspect`: the header, section table and statistics of a `.sonn` file.

use std::path::PathBuf;

use anyhow::Context;
use sonnplan::graph::file::format::{model_kind_str, SectionEntry, HEADER_LEN, SECTION_ENTRY_LEN};
use sonnplan::graph::file::{GraphFile, SectionKind};

/// Arguments of `sonnplan inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// The `.sonn` file.
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Runs `sonnplan inspect`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let f = GraphFile::open(&args.file)
        .with_context(|| format!("{} is not a valid graph file", args.file.display()))?;
    let h = *f.header();
    // The table is validated; re-read it from the file for display.
    let bytes = std::fs::read(&args.file).context("reading the section table")?;
    let sections: Vec<serde_json::Value> = (0..h.section_count as usize)
        .map(|i| {
            let o = HEADER_LEN + i * SECTION_ENTRY_LEN;
            let e: SectionEntry = bytemuck::pod_read_unaligned(&bytes[o..o + SECTION_ENTRY_LEN]);
            let name = SectionKind::from_code(e.kind).map_or("unknown (skipped)", |k| k.name());
            serde_json::json!({"kind": e.kind, "name": name, "offset": e.offset, "len": e.len, "count": e.count})
        })
        .collect();
    let stats = f.stats();
    let out = serde_json::json!({
        "file": args.file.display().to_string(),
        "bytes": f.file_len(),
        "version": h.version,
        "flags": h.flags,
        "reduced": f.reduced(),
        "dof": h.dof,
        "n_neurons": h.n_neurons,
        "n_edges": h.n_edges,
        "model_kind": model_kind_str(&h.model_kind),
        "params_digest": hex(&h.params_digest),
        "data_digest": hex(&h.data_digest),
        "created_unix_ms": h.created_unix_ms,
        "graph_version": h.graph_version,
        "payload_crc32": format!("{:08x}", h.payload_crc32),
        "header_crc32": format!("{:08x}", h.header_crc32),
        "sections": sections,
        "stats": stats,
        "meta": f.meta_json().and_then(|j| serde_json::from_str::<serde_json::Value>(j).ok()),
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{}: .sonn v{}, {} bytes",
        args.file.display(),
        h.version,
        f.file_len()
    );
    println!(
        "  model {} (params {}), data {}",
        out["model_kind"].as_str().unwrap_or(""),
        &hex(&h.params_digest)[..16],
        &hex(&h.data_digest)[..16]
    );
    println!(
        "  graph version {}, created {} ms since epoch, reduced: {}",
        h.graph_version,
        h.created_unix_ms,
        f.reduced()
    );
    println!(
        "  {} neurons × {} joints, {} edges",
        h.n_neurons, h.dof, h.n_edges
    );
    println!(
        "  degree mean {:.2} min {} max {}, isolated {}",
        stats.mean_degree, stats.min_degree, stats.max_degree, stats.isolated
    );
    println!(
        "  edge length mean {:.4} max {:.4} rad; sweep radius max {:.4} m (deviation max {:.4} m)",
        stats.mean_edge_length,
        stats.max_edge_length,
        stats.max_sweep_radius,
        stats.max_sweep_deviation
    );
    println!("  sections:");
    for s in &sections {
        println!(
            "    {:<18} offset {:>9}  {:>9} bytes  {:>8} elements",
            s["name"].as_str().unwrap_or(""),
            s["offset"].as_u64().unwrap_or(0),
            s["len"].as_u64().unwrap_or(0),
            s["count"].as_u64().unwrap_or(0)
        );
    }
    if let Some(m) = f.meta_json() {
        println!("  meta: {m}");
    }
    Ok(())
}
