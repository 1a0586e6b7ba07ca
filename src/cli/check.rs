//! `sonnplan check`: validate a trajectory CSV and report collisions.

use anyhow::bail;
use sonnplan::data::read_csv;
use std::path::PathBuf;

/// Arguments of `sonnplan check`.
#[derive(clap::Args)]
pub struct Args {
    /// Trajectory CSV (`trajectory,step,q0,...`).
    #[arg(long)]
    pub data: PathBuf,
    /// Scene TOML (default: the embedded table and barrier).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// URDF (default: the embedded UR3; chain tip `tool0`).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Collision margin (m) of the segment check between consecutive samples.
    #[arg(long, default_value_t = 0.002)]
    pub margin: f64,
    /// Print at most this many collisions.
    #[arg(long, default_value_t = 20)]
    pub max_report: usize,
}

/// Runs `sonnplan check`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (robot, scene) = super::robot_and_scene(args.urdf.as_deref(), args.scene.as_deref())?;
    if !(args.margin.is_finite() && args.margin > 0.0) {
        bail!("--margin must be a positive number of metres");
    }
    let data = read_csv(&args.data, Some(&robot))?;
    let dof = data.dof();
    let mut bad = 0usize;
    let mut max_step = 0.0f64;
    for t in 0..data.n_trajectories() {
        let pts: Vec<&[f64]> = data.trajectory_points(t).collect();
        let mut hit = None;
        for (k, q) in pts.iter().enumerate() {
            if let sonnplan::scene::ConfigCheck::Colliding {
                link,
                obstacle,
                depth,
            } = scene.check(&robot, q)
            {
                hit = Some(format!(
                    "step {k}: {link} penetrates {obstacle} by {:.1} mm",
                    depth * 1e3
                ));
                break;
            }
        }
        for (k, w) in pts.windows(2).enumerate() {
            for (a, b) in w[0].iter().zip(w[1]) {
                max_step = max_step.max((b - a).abs());
            }
            if hit.is_none() {
                if let Err(h) = scene.segment_free(&robot, w[0], w[1], args.margin) {
                    hit = Some(format!("steps {k}->{}: {h}", k + 1));
                }
            }
        }
        if let Some(h) = hit {
            bad += 1;
            if bad <= args.max_report {
                println!("trajectory {t}: collision at {h}");
            }
        }
    }
    println!(
        "{}: {} trajectories, {} samples, {} joints; within URDF limits; largest joint step {:.4} rad",
        args.data.display(),
        data.n_trajectories(),
        data.n_samples(),
        dof,
        max_step
    );
    if bad > 0 {
        bail!(
            "{bad} of {} trajectories collide with the scene (margin {} m)",
            data.n_trajectories(),
            args.margin
        );
    }
    println!(
        "collision-free: every sample and every segment between consecutive samples (margin {} m)",
        args.margin
    );
    Ok(())
}
