//! `sonnplan status`.

use std::path::PathBuf;
use std::time::Duration;

use sonnplan::service::swap::SwapStatus;
use sonnplan::service::ServiceConfig;
use sonnplan_ipc::{hist_bucket_low, Client, ClientOptions, ClientWait, Status, StatusResponse};

/// Arguments of `sonnplan status`.
#[derive(clap::Args)]
pub struct Args {
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Service settings (for prefix and iceoryx2 config).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the service-name prefix (default: `prefix` of --config, else `sonnplan/`).
    #[arg(long)]
    pub prefix: Option<String>,
    /// How long to wait for the service (ms).
    #[arg(long, default_value_t = 2000)]
    pub timeout_ms: u64,
}

/// Logs to stderr, filtered by `RUST_LOG` (default `info`); colours only
/// on a terminal, so a log file holds plain text.
pub fn init_tracing() {
    use std::io::IsTerminal;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
}

/// Client options from a service config file and a prefix override.
pub fn client_options(
    config: Option<&PathBuf>,
    prefix: Option<String>,
    wait: ClientWait,
) -> anyhow::Result<ClientOptions> {
    let cfg = ServiceConfig::load(config.map(PathBuf::as_path))?;
    Ok(ClientOptions {
        prefix: prefix.unwrap_or(cfg.prefix.clone()),
        wait,
        notify_server: true,
        iceoryx2_config: cfg.iceoryx2_config_path(),
    })
}

/// Approximate percentile (µs) from the server's histogram.
fn hist_percentile(h: &[u64], q: f64) -> f64 {
    let total: u64 = h.iter().sum();
    if total == 0 {
        return 0.0;
    }
    let want = (total as f64 * q).ceil() as u64;
    let mut acc = 0;
    for (b, &c) in h.iter().enumerate() {
        acc += c;
        if acc >= want {
            return hist_bucket_low(b + 1) as f64 / 1e3;
        }
    }
    0.0
}

/// The status as JSON.
pub fn status_json(s: &StatusResponse) -> serde_json::Value {
    let mut statuses = serde_json::Map::new();
    for st in Status::ALL {
        let n = s.statuses[st as usize];
        if n > 0 {
            statuses.insert(st.name().into(), n.into());
        }
    }
    let mode = match s.wait_mode {
        sonnplan_ipc::WAIT_BUSY => "busy",
        sonnplan_ipc::WAIT_EVENT => "event",
        _ => "spin",
    };
    let h = &s.compute_hist;
    let mut j = serde_json::json!({
        "pid": s.pid,
        "wait_mode": mode,
        "uptime_ms": s.uptime_ms,
        "ready": s.ready != 0,
        "graph_path": s.graph_path(),
        "graph_version": s.graph_version,
        "dof": s.dof,
        "neurons": s.n_neurons,
        "edges": s.n_edges,
        "requests": s.requests,
        "statuses": statuses,
        "server_compute_us_upper_bound": {
            "p50": hist_percentile(h, 0.5),
            "p99": hist_percentile(h, 0.99),
            "p999": hist_percentile(h, 0.999),
        },
    });
    // Hot-swap fields: active_version, active_path, last_refusal, ...
    let swap = serde_json::to_value(SwapStatus::from(&s.swap)).expect("plain fields serialise");
    if let (Some(m), serde_json::Value::Object(sw)) = (j.as_object_mut(), swap) {
        m.extend(sw);
    }
    j
}

/// Runs `sonnplan status`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let opts = client_options(args.config.as_ref(), args.prefix, ClientWait::Spin)?;
    let timeout = Duration::from_millis(args.timeout_ms);
    let mut client = Client::connect_wait(opts, timeout)?;
    let s = client.status(timeout)?;
    let j = status_json(&s);
    if args.json {
        println!("{j}");
    } else {
        println!(
            "sonnplan service pid {} ({} mode), up {:.1} s",
            s.pid,
            j["wait_mode"].as_str().unwrap_or("?"),
            s.uptime_ms as f64 / 1e3
        );
        if s.ready != 0 {
            println!(
                "graph {} (version {}): dof {}, {} neurons, {} edges",
                s.graph_path(),
                s.graph_version,
                s.dof,
                s.n_neurons,
                s.n_edges
            );
        } else {
            println!("no graph loaded: requests are answered NOT_READY");
        }
        let sw = &s.swap;
        println!(
            "hot swap: active version {}, {} swaps, {} notices, {} refusals; last swap pause {:.2} µs, publish → active {:.0} µs",
            sw.active_version,
            sw.swaps,
            sw.notices,
            sw.refusals,
            sw.last_swap_pause_ns as f64 / 1e3,
            sw.last_publish_to_active_ns as f64 / 1e3
        );
        if sw.refusal_code != 0 {
            println!(
                "last refusal: version {} ({}): {}",
                sw.last_refusal_version,
                sw.refusal().name(),
                sw.reason()
            );
        }
        println!("requests answered: {}", s.requests);
        for st in Status::ALL {
            let n = s.statuses[st as usize];
            if n > 0 {
                println!("  {:<18} {n}", st.name());
            }
        }
        let p = &j["server_compute_us_upper_bound"];
        println!(
            "server compute (histogram upper bounds): p50 {} µs, p99 {} µs, p99.9 {} µs",
            p["p50"], p["p99"], p["p999"]
        );
    }
    Ok(())
}
