//! `sonnplan plot data|network|path|arm`.

use anyhow::{bail, Context};
use sonnplan::data::read_csv;
use std::path::PathBuf;

/// What to draw.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Training data: 3-D scatter of three joints, and tool paths over table and barrier.
    Data(DataArgs),
    /// A trained network over three joints: neurons red, edges grey, samples blue.
    Network(super::plot_network::NetworkArgs),
    /// The tool's Cartesian path for one planned query, with table and barrier.
    Path(super::plot_network::PathArgs),
    /// The arm itself along the served trajectory for a start and goal: raw
    /// and smoothed, perspective, top and side views; optional HTML animation.
    Arm(super::plot_arm::ArmArgs),
}

/// Arguments of `sonnplan plot data`.
#[derive(clap::Args)]
pub struct DataArgs {
    /// Trajectory CSV.
    #[arg(long)]
    pub data: PathBuf,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// The three joints of the 3-D scatter, comma separated (0-based).
    #[arg(long, default_value = "0,1,2")]
    pub joints: String,
    /// Scene TOML (default: the embedded table and barrier).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// URDF (default: the embedded UR3; chain tip `tool0`).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
}

/// Runs `sonnplan plot ...`.
pub fn run(cmd: Command) -> anyhow::Result<()> {
    match cmd {
        Command::Data(a) => data(a),
        Command::Network(a) => super::plot_network::network(a),
        Command::Path(a) => super::plot_network::path(a),
        Command::Arm(a) => super::plot_arm::arm(a),
    }
}

fn data(a: DataArgs) -> anyhow::Result<()> {
    let (robot, scene) = super::robot_and_scene(a.urdf.as_deref(), a.scene.as_deref())?;
    let joints: Vec<usize> = a
        .joints
        .split(',')
        .map(|s| s.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .context("--joints must be three joint indices such as 0,1,2")?;
    let [j0, j1, j2] = joints[..] else {
        bail!(
            "--joints needs exactly three joint indices, got {}",
            joints.len()
        );
    };
    let data = read_csv(&a.data, Some(&robot))?;
    sonnplan::plot::data::plot_data(&a.out, &data, &robot, &scene, [j0, j1, j2])?;
    println!(
        "drew {} trajectories ({} samples): joints {j0},{j1},{j2} in 3-D, tool paths from above and the side -> {}",
        data.n_trajectories(),
        data.n_samples(),
        a.out.display()
    );
    Ok(())
}
