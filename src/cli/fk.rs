//! `sonnplan fk`: forward kinematics of one frame.

use anyhow::{bail, Context};
use sonnplan::robot::Robot;
use std::path::PathBuf;

/// Arguments of `sonnplan fk`.
#[derive(clap::Args)]
pub struct Args {
    /// Joint values in radians, comma separated (one per joint), e.g. `0,-1.57,0,0,0,0`.
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Frame to report: any URDF link on the chain or attached to it by fixed joints.
    #[arg(long, default_value = "tool0")]
    pub frame: String,
    /// URDF file (default: the embedded UR3).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Tip link that ends the kinematic chain of `--urdf`.
    #[arg(long, default_value = "tool0")]
    pub tip: String,
    /// Print one JSON object: {"frame","position","quaternion_xyzw"}.
    #[arg(long)]
    pub json: bool,
}

/// Parses a comma-separated joint vector (shared by commands taking `--q`).
pub fn parse_q(text: &str) -> anyhow::Result<Vec<f64>> {
    text.split(',')
        .enumerate()
        .map(|(i, s)| {
            let v: f64 = s
                .trim()
                .parse()
                .with_context(|| format!("joint value {i} (`{}`) is not a number", s.trim()))?;
            if !v.is_finite() {
                bail!("joint value {i} is {v}: joint values must be finite radians");
            }
            Ok(v)
        })
        .collect()
}

/// Runs `sonnplan fk`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let robot = match &args.urdf {
        Some(p) => Robot::from_urdf_file(p, &args.tip)?,
        None => Robot::ur3(),
    };
    let q = parse_q(&args.q)?;
    robot
        .check_limits(&q)
        .context("--q is not a valid configuration")?;
    let pose = robot.frame_pose(&q, &args.frame)?;
    let p = pose.translation.vector;
    let r = pose.rotation.quaternion().coords; // (x, y, z, w)
    if args.json {
        let v = serde_json::json!({
            "frame": args.frame,
            "position": [p.x, p.y, p.z],
            "quaternion_xyzw": [r.x, r.y, r.z, r.w],
        });
        println!("{v}");
    } else {
        let (roll, pitch, yaw) = pose.rotation.euler_angles();
        println!("frame {} at q = {:?} (rad)", args.frame, q);
        println!(
            "  position       x = {:.6}  y = {:.6}  z = {:.6}  (m, in {})",
            p.x,
            p.y,
            p.z,
            robot.link_names()[0]
        );
        println!(
            "  quaternion     x = {:.6}  y = {:.6}  z = {:.6}  w = {:.6}",
            r.x, r.y, r.z, r.w
        );
        println!("  rpy            {roll:.6} {pitch:.6} {yaw:.6} (rad)");
    }
    Ok(())
}
