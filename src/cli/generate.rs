//! `sonnplan generate`: simulated training trajectories like the paper's.

use anyhow::Context;
use sonnplan::data::{generate, interpolate, write_csv, GenerateConfig};
use std::path::PathBuf;

/// Arguments of `sonnplan generate`.
#[derive(clap::Args)]
pub struct Args {
    /// Keep this many trajectories (a seeded subset); default 1,230, the paper's scale.
    #[arg(long)]
    pub trajectories: Option<usize>,
    /// Random seed (direction, via heights, order).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Midpoint-interpolation passes after generation (each: L -> 2L-1 samples).
    #[arg(long, default_value_t = 0)]
    pub interpolate: u32,
    /// Scene TOML (default: the embedded table and barrier).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// URDF (default: the embedded UR3; chain tip `tool0`).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Generator settings TOML (keys of `GenerateConfig`; flags override seed/trajectories).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Trajectory family: `paper` (lift, via over the barrier, lower; the default) or
    /// `planner` (private random vias, varied tool orientation, smoothed piecewise-linear).
    #[arg(long)]
    pub style: Option<sonnplan::data::Style>,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `sonnplan generate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (robot, scene) = super::robot_and_scene(args.urdf.as_deref(), args.scene.as_deref())?;
    let mut cfg = match &args.config {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            toml::from_str::<GenerateConfig>(&text)
                .with_context(|| format!("{}: not a valid generator config", p.display()))?
        }
        None => GenerateConfig::default(),
    };
    cfg.seed = args.seed;
    if let Some(style) = args.style {
        cfg.style = style;
    }
    if args.trajectories.is_some() {
        cfg.trajectories = args.trajectories;
    }
    let (data, report) = generate(&cfg, &robot, &scene)?;
    let data = interpolate(&data, args.interpolate);
    write_csv(&args.out, &data)?;
    let secs = report.elapsed.as_secs_f64();
    println!(
        "generated {} trajectories, {} samples ({:.1} per trajectory) in {:.2} s -> {}",
        data.n_trajectories(),
        data.n_samples(),
        data.n_samples() as f64 / data.n_trajectories() as f64,
        secs,
        args.out.display()
    );
    println!(
        "  style {}; grid: {} starts x {} targets (5 cm lattice, both sides of the barrier), seed {}",
        cfg.style.name(),
        report.starts,
        report.targets,
        cfg.seed
    );
    println!(
        "  candidates {}: kept {}, rejected {} (IK failed {}, joint limits {}, collision {}, too fast {})",
        report.candidates,
        report.kept,
        report.rejected(),
        report.rejected_ik,
        report.rejected_limits,
        report.rejected_collision,
        report.rejected_too_fast
    );
    println!(
        "  largest joint step {:.4} rad (bound {} rad){}; time step {} s; collision margin {} m",
        report.max_step_seen,
        match cfg.style {
            sonnplan::data::Style::Paper => cfg.max_step,
            sonnplan::data::Style::Planner => cfg.planner.max_step,
        },
        if args.interpolate > 0 {
            format!(
                " before interpolation, /{} after",
                2u32.pow(args.interpolate)
            )
        } else {
            String::new()
        },
        cfg.dt,
        cfg.margin
    );
    Ok(())
}
