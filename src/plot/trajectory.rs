//! The timed trajectory over time: joint positions (top) and velocities
//! (bottom, with each joint's limit dashed), sampled from the wire's timing
//! model ([`Trajectory`]) exactly as a controller executes it.

use super::{draw_err, padded_range, register_fonts, trajectory_color, PlotError, FONT};
use crate::plan::timing::Limits;
use plotters::prelude::*;
use sonnplan_ipc::trajectory::Trajectory;
use std::path::Path;

/// Draws positions and velocities of `traj` into a PNG at `out`; `names`
/// label the joints, `limits` gives the velocity limit lines.
pub fn plot_timing(
    out: &Path,
    traj: &Trajectory,
    limits: &Limits,
    names: &[String],
    title: &str,
) -> Result<(), PlotError> {
    let dof = traj.dof();
    if limits.dof() != dof {
        return Err(PlotError::Invalid(format!(
            "the trajectory has {dof} joints, the limits {}",
            limits.dof()
        )));
    }
    register_fonts();
    let path = out.display().to_string();
    let d = traj.duration().max(1e-3);
    let n = 1000usize;
    let samples: Vec<(f64, _)> = (0..=n)
        .map(|k| {
            let t = d * k as f64 / n as f64;
            (t, traj.sample(t))
        })
        .collect();
    let root = BitMapBackend::new(out, (1200, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err(&path))?;
    let (top, bottom) = root.split_vertically(450);
    let name = |j: usize| names.get(j).cloned().unwrap_or_else(|| format!("q{j}"));
    for (panel, area) in [(0usize, &top), (1, &bottom)] {
        let value = |s: &sonnplan_ipc::trajectory::TrajectoryState, j: usize| {
            if panel == 0 {
                s.q[j]
            } else {
                s.qd[j]
            }
        };
        let mut range = padded_range(
            samples
                .iter()
                .flat_map(|(_, s)| (0..dof).map(move |j| value(s, j))),
        );
        if panel == 1 {
            let vmax = limits.velocity().iter().cloned().fold(0.0, f64::max);
            if vmax.is_finite() {
                range = (range.0.min(-vmax * 1.05), range.1.max(vmax * 1.05));
            }
        }
        let caption = if panel == 0 {
            format!("{title}: joint positions (rad)")
        } else {
            "joint velocities (rad/s), limits dashed".to_string()
        };
        let mut chart = ChartBuilder::on(area)
            .caption(caption, (FONT, 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..d, range.0..range.1)
            .map_err(draw_err(&path))?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .light_line_style(BLACK.mix(0.06))
            .draw()
            .map_err(draw_err(&path))?;
        for j in 0..dof {
            let c = trajectory_color(j, dof);
            let s = chart
                .draw_series(LineSeries::new(
                    samples.iter().map(|(t, s)| (*t, value(s, j))),
                    c.stroke_width(2),
                ))
                .map_err(draw_err(&path))?;
            if panel == 0 {
                s.label(name(j)).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            }
            let v = limits.velocity()[j];
            if panel == 1 && v.is_finite() {
                for sign in [-1.0, 1.0] {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(0.0, sign * v), (d, sign * v)],
                            6,
                            4,
                            c.mix(0.6).stroke_width(1),
                        ))
                        .map_err(draw_err(&path))?;
                }
            }
        }
        if panel == 0 {
            chart
                .configure_series_labels()
                .label_font((FONT, 13))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK.mix(0.3))
                .draw()
                .map_err(draw_err(&path))?;
        }
    }
    root.present().map_err(draw_err(&path))?;
    Ok(())
}
