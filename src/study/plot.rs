//! `study.png`: grouped bars, ours vs the paper, per row — QE, edges, CM and CM after
//! the reduction, one line of panels per table. Bars read better than the table for the
//! shape of a ranking (which model is best, how far apart).

use plotters::prelude::*;

use super::report::display_name;
use super::{RowResult, StudyReport, TableId};
use crate::plot::{draw_err, register_fonts, PlotError, FONT};

const OURS: RGBColor = RGBColor(31, 119, 180);
const PAPER: RGBColor = RGBColor(230, 120, 20);

struct Panel {
    title: String,
    labels: Vec<String>,
    ours: Vec<Option<f64>>,
    paper: Vec<Option<f64>>,
    fmt: fn(f64) -> String,
}

fn finite(v: Option<f64>) -> Option<f64> {
    v.filter(|x| x.is_finite())
}

type Get = fn(&RowResult) -> Option<f64>;

fn panels(title: &str, rows: &[&RowResult], label: fn(&RowResult) -> String) -> [Panel; 4] {
    let labels: Vec<String> = rows.iter().map(|r| label(r)).collect();
    let mk = |what: &str, o: Get, p: Get, fmt: fn(f64) -> String| Panel {
        title: format!("{title}: {what}"),
        labels: labels.clone(),
        ours: rows.iter().map(|r| finite(o(r))).collect(),
        paper: rows.iter().map(|r| finite(p(r))).collect(),
        fmt,
    };
    [
        mk(
            "QE (rad)",
            |r| Some(r.evaluation.qe),
            |r| r.paper.map(|p| p.qe),
            |v| format!("{v:.3}"),
        ),
        mk(
            "#Con. (edges)",
            |r| Some(r.evaluation.edges as f64),
            |r| r.paper.map(|p| p.edges as f64),
            |v| format!("{:.1}k", v / 1000.0),
        ),
        mk(
            "CM before reduction",
            |r| r.evaluation.cm,
            |r| r.paper.map(|p| p.cm),
            |v| format!("{v:.1}"),
        ),
        mk(
            "CM after reduction",
            |r| r.evaluation.cm_reduced,
            |r| r.paper.and_then(|p| p.cm_reduced),
            |v| format!("{v:.1}"),
        ),
    ]
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Debug| format!("{e:?}");
    let n = p.labels.len().max(1);
    let top = p
        .ours
        .iter()
        .chain(&p.paper)
        .flatten()
        .fold(0.0f64, |a, &b| a.max(b));
    let top = if top > 0.0 { top * 1.18 } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 19))
        .margin(12)
        .x_label_area_size(34)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..n as f64, 0.0..top)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .x_labels(0)
        .y_labels(6)
        .y_label_formatter(&|v: &f64| {
            if top > 1000.0 {
                format!("{:.0}k", v / 1000.0)
            } else if top < 1.0 {
                format!("{v:.2}")
            } else {
                format!("{v:.0}")
            }
        })
        .label_style((FONT, 14))
        .light_line_style(BLACK.mix(0.08))
        .draw()
        .map_err(|x| e(&x))?;
    let small = (FONT, 13).into_font().color(&BLACK);
    for i in 0..p.labels.len() {
        let x0 = i as f64;
        for (k, (v, c)) in [(p.ours[i], OURS), (p.paper[i], PAPER)]
            .into_iter()
            .enumerate()
        {
            let (a, b) = (
                x0 + 0.12 + 0.38 * k as f64,
                x0 + 0.12 + 0.38 * (k + 1) as f64,
            );
            match v {
                Some(v) => {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(a, 0.0), (b, v)],
                            c.filled(),
                        )))
                        .map_err(|x| e(&x))?;
                    chart
                        .draw_series(std::iter::once(Text::new(
                            (p.fmt)(v),
                            (a, v + top * 0.015),
                            small.clone(),
                        )))
                        .map_err(|x| e(&x))?;
                }
                None => {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            "n/a".to_string(),
                            (a + 0.04, top * 0.02),
                            small.clone().color(&c),
                        )))
                        .map_err(|x| e(&x))?;
                }
            }
        }
    }
    // Group names under the axis, centred on each group (drawn on the panel, in pixels).
    let name = (FONT, 16).into_font().color(&BLACK);
    // backend_coord is in whole-image pixels; the panel draws relative to its corner.
    let (bx, by) = area.get_base_pixel();
    for (i, l) in p.labels.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
        let (px, py) = (px - bx, py - by);
        let w = l.chars().count() as i32 * 4;
        area.draw(&Text::new(l.clone(), (px - w, py + 8), name.clone()))
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

/// Draws the study picture to `path` (PNG).
pub fn plot_study(rep: &StudyReport, path: &std::path::Path) -> Result<(), PlotError> {
    register_fonts();
    let ps = path.display().to_string();
    // One data set per picture: the first (the paper-style set when both ran).
    let (set, info) = match rep.data.first() {
        Some((n, i)) => (n.as_str(), Some(i)),
        None => ("", None),
    };
    let gng: Vec<&RowResult> = rep
        .table(TableId::GngParams)
        .filter(|r| r.data == set)
        .collect();
    let models: Vec<&RowResult> = rep
        .table(TableId::Models)
        .filter(|r| r.data == set)
        .collect();
    let mut lines = Vec::new();
    if !models.is_empty() {
        lines.push(panels("SONN comparison", &models, |r| {
            display_name(r.model).to_string()
        }));
    }
    if !gng.is_empty() {
        lines.push(panels("GNG parameter study", &gng, |r| r.id.clone()));
    }
    let (w, h_line) = (2000u32, 2 * 440u32);
    let h = 60 + h_line * lines.len() as u32;
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err(&ps))?;
    let (head, body) = root.split_vertically(60);
    // Legend as the header: one swatch per series.
    let font = (FONT, 20).into_font().color(&BLACK);
    for (k, (name, c)) in [("ours", OURS), ("paper (paper.tex)", PAPER)]
        .into_iter()
        .enumerate()
    {
        let x = 40 + 260 * k as i32;
        head.draw(&Rectangle::new([(x, 20), (x + 28, 40)], c.filled()))
            .map_err(draw_err(&ps))?;
        head.draw(&Text::new(name, (x + 38, 19), font.clone()))
            .map_err(draw_err(&ps))?;
    }
    head.draw(&Text::new(
        format!(
            "data set '{set}': {} trajectories, {} samples per run{}",
            info.map_or(0, |i| i.trajectories),
            info.map_or(0, |i| i.samples),
            rep.runs_override
                .map_or(String::new(), |r| format!("; #R = {r} for every row"))
        ),
        (600, 19),
        font.clone(),
    ))
    .map_err(draw_err(&ps))?;
    // Two lines of two panels per table (flat index table·4 + panel).
    let rows = body.split_evenly((2 * lines.len().max(1), 2));
    for (i, line) in lines.iter().enumerate() {
        for (j, p) in line.iter().enumerate() {
            draw_panel(&rows[i * 4 + j], p).map_err(|m| PlotError::Draw {
                path: ps.clone(),
                message: m,
            })?;
        }
    }
    root.present().map_err(draw_err(&ps))?;
    Ok(())
}
