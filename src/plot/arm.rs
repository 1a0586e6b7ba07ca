//! The arm itself along planned paths: its collision capsules' segments at
//! several poses (from [`Robot::capsules`]), in perspective and from above and
//! the side, with the table, the barrier and request obstacles; and the same
//! motion as a self-contained HTML animation (a canvas and a few lines of
//! script, no network), sampled from the timed trajectory a controller gets.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{chart3d, draw_err, register_fonts, Camera, PlotError, FONT};
use crate::robot::Robot;
use crate::scene::Scene;

/// One joint-space path to draw, in one colour.
pub struct ArmPath {
    /// Legend text.
    pub label: String,
    /// Rows of joint angles (rad), start first.
    pub rows: Vec<Vec<f64>>,
    /// Colour of its poses and tool track.
    pub color: RGBColor,
}

/// What surrounds the arm.
pub struct ArmScene<'a> {
    /// The robot (FK and capsules).
    pub robot: &'a Robot,
    /// Table and barrier.
    pub scene: &'a Scene,
    /// Request obstacles as outline polylines (world frame, m).
    pub obstacles: Vec<Vec<[f64; 3]>>,
}

/// `k` configurations evenly spaced by joint-space length along the straight
/// segments of `rows` (first and last included).
pub fn poses_along(rows: &[Vec<f64>], k: usize) -> Vec<Vec<f64>> {
    let seg: Vec<f64> = rows
        .windows(2)
        .map(|w| {
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let total: f64 = seg.iter().sum();
    if rows.len() < 2 || total == 0.0 || k < 2 {
        return rows.first().cloned().into_iter().collect();
    }
    (0..k)
        .map(|i| {
            let mut s = total * i as f64 / (k - 1) as f64;
            for (j, &l) in seg.iter().enumerate() {
                if s <= l || j == seg.len() - 1 {
                    let t = if l > 0.0 { (s / l).min(1.0) } else { 0.0 };
                    return rows[j]
                        .iter()
                        .zip(&rows[j + 1])
                        .map(|(a, b)| a + t * (b - a))
                        .collect();
                }
                s -= l;
            }
            unreachable!("the loop returns at the last segment")
        })
        .collect()
}

/// The tool's track along the straight joint-space segments of `rows`.
fn tool_track(robot: &Robot, rows: &[Vec<f64>]) -> Vec<[f64; 3]> {
    poses_along(rows, 24 * rows.len().max(2))
        .iter()
        .map(|q| {
            let t = robot.tool_pose(q).translation.vector;
            [t.x, t.y, t.z]
        })
        .collect()
}

/// The capsule segments `(a, b)` of the arm at `q`.
fn links(robot: &Robot, q: &[f64]) -> Vec<([f64; 3], [f64; 3])> {
    robot.capsules(q).into_iter().map(|c| (c.a, c.b)).collect()
}

/// Colour of scene box `k` (the table first, then the barrier and others).
fn box_color(k: usize) -> RGBColor {
    if k == 0 {
        RGBColor(185, 150, 100)
    } else {
        RGBColor(110, 110, 110)
    }
}

const OBSTACLE: RGBColor = RGBColor(230, 120, 20);
/// The view: the arm's reach (m) on x and y, table top to above the arm on z.
const REACH: (f64, f64) = (-0.55, 0.55);
const HEIGHT: (f64, f64) = (-0.05, 0.75);

/// Draws `paths` (each at `poses` poses) in perspective, from above and from
/// the side into a PNG at `out`.
pub fn plot_arm(
    out: &Path,
    s: &ArmScene,
    paths: &[ArmPath],
    poses: usize,
    title: &str,
) -> Result<(), PlotError> {
    register_fonts();
    let name = out.display().to_string();
    let err = draw_err(&name);
    let root = BitMapBackend::new(out, (1800, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let root = root.titled(title, (FONT, 26)).map_err(&err)?;
    let (left, right) = root.split_horizontally(1000);
    let (top, side) = right.split_vertically(470);
    perspective(&left, s, paths, poses).map_err(&err)?;
    plane(&top, s, paths, poses, [0, 1], "from above (x, y in m)").map_err(&err)?;
    plane(&side, s, paths, poses, [0, 2], "from the side (x, z in m)").map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Pose `i` of `n` fades in: early poses light, the last one solid.
fn shade(c: RGBColor, i: usize, n: usize) -> RGBAColor {
    c.mix(0.25 + 0.75 * i as f64 / (n.max(2) - 1) as f64)
}

fn perspective<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &ArmScene,
    paths: &[ArmPath],
    poses: usize,
) -> DrawResult<DB> {
    let camera = Camera {
        pitch: 0.35,
        yaw: 0.75,
        scale: 0.9,
    };
    // plotters' 3-D axes are (x, y = up, z = depth): world z goes up.
    let mut chart = chart3d(area, "perspective", 20, 15, [REACH, HEIGHT, REACH], camera)?;
    chart
        .configure_axes()
        .label_style((FONT, 13))
        .x_formatter(&|v| format!("x {v:.1}"))
        .y_formatter(&|v| format!("z {v:.1}"))
        .z_formatter(&|v| format!("y {v:.1}"))
        .max_light_lines(3)
        .draw()?;
    let p = |q: [f64; 3]| (q[0], q[2], q[1]);
    let clip = |q: [f64; 3]| {
        [
            q[0].clamp(REACH.0, REACH.1),
            q[1].clamp(REACH.0, REACH.1),
            q[2].clamp(HEIGHT.0, HEIGHT.1),
        ]
    };
    for (k, o) in s.scene.obstacles().iter().enumerate() {
        let (lo, hi) = o.aabb();
        let (lo, hi) = (clip(lo), clip(hi));
        let c = box_color(k);
        for z in [lo[2], hi[2]] {
            let ring = [
                [lo[0], lo[1], z],
                [hi[0], lo[1], z],
                [hi[0], hi[1], z],
                [lo[0], hi[1], z],
                [lo[0], lo[1], z],
            ];
            chart.draw_series(std::iter::once(PathElement::new(
                ring.map(p).to_vec(),
                c.stroke_width(2),
            )))?;
        }
        for (x, y) in [
            (lo[0], lo[1]),
            (hi[0], lo[1]),
            (hi[0], hi[1]),
            (lo[0], hi[1]),
        ] {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![p([x, y, lo[2]]), p([x, y, hi[2]])],
                c.stroke_width(2),
            )))?;
        }
    }
    for l in &s.obstacles {
        chart.draw_series(std::iter::once(PathElement::new(
            l.iter().map(|&q| p(clip(q))).collect::<Vec<_>>(),
            OBSTACLE.stroke_width(2),
        )))?;
    }
    for path in paths {
        let track = tool_track(s.robot, &path.rows);
        chart
            .draw_series(std::iter::once(PathElement::new(
                track.iter().map(|&q| p(q)).collect::<Vec<_>>(),
                path.color.stroke_width(2),
            )))?
            .label(path.label.clone())
            .legend({
                let c = path.color;
                move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(3))
            });
        let ps = poses_along(&path.rows, poses);
        for (i, q) in ps.iter().enumerate() {
            let c = shade(path.color, i, ps.len());
            for (a, b) in links(s.robot, q) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![p(a), p(b)],
                    c.stroke_width(4),
                )))?;
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 17))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .draw()?;
    Ok(())
}

/// A 2-D view onto world axes `axes` (0 = x, 1 = y, 2 = z).
fn plane<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &ArmScene,
    paths: &[ArmPath],
    poses: usize,
    axes: [usize; 2],
    caption: &str,
) -> DrawResult<DB> {
    let range = |a: usize| if a == 2 { HEIGHT } else { REACH };
    let (rx, ry) = (range(axes[0]), range(axes[1]));
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 18))
        .margin(12)
        .x_label_area_size(28)
        .y_label_area_size(44)
        .build_cartesian_2d(rx.0..rx.1, ry.0..ry.1)?;
    chart
        .configure_mesh()
        .label_style((FONT, 13))
        .light_line_style(BLACK.mix(0.06))
        .draw()?;
    let p = |q: [f64; 3]| (q[axes[0]], q[axes[1]]);
    for (k, o) in s.scene.obstacles().iter().enumerate() {
        let (lo, hi) = o.aabb();
        let c = box_color(k);
        chart.draw_series(std::iter::once(Rectangle::new(
            [p(lo), p(hi)],
            c.mix(if k == 0 { 0.18 } else { 0.5 }).filled(),
        )))?;
    }
    for l in &s.obstacles {
        chart.draw_series(std::iter::once(PathElement::new(
            l.iter().map(|&q| p(q)).collect::<Vec<_>>(),
            OBSTACLE.stroke_width(2),
        )))?;
    }
    for path in paths {
        let track = tool_track(s.robot, &path.rows);
        chart.draw_series(std::iter::once(PathElement::new(
            track.iter().map(|&q| p(q)).collect::<Vec<_>>(),
            path.color.stroke_width(2),
        )))?;
        let ps = poses_along(&path.rows, poses);
        for (i, q) in ps.iter().enumerate() {
            let c = shade(path.color, i, ps.len());
            for (a, b) in links(s.robot, q) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![p(a), p(b)],
                    c.stroke_width(3),
                )))?;
            }
        }
    }
    Ok(())
}

/// Writes a self-contained HTML page at `out` that animates the arm through
/// `frames` (configurations `dt` seconds apart) from above and from the side,
/// with the table, barrier and request obstacles; it needs no network.
pub fn arm_html(
    out: &Path,
    s: &ArmScene,
    frames: &[Vec<f64>],
    dt: f64,
    title: &str,
) -> Result<(), PlotError> {
    let num = |v: f64| format!("{:.4}", v);
    let pt = |q: [f64; 3]| format!("[{},{},{}]", num(q[0]), num(q[1]), num(q[2]));
    let frames_js: Vec<String> = frames
        .iter()
        .map(|q| {
            let segs: Vec<String> = links(s.robot, q)
                .into_iter()
                .map(|(a, b)| format!("[{},{}]", pt(a), pt(b)))
                .collect();
            format!("[{}]", segs.join(","))
        })
        .collect();
    let track: Vec<String> = frames
        .iter()
        .map(|q| {
            let t = s.robot.tool_pose(q).translation.vector;
            pt([t.x, t.y, t.z])
        })
        .collect();
    let boxes: Vec<String> = s
        .scene
        .obstacles()
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let (lo, hi) = o.aabb();
            let c = box_color(k);
            format!(
                "{{lo:{},hi:{},c:'rgba({},{},{},{})'}}",
                pt(lo),
                pt(hi),
                c.0,
                c.1,
                c.2,
                if k == 0 { 0.25 } else { 0.6 }
            )
        })
        .collect();
    let obstacles: Vec<String> = s
        .obstacles
        .iter()
        .map(|l| {
            format!(
                "[{}]",
                l.iter().map(|&q| pt(q)).collect::<Vec<_>>().join(",")
            )
        })
        .collect();
    let page = HTML
        .replace("@TITLE@", &html_escape(title))
        .replace("@FRAMES@", &frames_js.join(",\n"))
        .replace("@TRACK@", &track.join(","))
        .replace("@BOXES@", &boxes.join(","))
        .replace("@OBSTACLES@", &obstacles.join(","))
        .replace("@DT@", &format!("{dt}"));
    std::fs::write(out, page).map_err(|e| PlotError::Draw {
        path: out.display().to_string(),
        message: e.to_string(),
    })
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The page: two canvases (x–y from above, x–z from the side), a play button
/// and a time slider; the data is filled in by [`arm_html`].
const HTML: &str = r#"<!doctype html>
<html><head><meta charset="utf-8"><title>@TITLE@</title>
<style>body{font-family:sans-serif;margin:16px}canvas{border:1px solid #ccc;margin-right:12px}</style>
</head><body>
<h3>@TITLE@</h3>
<div><canvas id="top" width="520" height="520"></canvas><canvas id="side" width="520" height="400"></canvas></div>
<p><button id="play">pause</button> <input id="t" type="range" min="0" value="0" style="width:520px">
<span id="label"></span></p>
<p>Left: from above (x right, y up). Right: from the side (x right, z up). Brown: table, grey: barrier,
orange: request obstacles, blue: the arm's capsule segments, light blue: the tool's track. Metres, robot base frame.</p>
<script>
const F=[@FRAMES@];
const TRACK=[@TRACK@];
const BOXES=[@BOXES@];
const OBST=[@OBSTACLES@];
const DT=@DT@;
const views=[{c:document.getElementById('top'),a:[0,1],lo:[-0.55,-0.55],hi:[0.55,0.55]},
             {c:document.getElementById('side'),a:[0,2],lo:[-0.55,-0.05],hi:[0.55,0.8]}];
const slider=document.getElementById('t'), label=document.getElementById('label'), btn=document.getElementById('play');
slider.max=F.length-1;
let i=0, playing=true;
function xy(v,p){const w=v.c.width,h=v.c.height;
  return [(p[v.a[0]]-v.lo[0])/(v.hi[0]-v.lo[0])*w, h-(p[v.a[1]]-v.lo[1])/(v.hi[1]-v.lo[1])*h];}
function line(g,v,pts,style,width){g.strokeStyle=style;g.lineWidth=width;g.beginPath();
  pts.forEach((p,k)=>{const [x,y]=xy(v,p);k?g.lineTo(x,y):g.moveTo(x,y);});g.stroke();}
function draw(){for(const v of views){const g=v.c.getContext('2d');g.clearRect(0,0,v.c.width,v.c.height);
  for(const b of BOXES){const [x0,y0]=xy(v,b.lo),[x1,y1]=xy(v,b.hi);g.fillStyle=b.c;
    g.fillRect(Math.min(x0,x1),Math.min(y0,y1),Math.abs(x1-x0),Math.abs(y1-y0));}
  for(const o of OBST) line(g,v,o,'rgb(230,120,20)',2);
  line(g,v,TRACK,'rgba(30,80,220,0.35)',2);
  for(const s of F[i]) line(g,v,s,'rgb(30,80,220)',5);}
  slider.value=i; label.textContent=`t = ${(i*DT).toFixed(2)} s of ${((F.length-1)*DT).toFixed(2)} s`;}
slider.oninput=()=>{i=+slider.value;draw();};
btn.onclick=()=>{playing=!playing;btn.textContent=playing?'pause':'play';};
setInterval(()=>{if(playing){i=(i+1)%F.length;draw();}},DT*1000);
draw();
</script></body></html>
"#;

#[cfg(test)]
mod tests {
    use super::poses_along;

    #[test]
    fn poses_are_spaced_by_length_and_keep_the_ends() {
        let rows = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 3.0]];
        let p = poses_along(&rows, 5);
        assert_eq!(p.len(), 5);
        assert_eq!(p[0], rows[0]);
        assert_eq!(p[4], rows[2]);
        // Total length 4: the second pose lies at length 1, the corner.
        assert!(
            (p[1][0] - 1.0).abs() < 1e-12 && p[1][1].abs() < 1e-12,
            "{p:?}"
        );
        assert!((p[2][1] - 1.0).abs() < 1e-12, "{p:?}");
    }
}
