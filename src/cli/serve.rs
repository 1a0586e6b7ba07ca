//! `sonnplan serve`.

use std::path::PathBuf;

use anyhow::Context;
use sonnplan::service::{self, Server, ServiceConfig, WaitMode};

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
    /// Override the service-name prefix (default: `prefix` of --config, else `sonnplan/`).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Override the wait mode: busy, event or spin.
    #[arg(long)]
    pub mode: Option<String>,
    /// Exit after answering this many requests (tests, benchmarks).
    #[arg(long)]
    pub max_requests: Option<u64>,
    /// Graph directory (overrides `[swap] graph_dir`): without `--graph`, serve
    /// its newest valid `graph-v*.sonn`.
    #[arg(long)]
    pub graph_dir: Option<PathBuf>,
    /// Pin the serving thread to this CPU; the loader and every other thread
    /// run on the remaining ones (overrides `[realtime] cpu`).
    #[arg(long)]
    pub cpu: Option<u32>,
    /// Lock all memory (`mlockall`) and fault it in before the first request
    /// (overrides `[realtime] mlock`).
    #[arg(long)]
    pub mlock: bool,
    /// Run the serving thread at this SCHED_FIFO priority, 1..=99 (overrides
    /// `[realtime] rt_priority`); refused where not permitted.
    #[arg(long)]
    pub rt_priority: Option<u32>,
}

/// Runs `sonnplan serve`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::status::init_tracing();
    let mut cfg = ServiceConfig::load(args.config.as_deref())?;
    if let Some(p) = args.prefix {
        cfg.prefix = p;
    }
    if let Some(m) = args.mode {
        cfg.wait_mode = WaitMode::parse(&m)
            .with_context(|| format!("--mode {m:?}: use busy, event or spin"))?;
    }
    cfg.check()?;
    if let Some(d) = &args.graph_dir {
        cfg.swap.graph_dir = d.display().to_string();
    }
    if let Some(c) = args.cpu {
        cfg.realtime.cpu = c.into();
    }
    cfg.realtime.mlock |= args.mlock;
    if let Some(p) = args.rt_priority {
        cfg.realtime.rt_priority = p;
    }
    // Before any thread starts: they inherit the mask that keeps them off
    // the serving CPU, and a refused priority fails before anything loads.
    service::realtime::steady_heap();
    let rt = service::realtime::Realtime::prepare(&cfg.realtime)?;
    // First: one server per prefix (fails fast, before any graph is read).
    let _lock = service::claim_prefix(&cfg)?;
    // Start-up graph from --graph or the graph directory.
    let (planner, initial) = service::swap::startup(args.graph.as_deref(), &cfg)?;
    if args.graph.is_none() && initial.path.is_empty() {
        tracing::warn!("no graph yet: answering NOT_READY until one is published");
    }
    let path = initial.path.clone();
    let swap_cfg = cfg.clone();
    let mut server = Server::new(cfg, planner, &path)?;
    // After the server: the loader wakes it through its request event.
    server.set_swap(service::swap::start(&swap_cfg, initial)?);
    // Last: every thread started, every mapping made.
    rt.enter()?;
    tracing::info!("{}", rt.describe());
    server.run(args.max_requests)?;
    let st = server.stats();
    eprintln!("served {} requests", st.requests);
    Ok(())
}
