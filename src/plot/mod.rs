//! Pictures of data, networks and paths (PNG, plotters bitmap backend).
//!
//! Shared helpers live here so every picture looks alike: [`register_fonts`]
//! (an embedded DejaVu Sans, so text renders on machines without fonts),
//! [`trajectory_color`], [`chart3d`] (the one 3-D chart setup), [`scatter3d`]
//! (a 3-D scatter with labelled axes, the paper's coverage view),
//! [`obstacle_outline`] and [`PlotError`]. [`data`] draws training data,
//! [`arm`] the arm along planned paths (pictures and an HTML animation),
//! [`network`] a graph at its tool positions.

pub mod arm;
pub mod data;
pub mod network;
pub mod trajectory;

use plotters::coord::cartesian::Cartesian3d;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::sync::Once;
use thiserror::Error;

/// Why a picture could not be drawn.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The drawing backend failed (usually: the output file cannot be written).
    #[error("cannot draw {path}: {message}; check that the directory exists and is writable")]
    Draw {
        /// Output file.
        path: String,
        /// What plotters reported.
        message: String,
    },
    /// The request cannot be drawn (e.g. a joint index beyond the data's joints).
    #[error("{0}")]
    Invalid(String),
}

/// The font family every picture uses.
pub const FONT: &str = "sans-serif";

/// Registers the embedded DejaVu Sans as [`FONT`] (once per process).
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TTF shipped by the `dejavu` crate.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// A distinct, saturated colour for trajectory `i` of `n`: evenly spaced hues for a
/// few trajectories, else the hue walks the circle by the golden angle so that
/// neighbouring trajectories differ.
pub fn trajectory_color(i: usize, n: usize) -> RGBColor {
    let h = if n <= 12 {
        i as f64 / n.max(1) as f64
    } else {
        (i as f64 * 0.618_033_988_75).fract()
    };
    hsl_to_rgb(h, 0.75, 0.45)
}

/// HSL (all in [0, 1]) to RGB.
pub fn hsl_to_rgb(h: f64, s: f64, l: f64) -> RGBColor {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = h * 6.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let to = |v: f64| ((v + m).clamp(0.0, 1.0) * 255.0).round() as u8;
    RGBColor(to(r), to(g), to(b))
}

/// Maps a plotters error to [`PlotError::Draw`].
pub fn draw_err<E: std::fmt::Debug>(path: &str) -> impl Fn(E) -> PlotError + '_ {
    move |e| PlotError::Draw {
        path: path.to_string(),
        message: format!("{e:?}"),
    }
}

/// `(min, max)` of values, padded by 5 % (and at least 1e-3) so points sit inside.
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad, hi + pad)
}

/// A camera for [`chart3d`]: plotters' pitch and yaw (radians) and scale.
#[derive(Debug, Clone, Copy)]
pub struct Camera {
    /// Tilt toward the viewer.
    pub pitch: f64,
    /// Turn about the vertical axis.
    pub yaw: f64,
    /// Zoom (1 = the whole area).
    pub scale: f64,
}

/// The 3-D chart every 3-D picture draws on: a caption of `caption_size` px,
/// `margin` px, plotters' axis ranges `[x, y (up), z (depth)]`, seen from `camera`.
pub fn chart3d<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: impl AsRef<str>,
    caption_size: u32,
    margin: u32,
    ranges: [(f64, f64); 3],
    camera: Camera,
) -> Result<Chart3d<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    register_fonts();
    let [x, y, z] = ranges;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, caption_size))
        .margin(margin)
        .build_cartesian_3d(x.0..x.1, y.0..y.1, z.0..z.1)?;
    chart.with_projection(move |mut p| {
        p.pitch = camera.pitch;
        p.yaw = camera.yaw;
        p.scale = camera.scale;
        p.into_matrix()
    });
    Ok(chart)
}

/// What [`chart3d`] returns.
pub type Chart3d<'a, DB> =
    ChartContext<'a, DB, Cartesian3d<RangedCoordf64, RangedCoordf64, RangedCoordf64>>;

/// A 3-D scatter of coloured points with axis names, in `area`.
///
/// `ranges` are the axis ranges; points outside are clipped by plotters.
pub fn scatter3d<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    axis_names: [&str; 3],
    ranges: [(f64, f64); 3],
    points: impl Iterator<Item = ([f64; 3], RGBColor)>,
    point_size: u32,
) -> Result<(), String> {
    let camera = Camera {
        pitch: 0.35,
        yaw: 0.7,
        scale: 0.75,
    };
    let (x, y, z) = (ranges[0], ranges[2], ranges[1]);
    let mut chart =
        chart3d(area, title, 22, 10, [x, y, z], camera).map_err(|e| format!("{e:?}"))?;
    chart
        .configure_axes()
        .label_style((FONT, 13))
        .light_grid_style(BLACK.mix(0.12))
        .max_light_lines(4)
        .draw()
        .map_err(|e| format!("{e:?}"))?;
    // plotters' 3-D axes are (x, y = up, z = depth): the data's third axis goes up.
    chart
        .draw_series(
            points.map(|(p, c)| Circle::new((p[0], p[2], p[1]), point_size, c.mix(0.7).filled())),
        )
        .map_err(|e| format!("{e:?}"))?;
    // Axis names beside the edges that carry the tick labels (plotters draws x ticks
    // along z = max, depth ticks along x = max, height ticks along x = min, z = max).
    let style = (FONT, 17).into_font().color(&BLACK);
    let below = y.0 - 0.16 * (y.1 - y.0);
    let labels = [
        (axis_names[0], (0.5 * (x.0 + x.1), below, z.1)),
        (axis_names[1], (x.1, below, 0.5 * (z.0 + z.1))),
        (axis_names[2], (x.0, y.1 + 0.06 * (y.1 - y.0), z.1)),
    ];
    chart
        .draw_series(
            labels
                .into_iter()
                .map(|(t, at)| Text::new(t.to_string(), at, style.clone())),
        )
        .map_err(|e| format!("{e:?}"))?;
    Ok(())
}

/// Corners of a request obstacle's outline: a box's 12 edges or a sphere's three
/// great circles, as polylines in the world frame.
pub fn obstacle_outline(o: &sonnplan_ipc::Obstacle) -> Vec<Vec<[f64; 3]>> {
    let c = o.center.map(|v| v as f64);
    if o.kind == sonnplan_ipc::OBSTACLE_SPHERE {
        let r = o.half_extents[0] as f64;
        return (0..3)
            .map(|axis| {
                (0..=48)
                    .map(|i| {
                        let t = i as f64 / 48.0 * std::f64::consts::TAU;
                        let (u, v) = (r * t.cos(), r * t.sin());
                        let mut p = c;
                        p[(axis + 1) % 3] += u;
                        p[(axis + 2) % 3] += v;
                        p
                    })
                    .collect()
            })
            .collect();
    }
    let q = o.rotation.map(|v| v as f64);
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let [x, y, z, w] = if n > 0.0 {
        q.map(|v| v / n)
    } else {
        [0.0, 0.0, 0.0, 1.0]
    };
    let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
    let h = o.half_extents.map(|v| v as f64);
    let corner = |sx: f64, sy: f64, sz: f64| {
        let p = rot * nalgebra::Vector3::new(sx * h[0], sy * h[1], sz * h[2]);
        [c[0] + p.x, c[1] + p.y, c[2] + p.z]
    };
    let mut lines = Vec::new();
    for s in [-1.0, 1.0] {
        lines.push(vec![
            corner(-1.0, -1.0, s),
            corner(1.0, -1.0, s),
            corner(1.0, 1.0, s),
            corner(-1.0, 1.0, s),
            corner(-1.0, -1.0, s),
        ]);
    }
    for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        lines.push(vec![corner(sx, sy, -1.0), corner(sx, sy, 1.0)]);
    }
    lines
}
