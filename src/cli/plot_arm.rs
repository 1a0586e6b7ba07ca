//! `sonnplan plot arm`: the arm along the trajectory the service serves for
//! one request, raw and smoothed, as a picture and an HTML animation.

use std::path::PathBuf;

use anyhow::{bail, Context};
use plotters::style::RGBColor;
use sonnplan::plot::arm::{arm_html, plot_arm, ArmPath, ArmScene};
use sonnplan::plot::obstacle_outline;
use sonnplan::service::ServiceConfig;
use sonnplan_ipc::trajectory::Trajectory;
use sonnplan_ipc::{Detail, PlanResponse, Status, FLAG_SMOOTH, FLAG_TIMED};

/// Arguments of `sonnplan plot arm`.
#[derive(clap::Args)]
pub struct ArmArgs {
    /// The `.sonn` graph (planned in this process with the service's planner).
    #[arg(long)]
    pub graph: PathBuf,
    /// Start configuration, comma-separated radians.
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal configuration, comma-separated radians.
    #[arg(long, allow_hyphen_values = true)]
    pub goal: String,
    /// A request obstacle (repeatable), as for `sonnplan plan`:
    /// `box:cx,cy,cz,hx,hy,hz[,qx,qy,qz,qw]` or `sphere:cx,cy,cz,r` (m).
    #[arg(long = "obstacle", value_name = "SPEC", allow_hyphen_values = true)]
    pub obstacles: Vec<String>,
    /// Service settings (scene, limits, snap distance).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Poses of the arm drawn along each path.
    #[arg(long, default_value_t = 6)]
    pub poses: usize,
    /// Output PNG (perspective, from above, from the side).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write an HTML page that animates the smoothed, timed trajectory
    /// (self-contained: opens in a browser without a network).
    #[arg(long)]
    pub html: Option<PathBuf>,
}

/// Frames per second of the animation.
const FPS: f64 = 25.0;

fn rows(r: &PlanResponse) -> Vec<Vec<f64>> {
    (0..r.n_waypoints as usize)
        .map(|i| {
            r.waypoints[i][..r.dof as usize]
                .iter()
                .map(|&v| v as f64)
                .collect()
        })
        .collect()
}

/// Runs `sonnplan plot arm`.
pub fn arm(a: ArmArgs) -> anyhow::Result<()> {
    let cfg = ServiceConfig::load(a.config.as_deref())?;
    let req = super::plan::request(
        &a.start,
        &a.goal,
        &a.obstacles,
        sonnplan_ipc::DEFAULT_DEADLINE_US,
    )?;
    let mut raw = Box::<PlanResponse>::default();
    super::plan::plan_in_process(&a.graph, &cfg, &req, &mut raw)?;
    let mut timed_req = req;
    timed_req.flags |= FLAG_SMOOTH | FLAG_TIMED;
    let mut timed = Box::<PlanResponse>::default();
    super::plan::plan_in_process(&a.graph, &cfg, &timed_req, &mut timed)?;
    for r in [&raw, &timed] {
        if r.status() != Status::Ok {
            bail!(
                "the planner refused the request: {} ({}); try a start and goal that `sonnplan plan` answers OK",
                r.status().name(),
                Detail::name_of(r.detail)
            );
        }
    }
    let robot = sonnplan::robot::Robot::ur3();
    if robot.dof() != raw.dof as usize {
        bail!(
            "this picture draws the UR3 (6 joints); the graph has {}",
            raw.dof
        );
    }
    let scene = sonnplan::service::scene_of(&cfg)?
        .unwrap_or_else(sonnplan::scene::Scene::table_and_barrier);
    let s = ArmScene {
        robot: &robot,
        scene: &scene,
        obstacles: req.obstacles[..req.n_obstacles as usize]
            .iter()
            .flat_map(obstacle_outline)
            .collect(),
    };
    let tr = Trajectory::from_response(&timed).context("the timed trajectory")?;
    let paths = [
        ArmPath {
            label: format!(
                "graph path: {} waypoints, {:.2} rad",
                raw.n_waypoints, raw.path_length
            ),
            rows: rows(&raw),
            color: RGBColor(210, 40, 40),
        },
        ArmPath {
            label: format!(
                "served smoothed, timed: {} waypoints, {:.2} rad, {:.2} s",
                timed.n_waypoints,
                timed.path_length,
                tr.duration()
            ),
            rows: rows(&timed),
            color: RGBColor(30, 80, 220),
        },
    ];
    let title = format!(
        "UR3 along the served trajectory ({} poses per path; request obstacles orange)",
        a.poses
    );
    plot_arm(&a.out, &s, &paths, a.poses, &title)?;
    println!(
        "wrote {}: the arm at {} poses along the graph path (red, {} waypoints) and the smoothed, timed one (blue, {} waypoints, {:.2} s)",
        a.out.display(),
        a.poses,
        raw.n_waypoints,
        timed.n_waypoints,
        tr.duration()
    );
    if let Some(h) = &a.html {
        let n = (tr.duration() * FPS).ceil() as usize;
        let frames: Vec<Vec<f64>> = (0..=n)
            .map(|k| {
                let st = tr.sample((k as f64 / FPS).min(tr.duration()));
                st.q[..tr.dof()].to_vec()
            })
            .collect();
        arm_html(
            h,
            &s,
            &frames,
            1.0 / FPS,
            &format!(
                "UR3 along the served trajectory: {:.2} s, {} waypoints",
                tr.duration(),
                timed.n_waypoints
            ),
        )?;
        println!(
            "wrote {}: {} frames at {FPS} fps; open it in a browser (works offline)",
            h.display(),
            frames.len()
        );
    }
    Ok(())
}
