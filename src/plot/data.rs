//! The training-data picture: a 3-D scatter of three joints coloured by trajectory
//! (the paper's coverage view), and the tool paths over the table and barrier from
//! above and from the side.

use super::{draw_err, padded_range, register_fonts, scatter3d, trajectory_color, PlotError, FONT};
use crate::data::Dataset;
use crate::robot::Robot;
use crate::scene::Scene;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Draws `data` into a PNG at `out`: joints `joints` in 3-D, tool paths top and side.
pub fn plot_data(
    out: &Path,
    data: &Dataset,
    robot: &Robot,
    scene: &Scene,
    joints: [usize; 3],
) -> Result<(), PlotError> {
    if let Some(j) = joints.iter().find(|j| **j >= data.dof()) {
        return Err(PlotError::Invalid(format!(
            "joint index {j} is out of range: the data has joints 0..{}",
            data.dof() - 1
        )));
    }
    if data.dof() != robot.dof() {
        return Err(PlotError::Invalid(format!(
            "the data has {} joints, the robot {}",
            data.dof(),
            robot.dof()
        )));
    }
    register_fonts();
    let path = out.display().to_string();
    let root = BitMapBackend::new(out, (1860, 660)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err(&path))?;
    let (left, rest) = root.split_horizontally(680);
    let (mid, right) = rest.split_horizontally(590);

    let n = data.n_trajectories();
    let ranges = joints.map(|j| padded_range(data.iter().map(|s| s.q[j])));
    let names: Vec<String> = joints
        .iter()
        .map(|j| format!("q{j} ({})", short(&robot.joint_names()[*j])))
        .collect();
    let size = if data.n_samples() > 20_000 { 1 } else { 2 };
    scatter3d(
        &left,
        &format!(
            "joint space: {} trajectories, {} samples",
            n,
            data.n_samples()
        ),
        [&names[0], &names[1], &names[2]],
        ranges,
        data.iter().map(|s| {
            (
                [s.q[joints[0]], s.q[joints[1]], s.q[joints[2]]],
                trajectory_color(s.trajectory, n),
            )
        }),
        size,
    )
    .map_err(|m| PlotError::Draw {
        path: path.clone(),
        message: m,
    })?;

    // Tool positions per trajectory.
    let tool: Vec<Vec<[f64; 3]>> = (0..n)
        .map(|t| {
            data.trajectory_points(t)
                .map(|q| {
                    let p = robot.tool_pose(q).translation.vector;
                    [p.x, p.y, p.z]
                })
                .collect()
        })
        .collect();
    view(
        &mid,
        &path,
        "tool paths from above (x, y)",
        scene,
        &tool,
        0,
        1,
    )?;
    view(
        &right,
        &path,
        "tool paths from the side (y, z)",
        scene,
        &tool,
        1,
        2,
    )?;
    root.present().map_err(draw_err(&path))?;
    Ok(())
}

fn short(name: &str) -> &str {
    name.strip_suffix("_joint").unwrap_or(name)
}

/// One orthographic view of the tool paths with the obstacles, axes `a` (horizontal)
/// and `b` (vertical) of world (x, y, z).
fn view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    path: &str,
    title: &str,
    scene: &Scene,
    tool: &[Vec<[f64; 3]>],
    a: usize,
    b: usize,
) -> Result<(), PlotError> {
    let axis = ["x (m)", "y (m)", "z (m)"];
    // Frame the paths and the barrier; the table is large, clip it to the view.
    let pts = tool.iter().flatten();
    let mut ra = padded_range(pts.clone().map(|p| p[a]));
    let mut rb = padded_range(pts.map(|p| p[b]));
    for o in scene.obstacles().iter().filter(|o| o.name != "table") {
        let (lo, hi) = o.aabb();
        ra = (ra.0.min(lo[a]), ra.1.max(hi[a]));
        rb = (rb.0.min(lo[b]), rb.1.max(hi[b]));
    }
    if b == 2 {
        rb.0 = rb.0.min(-0.05); // show the table slab under z = 0
    }
    // Equal scales on both axes so geometry is not distorted.
    let (wa, wb) = (ra.1 - ra.0, rb.1 - rb.0);
    let w = wa.max(wb);
    let ra = ((ra.0 + ra.1 - w) / 2.0, (ra.0 + ra.1 + w) / 2.0);
    let rb = ((rb.0 + rb.1 - w) / 2.0, (rb.0 + rb.1 + w) / 2.0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(ra.0..ra.1, rb.0..rb.1)
        .map_err(draw_err(path))?;
    chart
        .configure_mesh()
        .x_desc(axis[a])
        .y_desc(axis[b])
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .light_line_style(BLACK.mix(0.06))
        .draw()
        .map_err(draw_err(path))?;
    // Obstacles: the table light, others dark; each with its name.
    for o in scene.obstacles() {
        let (lo, hi) = o.aabb();
        let clip = |v: f64, r: (f64, f64)| v.clamp(r.0, r.1);
        let (p0, p1) = (
            (clip(lo[a], ra), clip(lo[b], rb)),
            (clip(hi[a], ra), clip(hi[b], rb)),
        );
        let table = o.name == "table";
        let fill = if table {
            RGBColor(222, 205, 170).mix(0.6)
        } else {
            RGBColor(90, 90, 100).mix(0.75)
        };
        chart
            .draw_series(std::iter::once(Rectangle::new([p0, p1], fill.filled())))
            .map_err(draw_err(path))?;
        if !table {
            chart
                .draw_series(std::iter::once(Text::new(
                    o.name.clone(),
                    (p0.0, p1.1 + 0.01 * w),
                    (FONT, 15).into_font().color(&BLACK),
                )))
                .map_err(draw_err(path))?;
        }
    }
    let n = tool.len();
    for (t, line) in tool.iter().enumerate() {
        let c = trajectory_color(t, n);
        chart
            .draw_series(LineSeries::new(
                line.iter().map(|p| (p[a], p[b])),
                c.mix(0.35).stroke_width(1),
            ))
            .map_err(draw_err(path))?;
    }
    // Starts (circles) and targets (crosses) on top.
    for (t, line) in tool.iter().enumerate() {
        let c = trajectory_color(t, n);
        if let (Some(s), Some(e)) = (line.first(), line.last()) {
            chart
                .draw_series([
                    Circle::new((s[a], s[b]), 3, c.filled()).into_dyn(),
                    Cross::new((e[a], e[b]), 3, c.stroke_width(1)).into_dyn(),
                ])
                .map_err(draw_err(path))?;
        }
    }
    // Obstacles other than the table again on top, outlined, so paths do not hide them.
    for o in scene.obstacles().iter().filter(|o| o.name != "table") {
        let (lo, hi) = o.aabb();
        let r = [(lo[a], lo[b]), (hi[a], hi[b])];
        chart
            .draw_series([
                Rectangle::new(r, RGBColor(90, 90, 100).mix(0.55).filled()),
                Rectangle::new(r, BLACK.stroke_width(2)),
            ])
            .map_err(draw_err(path))?;
    }
    if b == 1 {
        // The robot base at the origin.
        chart
            .draw_series(std::iter::once(Circle::new(
                (0.0, 0.0),
                8,
                BLACK.stroke_width(2),
            )))
            .map_err(draw_err(path))?;
    }
    Ok(())
}
