//! `sonnplan publish FILE.sonn`: place an existing graph file in the graph
//! directory under a new version name (atomically; above the directory's
//! versions and the running service's active one), announce it to the
//! running service and report whether it serves that file (version, path
//! and checksum in its status). Exits non-zero unless it does.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use sonnplan::client::publish::{self, place_file, Announcer};
use sonnplan::graph::file::PublishOptions;

/// Arguments of `sonnplan publish`.
#[derive(clap::Args)]
pub struct Args {
    /// The `.sonn` file to publish.
    pub file: PathBuf,
    #[command(flatten)]
    pub target: super::retrain::Target,
    /// Version to publish as (default: above every version in the directory).
    #[arg(long)]
    pub version: Option<u64>,
    /// Copy and announce without validating or restamping the file (to test
    /// the service's refusal of bad files).
    #[arg(long)]
    pub unchecked: bool,
    /// How long to wait for the service to take or refuse the graph (ms).
    #[arg(long, default_value_t = 10_000)]
    pub wait_ms: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `sonnplan publish`.
pub fn run(a: Args) -> anyhow::Result<()> {
    super::status::init_tracing();
    let target = publish::Target::from(a.target);
    let cfg = target.config()?;
    let dir = target.graph_dir(&cfg).unwrap_or_else(|| {
        a.file
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("."))
    });
    // Ask the running service first: a chosen version must be above its
    // active one too, which need not be a file of this directory.
    let mut ann = Announcer::new(target.prefix(&cfg), cfg.iceoryx2_config_path())?;
    let floor = ann.active_version().unwrap_or(0);
    let placed = place_file(
        &a.file,
        &dir,
        a.version,
        floor,
        a.unchecked,
        &PublishOptions::default(),
    )
    .with_context(|| format!("placing {} in {}", a.file.display(), dir.display()))?;
    let sent = ann.announce(&placed)?;
    let outcome = ann.wait_outcome(&placed, sent, Duration::from_millis(a.wait_ms));
    if a.json {
        println!(
            "{}",
            serde_json::json!({ "published": placed, "result": outcome })
        );
    } else {
        println!(
            "published {} as version {} ({} bytes{})",
            placed.path.display(),
            placed.version,
            placed.size,
            if placed.copied { ", copied" } else { "" }
        );
        println!("{}", outcome.sentence(&dir));
    }
    Ok(outcome.verdict(placed.version)?)
}
