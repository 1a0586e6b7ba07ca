//! `sonnplan publish FILE.sonn`: place an existing graph file in the graph
//! directory under a new version name (atomically), announce it to the
//! running service and report whether it took it or refused it.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use sonnplan::graph::file::WriteOptions;
use sonnplan::service::publish::{place_file, Announcer, Outcome};
use sonnplan::service::ServiceConfig;

/// Arguments of `sonnplan publish`.
#[derive(clap::Args)]
pub struct Args {
    /// The `.sonn` file to publish.
    pub file: PathBuf,
    /// Graph directory (default: `[swap] graph_dir` of --config, else the file's directory).
    #[arg(long)]
    pub graph_dir: Option<PathBuf>,
    /// Version to publish as (default: above every version in the directory).
    #[arg(long)]
    pub version: Option<u64>,
    /// Copy and announce without validating or restamping the file (to test
    /// the service's refusal of bad files).
    #[arg(long)]
    pub unchecked: bool,
    /// Service settings (prefix, iceoryx2 config, graph directory).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the service-name prefix.
    #[arg(long)]
    pub prefix: Option<String>,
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
    let cfg = match &a.config {
        Some(p) => ServiceConfig::from_file(p)?,
        None => ServiceConfig::default(),
    };
    let dir = match (&a.graph_dir, cfg.swap.graph_dir.is_empty()) {
        (Some(d), _) => d.clone(),
        (None, false) => PathBuf::from(&cfg.swap.graph_dir),
        (None, true) => a
            .file
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(".")),
    };
    let placed = place_file(
        &a.file,
        &dir,
        a.version,
        a.unchecked,
        &WriteOptions::default(),
    )
    .with_context(|| format!("placing {} in {}", a.file.display(), dir.display()))?;
    let prefix = a.prefix.clone().unwrap_or(cfg.prefix.clone());
    let mut ann = Announcer::new(&prefix, cfg.iceoryx2_config_path())?;
    let sent = ann.announce(&placed)?;
    let outcome = ann.wait_outcome(placed.version, sent, Duration::from_millis(a.wait_ms));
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
        match &outcome {
            Outcome::Active {
                active_version,
                observed_ms,
                ..
            } => println!("the service serves version {active_version} ({observed_ms:.1} ms after the notice)"),
            Outcome::Refused { code, reason } => println!("the service REFUSED it ({code}): {reason}"),
            Outcome::NoService => println!("no service answered; a starting service finds the file in {}", dir.display()),
            Outcome::Timeout { active_version } => println!("the service still serves version {active_version}"),
        }
    }
    match outcome {
        Outcome::Refused { code, reason } => anyhow::bail!("refused ({code}): {reason}"),
        Outcome::Timeout { .. } => anyhow::bail!(
            "the service did not take version {} in time",
            placed.version
        ),
        _ => Ok(()),
    }
}
