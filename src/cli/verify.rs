//! `sonnplan verify`: validate a `.sonn` file; non-zero exit with the exact reason.

use std::path::PathBuf;

use sonnplan::graph::file::{GraphFile, ReadOptions};

/// Arguments of `sonnplan verify`.
#[derive(clap::Args)]
pub struct Args {
    /// The `.sonn` file.
    pub file: PathBuf,
    /// Also require this joint count (the robot's).
    #[arg(long)]
    pub dof: Option<usize>,
}

/// Runs `sonnplan verify`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    let f = GraphFile::open_with(
        &args.file,
        ReadOptions {
            expect_dof: args.dof,
        },
    )
    .map_err(|e| anyhow::anyhow!("{} is not a valid graph file: {e}", args.file.display()))?;
    println!(
        "ok: {} is a valid .sonn v{} file ({} neurons, {} edges, dof {}, graph version {}), validated in {:.3} ms",
        args.file.display(),
        f.header().version,
        f.n_neurons(),
        f.n_edges(),
        f.dof(),
        f.graph_version(),
        t0.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}
