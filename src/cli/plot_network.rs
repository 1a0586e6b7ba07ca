//! `sonnplan plot network` and `sonnplan plot path` (the GNG engineer's arms of `plot`).

use std::path::PathBuf;

use anyhow::{bail, Context};
use plotters::prelude::*;

use sonnplan::data::read_csv;
use sonnplan::graph::Graph;
use sonnplan::metrics::Query;
use sonnplan::plan::check::SceneCheck;
use sonnplan::plan::reduction::{reduce, DEFAULT_THRESHOLD};
use sonnplan::plan::smooth::smooth;
use sonnplan::plan::timing::{time_path, Limits};
use sonnplan::plan::{IndexedGraph, Wavefront};
use sonnplan::plot::{chart3d, obstacle_outline, Camera};
use sonnplan::sonn::checkpoint::Checkpoint;
use sonnplan_ipc::trajectory::{path_length, Trajectory};
use sonnplan_ipc::{MAX_DOF, MAX_WAYPOINTS};

/// Arguments of `sonnplan plot network`.
#[derive(clap::Args)]
pub struct NetworkArgs {
    /// Checkpoint written by `sonnplan train`.
    #[arg(long)]
    pub model_file: PathBuf,
    /// Training samples to draw in blue (CSV).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// `tool`: each neuron at its tool position from above and the side,
    /// coloured by degree (6-joint graphs); `joints`: three joints in 3-D.
    #[arg(long, default_value = "tool")]
    pub view: String,
    /// Three joint indices for the axes of `--view joints` (given alone, it
    /// chooses that view).
    #[arg(long, value_delimiter = ',')]
    pub joints: Option<Vec<usize>>,
    /// Draw the graph before connection reduction (default: the reduced
    /// graph, the one `export --reduce` writes and the service serves).
    #[arg(long)]
    pub unreduced: bool,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `sonnplan plot path`.
#[derive(clap::Args)]
pub struct PathArgs {
    /// Checkpoint written by `sonnplan train`.
    #[arg(long)]
    pub model_file: PathBuf,
    /// Trajectories to draw a query from (first sample of one → last of another).
    #[arg(long)]
    pub data: PathBuf,
    /// Which seeded query (`eval`'s query set, seed 7).
    #[arg(long, default_value_t = 0)]
    pub query: usize,
    /// Plan on the unreduced graph.
    #[arg(long)]
    pub unreduced: bool,
    /// Also draw the shortcut-smoothed path (blue) beside the raw one (red);
    /// every shortcut passes the service's whole-arm segment check.
    #[arg(long)]
    pub smooth: bool,
    /// Also write the timed trajectory (smoothed with `--smooth`, else raw):
    /// joint positions and velocities over time, to this PNG.
    #[arg(long)]
    pub timing: Option<PathBuf>,
    /// Request obstacles to draw (`box:cx,cy,cz,hx,hy,hz[,qx,qy,qz,qw]` or
    /// `sphere:cx,cy,cz,r`, metres); the caption gives the path's clearance to them.
    #[arg(long = "obstacle")]
    pub obstacles: Vec<String>,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

fn bounds(points: impl Iterator<Item = [f64; 3]>) -> [(f64, f64); 3] {
    let mut b = [(f64::INFINITY, f64::NEG_INFINITY); 3];
    for p in points {
        for k in 0..3 {
            b[k].0 = b[k].0.min(p[k]);
            b[k].1 = b[k].1.max(p[k]);
        }
    }
    for r in &mut b {
        if r.1.partial_cmp(&r.0) != Some(std::cmp::Ordering::Greater) {
            *r = (r.0 - 1.0, r.0 + 1.0);
        }
    }
    b
}

/// Draws neurons (red), edges (grey) and samples (blue) over three joints.
pub fn network(a: NetworkArgs) -> anyhow::Result<()> {
    let ck = Checkpoint::load(&a.model_file, None)?;
    let mut g: Graph = ck.model.model().graph();
    if !a.unreduced {
        g = reduce(&g, DEFAULT_THRESHOLD).0;
    }
    let which = if a.unreduced {
        "unreduced"
    } else {
        "reduced, as served"
    };
    let robot = sonnplan::robot::Robot::ur3();
    let tool_view = match a.view.as_str() {
        "tool" => a.joints.is_none() && g.dof() == robot.dof(),
        "joints" => false,
        v => bail!("--view {v}: use tool or joints"),
    };
    if tool_view {
        let title = format!(
            "{} — {} neurons, {} edges ({which})",
            ck.kind,
            g.n_neurons(),
            g.n_edges()
        );
        let scene = sonnplan::scene::Scene::table_and_barrier();
        sonnplan::plot::network::plot_network_tool(&a.out, &g, &robot, &scene, &title)?;
        println!(
            "wrote {}: {} neurons of the {which} graph at their tool positions, coloured by edges per neuron",
            a.out.display(),
            g.n_neurons()
        );
        return Ok(());
    }
    let joints = a.joints.unwrap_or_else(|| vec![0, 1, 2]);
    if joints.len() != 3 {
        bail!("--joints needs three indices, e.g. 0,1,2");
    }
    let j = [joints[0], joints[1], joints[2]];
    if j.iter().any(|&k| k >= g.dof()) {
        bail!("joint index out of range: the model has {} joints", g.dof());
    }
    let pick = |w: &[f64]| [w[j[0]], w[j[1]], w[j[2]]];
    let data = match &a.data {
        Some(p) => Some(read_csv(p, None).with_context(|| format!("reading {}", p.display()))?),
        None => None,
    };
    let mut pts: Vec<[f64; 3]> = (0..g.n_neurons()).map(|i| pick(g.weight(i))).collect();
    if let Some(d) = &data {
        pts.extend(d.flat().chunks_exact(d.dof()).map(pick));
    }
    let b = bounds(pts.into_iter());
    let root = BitMapBackend::new(&a.out, (1400, 1200)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "{} — {} neurons, {} edges ({which})",
        ck.kind,
        g.n_neurons(),
        g.n_edges()
    );
    let camera = Camera {
        pitch: 0.45,
        yaw: 0.6,
        scale: 0.85,
    };
    let mut chart = chart3d(&root, title, 28, 20, b, camera)?;
    chart
        .configure_axes()
        .x_formatter(&|v| format!("q{} {v:.1}", j[0]))
        .y_formatter(&|v| format!("q{} {v:.1}", j[1]))
        .z_formatter(&|v| format!("q{} {v:.1}", j[2]))
        .draw()?;
    if let Some(d) = &data {
        chart.draw_series(d.flat().chunks_exact(d.dof()).map(|q| {
            let p = pick(q);
            Circle::new((p[0], p[1], p[2]), 1, BLUE.mix(0.35).filled())
        }))?;
    }
    let grey = RGBColor(60, 60, 60).mix(0.5);
    chart.draw_series(g.edges().iter().map(|&[u, v]| {
        let p = pick(g.weight(u as usize));
        let q = pick(g.weight(v as usize));
        PathElement::new(vec![(p[0], p[1], p[2]), (q[0], q[1], q[2])], grey)
    }))?;
    chart.draw_series((0..g.n_neurons()).map(|i| {
        let p = pick(g.weight(i));
        Circle::new((p[0], p[1], p[2]), 2, RED.filled())
    }))?;
    root.present()?;
    println!("wrote {}", a.out.display());
    Ok(())
}

/// Draws the tool's Cartesian path for one planned query, with table and barrier.
pub fn path(a: PathArgs) -> anyhow::Result<()> {
    let ck = Checkpoint::load(&a.model_file, None)?;
    let data = read_csv(&a.data, None).with_context(|| format!("reading {}", a.data.display()))?;
    ck.check_data(&data)?;
    let g = ck.model.model().graph();
    let g = if a.unreduced {
        g
    } else {
        reduce(&g, DEFAULT_THRESHOLD).0
    };
    let ig = IndexedGraph::new(g);
    let queries = Query::from_trajectories(&data, a.query + 1, 7);
    let q = queries.last().context("the data set has no trajectories")?;
    let mut wf = Wavefront::new(ig.graph.n_neurons());
    let mut out = Vec::new();
    let info = wf.plan(&ig, &q.start, &q.goal, &[], &mut out)?;
    let robot = sonnplan::robot::Robot::ur3();
    let scene = sonnplan::scene::Scene::table_and_barrier();
    let obstacles: Vec<sonnplan_ipc::Obstacle> = a
        .obstacles
        .iter()
        .map(|s| sonnplan::scene::obstacle_spec::parse_obstacle(s))
        .collect::<Result<_, _>>()?;
    let clearance = (!obstacles.is_empty()).then(|| {
        let mut joints = vec![q.start.clone()];
        joints.extend(out.iter().map(|&i| ig.graph.weight(i as usize).to_vec()));
        joints.push(q.goal.clone());
        sonnplan::scene::recheck::path_clearance(&robot, &obstacles, None, &joints, 0.002)
    });
    let tool = |w: &[f64]| {
        let t = robot.tool_pose(w).translation.vector;
        [t.x, t.y, t.z]
    };
    // Start, neurons, goal: the rows the service answers with.
    let dof = ig.graph.dof();
    let mut rows = vec![[0f32; MAX_DOF]; MAX_WAYPOINTS];
    let n_raw = out.len() + 2;
    if n_raw > MAX_WAYPOINTS || dof != robot.dof() {
        bail!("the path has {n_raw} rows of dof {dof}; this picture needs at most {MAX_WAYPOINTS} rows of the UR3's 6 joints");
    }
    let put = |r: &mut [f32; MAX_DOF], q: &[f64]| {
        for (d, s) in r.iter_mut().zip(q) {
            *d = *s as f32;
        }
    };
    put(&mut rows[0], &q.start);
    for (k, &i) in out.iter().enumerate() {
        put(&mut rows[k + 1], ig.graph.weight(i as usize));
    }
    put(&mut rows[n_raw - 1], &q.goal);
    let raw = rows[..n_raw].to_vec();
    let smoothed = if a.smooth {
        let far = std::time::Instant::now() + std::time::Duration::from_secs(60);
        let mut check = SceneCheck::new(robot.clone(), scene.clone());
        let sm = smooth(&mut rows, n_raw, dof, far, &mut check);
        Some(rows[..sm.n].to_vec())
    } else {
        None
    };
    // Straight joint-space segments are curves for the tool: sample them.
    let curve = |rows: &[[f32; MAX_DOF]]| -> Vec<[f64; 3]> {
        let mut pts = vec![];
        for w in rows.windows(2) {
            for k in 0..20 {
                let t = k as f64 / 20.0;
                let qq: Vec<f64> = (0..dof)
                    .map(|j| w[0][j] as f64 + t * (w[1][j] as f64 - w[0][j] as f64))
                    .collect();
                pts.push(tool(&qq));
            }
        }
        let last: Vec<f64> = rows[rows.len() - 1][..dof]
            .iter()
            .map(|&v| v as f64)
            .collect();
        pts.push(tool(&last));
        pts
    };
    let path = curve(&raw);
    let smooth_path = smoothed.as_deref().map(curve);
    // Scene extent: the obstacles' boxes and the path.
    let mut pts = path.clone();
    pts.extend(smooth_path.iter().flatten());
    for o in scene.obstacles() {
        let (lo, hi) = o.aabb();
        pts.push(lo);
        pts.push(hi);
    }
    let outlines: Vec<Vec<[f64; 3]>> = obstacles.iter().flat_map(obstacle_outline).collect();
    pts.extend(outlines.iter().flatten().copied());
    let mut b = bounds(pts.into_iter());
    // The table is large: clip the view to the arm's reach.
    for r in b.iter_mut().take(2) {
        r.0 = r.0.max(-0.6);
        r.1 = r.1.min(0.6);
    }
    b[2].1 = b[2].1.min(0.8);
    let root = BitMapBackend::new(&a.out, (1400, 1200)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "tool path, query {}: {} neurons, {} hops{}{}",
        a.query,
        out.len(),
        info.hops,
        if a.unreduced {
            " (unreduced graph)"
        } else {
            " (reduced graph)"
        },
        match &clearance {
            Some(c) if c.distance > 0.0 => {
                format!(
                    "; arm clears the request obstacles by {:.0} mm",
                    c.distance * 1e3
                )
            }
            Some(c) => format!("; {} touches {}", c.link, c.obstacle),
            None => String::new(),
        }
    );
    let camera = Camera {
        pitch: 0.4,
        yaw: 0.7,
        scale: 0.85,
    };
    let mut chart = chart3d(&root, title, 28, 20, [b[0], b[2], b[1]], camera)?;
    chart
        .configure_axes()
        .x_formatter(&|v| format!("x {v:.2}"))
        .y_formatter(&|v| format!("z {v:.2}"))
        .z_formatter(&|v| format!("y {v:.2}"))
        .draw()?;
    let clamp = |p: [f64; 3]| {
        [
            p[0].clamp(b[0].0, b[0].1),
            p[1].clamp(b[1].0, b[1].1),
            p[2].clamp(b[2].0, b[2].1),
        ]
    };
    for (k, o) in scene.obstacles().iter().enumerate() {
        let (lo, hi) = o.aabb();
        let (lo, hi) = (clamp(lo), clamp(hi));
        let c = [
            (lo[0], lo[1]),
            (hi[0], lo[1]),
            (hi[0], hi[1]),
            (lo[0], hi[1]),
        ];
        let color = if k == 0 {
            RGBColor(150, 110, 60)
        } else {
            RGBColor(90, 90, 90)
        };
        for z in [lo[2], hi[2]] {
            let ring: Vec<(f64, f64, f64)> = c
                .iter()
                .chain(std::iter::once(&c[0]))
                .map(|&(x, y)| (x, z, y))
                .collect();
            chart.draw_series(std::iter::once(PathElement::new(
                ring,
                color.stroke_width(2),
            )))?;
        }
        for &(x, y) in &c {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, lo[2], y), (x, hi[2], y)],
                color.stroke_width(2),
            )))?;
        }
    }
    // Request obstacles in orange.
    for l in &outlines {
        let line: Vec<(f64, f64, f64)> = l
            .iter()
            .map(|&p| clamp(p))
            .map(|p| (p[0], p[2], p[1]))
            .collect();
        chart.draw_series(std::iter::once(PathElement::new(
            line,
            RGBColor(230, 120, 20).stroke_width(2),
        )))?;
    }
    let xyz: Vec<(f64, f64, f64)> = path.iter().map(|p| (p[0], p[2], p[1])).collect();
    chart
        .draw_series(std::iter::once(PathElement::new(
            xyz.clone(),
            RED.stroke_width(3),
        )))?
        .label(format!(
            "raw: {} rows, {:.2} rad",
            raw.len(),
            path_length(&raw, dof)
        ))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(3)));
    let corner = |r: &[f32; MAX_DOF]| {
        let t = tool(&r[..dof].iter().map(|&v| v as f64).collect::<Vec<_>>());
        (t[0], t[2], t[1])
    };
    chart.draw_series(raw.iter().map(|r| Circle::new(corner(r), 3, RED.filled())))?;
    if let (Some(sp), Some(sm)) = (&smooth_path, &smoothed) {
        let blue = RGBColor(30, 80, 220);
        chart
            .draw_series(std::iter::once(PathElement::new(
                sp.iter().map(|p| (p[0], p[2], p[1])).collect::<Vec<_>>(),
                blue.stroke_width(3),
            )))?
            .label(format!(
                "smoothed: {} rows, {:.2} rad",
                sm.len(),
                path_length(sm, dof)
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], blue.stroke_width(3))
            });
        chart.draw_series(sm.iter().map(|r| Circle::new(corner(r), 4, blue.filled())))?;
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 18))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.3))
        .draw()?;
    let s = tool(&q.start);
    let e = tool(&q.goal);
    chart.draw_series([
        Circle::new((s[0], s[2], s[1]), 7, GREEN.filled()),
        Circle::new((e[0], e[2], e[1]), 7, BLUE.filled()),
    ])?;
    root.present()?;
    println!(
        "wrote {} ({} neurons; start green, goal blue{})",
        a.out.display(),
        out.len(),
        match &smoothed {
            Some(sm) => format!(
                "; raw {:.3} rad, smoothed {:.3} rad in {} rows",
                path_length(&raw, dof),
                path_length(sm, dof),
                sm.len()
            ),
            None => String::new(),
        }
    );
    if let Some(tp) = &a.timing {
        let limits = Limits::from_robot(&robot)?;
        // The served timing: blends checked against the same scene.
        let mut timed = vec![[0f32; MAX_DOF]; MAX_WAYPOINTS];
        let given = smoothed.as_deref().unwrap_or(&raw);
        timed[..given.len()].copy_from_slice(given);
        let (mut times, mut blends) = (vec![0f32; MAX_WAYPOINTS], vec![0f32; MAX_WAYPOINTS]);
        let far = std::time::Instant::now() + std::time::Duration::from_secs(60);
        let mut check = SceneCheck::new(robot.clone(), scene.clone());
        let t = time_path(
            &mut timed,
            given.len(),
            &limits,
            &mut times,
            &mut blends,
            far,
            &mut check,
        )
        .context("the path has too many rows to be timed")?;
        let d = t.duration;
        let tr = Trajectory::new(&timed[..t.n], &times, &blends, dof)?;
        let what = if smoothed.is_some() {
            "smoothed"
        } else {
            "raw"
        };
        sonnplan::plot::trajectory::plot_timing(
            tp,
            &tr,
            &limits,
            robot.joint_names(),
            &format!("{what} path, {d:.2} s"),
        )?;
        println!("wrote {} ({what} path timed: {d:.3} s)", tp.display());
    }
    Ok(())
}
