//! `sonnplan serve`.

use std::path::PathBuf;

use anyhow::Context;
use sonnplan::service::{self, NotReady, Planner, Server, ServiceConfig, WaitMode};

/// Arguments of `sonnplan serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Graph to serve: a `.sonn` file (mapped, validated) or a JSON graph.
    /// Without it the service answers NOT_READY.
    #[arg(long)]
    pub graph: Option<PathBuf>,
    /// Service settings (TOML); defaults as in configs/service.toml.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the service-name prefix.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Override the wait mode: busy, event or spin.
    #[arg(long)]
    pub mode: Option<String>,
    /// Exit after answering this many requests (tests, benchmarks).
    #[arg(long)]
    pub max_requests: Option<u64>,
}

/// Runs `sonnplan serve`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::status::init_tracing();
    let mut cfg = match &args.config {
        Some(p) => ServiceConfig::from_file(p)?,
        None => ServiceConfig::default(),
    };
    if let Some(p) = args.prefix {
        cfg.prefix = p;
    }
    if let Some(m) = args.mode {
        cfg.wait_mode = WaitMode::parse(&m)
            .with_context(|| format!("--mode {m:?}: use busy, event or spin"))?;
    }
    cfg.check()?;
    let (planner, path): (Box<dyn Planner>, String) = match &args.graph {
        Some(p) => {
            let opened = service::open_planner(p, &cfg)?;
            let abs = std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
            (opened.planner, abs.display().to_string())
        }
        None => {
            tracing::warn!("no --graph given: answering NOT_READY");
            (Box::new(NotReady), String::new())
        }
    };
    let mut server = Server::new(cfg, planner, &path)?;
    server.run(args.max_requests)?;
    let st = server.stats();
    eprintln!("served {} requests", st.requests);
    Ok(())
}
