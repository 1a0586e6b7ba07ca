//! A graph in the robot's workspace: each neuron at the tool position its
//! joint angles give, seen from above and from the side, coloured by its
//! degree (how many edges meet there), over the table and barrier; the edges
//! faint underneath. Ten thousand neurons in joint space are a blob; at
//! their tool positions they show where the graph covers the workspace and
//! where it is thin.

use std::path::Path;

use plotters::prelude::*;

use super::{draw_err, hsl_to_rgb, register_fonts, PlotError, FONT};
use crate::graph::Graph;
use crate::robot::Robot;
use crate::scene::Scene;

/// Colour of degree `d` on a scale up to `max`: blue (few edges) to red (many).
fn degree_color(d: usize, max: usize) -> RGBColor {
    let t = (d as f64 / max.max(1) as f64).clamp(0.0, 1.0);
    hsl_to_rgb(0.66 * (1.0 - t), 0.85, 0.45)
}

/// Draws `g` (a 6-joint graph of `robot`) at its tool positions into `out`.
pub fn plot_network_tool(
    out: &Path,
    g: &Graph,
    robot: &Robot,
    scene: &Scene,
    title: &str,
) -> Result<(), PlotError> {
    if g.dof() != robot.dof() {
        return Err(PlotError::Invalid(format!(
            "the graph has {} joints, the robot {}: draw it in joint space (--view joints)",
            g.dof(),
            robot.dof()
        )));
    }
    register_fonts();
    let name = out.display().to_string();
    let err = draw_err(&name);
    let tool: Vec<[f64; 3]> = (0..g.n_neurons())
        .map(|i| {
            let t = robot.tool_pose(g.weight(i)).translation.vector;
            [t.x, t.y, t.z]
        })
        .collect();
    let mut degree = vec![0usize; g.n_neurons()];
    for &[u, v] in g.edges() {
        degree[u as usize] += 1;
        degree[v as usize] += 1;
    }
    // The scale ends at the 99th percentile so a few hubs do not wash it out.
    let mut sorted = degree.clone();
    sorted.sort_unstable();
    let top = sorted
        .get(sorted.len().saturating_sub(1) * 99 / 100)
        .copied()
        .unwrap_or(1)
        .max(1);
    let root = BitMapBackend::new(out, (1800, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let root = root.titled(title, (FONT, 26)).map_err(&err)?;
    let (views, legend) = root.split_horizontally(1640);
    let (above, side) = views.split_horizontally(820);
    // Draw low degrees first so the well-connected neurons stay visible.
    let mut order: Vec<usize> = (0..g.n_neurons()).collect();
    order.sort_by_key(|&i| degree[i]);
    for (area, axes, caption, ry) in [
        (
            &above,
            [0usize, 1usize],
            "tool positions from above (x, y in m)",
            (-0.5, 0.5),
        ),
        (&side, [0, 2], "from the side (x, z in m)", (-0.05, 0.75)),
    ] {
        let mut chart = ChartBuilder::on(area)
            .caption(caption, (FONT, 18))
            .margin(12)
            .x_label_area_size(28)
            .y_label_area_size(44)
            .build_cartesian_2d(-0.5..0.5, ry.0..ry.1)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .label_style((FONT, 13))
            .light_line_style(BLACK.mix(0.06))
            .draw()
            .map_err(&err)?;
        let p = |q: &[f64; 3]| (q[axes[0]], q[axes[1]]);
        for (k, o) in scene.obstacles().iter().enumerate() {
            let (lo, hi) = o.aabb();
            let c = if k == 0 {
                RGBColor(185, 150, 100).mix(0.15)
            } else {
                RGBColor(110, 110, 110).mix(0.45)
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [p(&lo), p(&hi)],
                    c.filled(),
                )))
                .map_err(&err)?;
        }
        chart
            .draw_series(g.edges().iter().map(|&[u, v]| {
                PathElement::new(
                    vec![p(&tool[u as usize]), p(&tool[v as usize])],
                    BLACK.mix(0.05),
                )
            }))
            .map_err(&err)?;
        chart
            .draw_series(
                order
                    .iter()
                    .map(|&i| Circle::new(p(&tool[i]), 2, degree_color(degree[i], top).filled())),
            )
            .map_err(&err)?;
    }
    // Colour scale.
    let mut bar = ChartBuilder::on(&legend)
        .caption("edges per neuron", (FONT, 15))
        .margin(20)
        .y_label_area_size(36)
        .build_cartesian_2d(0.0..1.0, 0.0..top as f64)
        .map_err(&err)?;
    bar.configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .label_style((FONT, 13))
        .draw()
        .map_err(&err)?;
    bar.draw_series((0..top).map(|d| {
        Rectangle::new(
            [(0.0, d as f64), (1.0, d as f64 + 1.0)],
            degree_color(d, top).filled(),
        )
    }))
    .map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}
