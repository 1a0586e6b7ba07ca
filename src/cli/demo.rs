//! `sonnplan demo`: the whole pipeline on embedded defaults, as a walk through
//! the same commands a user would type.
//!
//! Each step runs this very binary with the arguments it prints, so the demo
//! shows (and tests) the real commands rather than a private shortcut: generate
//! → check → train (GNG, the paper's test 9.4) → eval → export (reduced) →
//! serve (a separate process) → bench over iceoryx2 → pictures.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};

/// Arguments of `sonnplan demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Folder for everything the demo writes (data, checkpoint, graph, pictures).
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// A small, quick run (200 trajectories, one training run) instead of the paper's scale.
    #[arg(long)]
    pub quick: bool,
    /// Plan requests sent over IPC by the latency client.
    #[arg(long, default_value_t = 20_000)]
    pub requests: u64,
    /// Service wait mode for the demo service: busy, event or spin.
    #[arg(long, default_value = "spin")]
    pub mode: String,
}

/// Kills the demo's service when the demo ends, however it ends.
struct ServiceGuard(Child);

impl Drop for ServiceGuard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn exe() -> anyhow::Result<PathBuf> {
    std::env::current_exe().context("cannot find the sonnplan executable")
}

fn show(args: &[String]) -> String {
    format!("sonnplan {}", args.join(" "))
}

/// Runs one step in the foreground and fails with its command line if it fails.
fn step(n: &str, title: &str, args: &[String]) -> anyhow::Result<Duration> {
    println!("\n== {n}. {title}\n$ {}", show(args));
    let t0 = Instant::now();
    let status = Command::new(exe()?)
        .args(args)
        .status()
        .with_context(|| format!("cannot run `{}`", show(args)))?;
    if !status.success() {
        bail!("step {n} failed: `{}` exited with {status}", show(args));
    }
    Ok(t0.elapsed())
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

/// Runs `sonnplan demo`.
pub fn run(a: Args) -> anyhow::Result<()> {
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create the output folder {}", a.out.display()))?;
    let data = a.out.join("data.csv");
    let ckpt = a.out.join("gng.ckpt");
    let graph = a.out.join("graph.sonn");
    let began = Instant::now();
    println!(
        "sonnplan demo: the UR3 on a table with a barrier, trajectories like the paper's, a GNG \
         (test 9.4 parameters), connection reduction, a memory-mapped graph served over iceoryx2.\n\
         Everything is written to {}.",
        a.out.display()
    );

    let mut gen = strings(&["generate", "--out"]);
    gen.push(s(&data));
    if a.quick {
        gen.extend(strings(&["--trajectories", "200"]));
    }
    let mut times = vec![(
        "generate",
        step("1", "generate training trajectories", &gen)?,
    )];

    let check = vec!["check".into(), "--data".into(), s(&data)];
    times.push((
        "check",
        step(
            "2",
            "validate them and check every step for collisions",
            &check,
        )?,
    ));

    let mut train = strings(&["train", "--model", "gng", "--data"]);
    train.extend([s(&data), "--out".into(), s(&ckpt), "--reduce".into()]);
    if a.quick {
        train.extend(strings(&["--runs", "1"]));
    }
    times.push((
        "train",
        step("3", "train a GNG with the paper's parameters", &train)?,
    ));

    let eval = vec![
        "eval".into(),
        "--model-file".into(),
        s(&ckpt),
        "--data".into(),
        s(&data),
        "--queries".into(),
        "200".into(),
    ];
    times.push((
        "eval",
        step("4", "QE, C-measure, reduction and path figures", &eval)?,
    ));

    let export = vec![
        "export".into(),
        "--model-file".into(),
        s(&ckpt),
        "--out".into(),
        s(&graph),
        "--reduce".into(),
    ];
    times.push((
        "export",
        step("5", "export the reduced graph as a .sonn file", &export)?,
    ));

    let verify = vec!["verify".into(), s(&graph)];
    step("6", "validate the file as the service will", &verify)?;

    let pictures = [
        (
            vec![
                "plot".into(),
                "data".into(),
                "--data".into(),
                s(&data),
                "--out".into(),
                s(&a.out.join("data.png")),
            ],
            "data.png: training data in joint space and tool paths over table and barrier",
        ),
        (
            vec![
                "plot".into(),
                "network".into(),
                "--model-file".into(),
                s(&ckpt),
                "--data".into(),
                s(&data),
                "--out".into(),
                s(&a.out.join("network.png")),
            ],
            "network.png: the served (reduced) graph's neurons at their tool positions, coloured by degree",
        ),
    ];
    for (i, (args, what)) in pictures.iter().enumerate() {
        step(&(7 + i).to_string(), what, args)?;
    }
    let mut path_pngs = Vec::new();
    for q in 0..3 {
        let png = a.out.join(format!("path-{q}.png"));
        let args = vec![
            "plot".into(),
            "path".into(),
            "--model-file".into(),
            s(&ckpt),
            "--data".into(),
            s(&data),
            "--query".into(),
            q.to_string(),
            "--out".into(),
            s(&png),
        ];
        step(
            &format!("9{}", ["a", "b", "c"][q]),
            &format!("path-{q}.png: the tool's path for planned query {q}, with table and barrier"),
            &args,
        )?;
        path_pngs.push(png);
    }

    // A prefix of our own so that the demo never talks to (or disturbs) a
    // service the user already runs.
    let prefix = format!("sonnplan-demo-{}/", std::process::id());
    let serve = vec![
        "serve".into(),
        "--graph".into(),
        s(&graph),
        "--prefix".into(),
        prefix.clone(),
        "--mode".into(),
        a.mode.clone(),
    ];
    println!(
        "\n== 10. serve the graph (a separate process)\n$ {} &",
        show(&serve)
    );
    let child = Command::new(exe()?)
        .args(&serve)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .with_context(|| format!("cannot start `{}`", show(&serve)))?;
    let _service = ServiceGuard(child);
    wait_until_serving(&prefix)?;

    let bench = vec![
        "bench".into(),
        "--prefix".into(),
        prefix.clone(),
        "--requests".into(),
        a.requests.to_string(),
        "--data".into(),
        s(&data),
    ];
    times.push((
        "bench",
        step("11", "plan requests over iceoryx2 shared memory", &bench)?,
    ));
    println!(
        "   (round trip: from sending a request to reading its answer, across processes, µs; \
server compute: the planner's own time in the service. Lower is better. The demo's service \
runs in spin-then-block mode and the client waits on an event, so the round trip includes \
waking the service when it went to sleep; a busy-polling server on a nearly idle machine \
answers these cross-barrier pairs in about 7 µs (README, \"What we measured\"). On a \
loaded machine the tail is mostly the scheduler.)"
    );
    let status = vec!["status".into(), "--prefix".into(), prefix.clone()];
    step("12", "the service's counters", &status)?;

    // A start and goal of the training data (the first trajectory's ends,
    // on either side of the barrier): free, and the graph connects them.
    let (start, goal) = try_pair(&data)?;
    let plan = vec![
        "plan".into(),
        "--service".into(),
        "--prefix".into(),
        prefix.clone(),
        "--start".into(),
        start.clone(),
        "--goal".into(),
        goal.clone(),
        "--smooth".into(),
        "--timed".into(),
    ];
    step(
        "13",
        "one request over the service: smoothed and timed, as a controller asks",
        &plan,
    )?;
    let arm_png = a.out.join("arm.png");
    let arm_html = a.out.join("arm.html");
    let arm = vec![
        "plot".into(),
        "arm".into(),
        "--graph".into(),
        s(&graph),
        "--start".into(),
        start.clone(),
        "--goal".into(),
        goal.clone(),
        "--out".into(),
        s(&arm_png),
        "--html".into(),
        s(&arm_html),
    ];
    step(
        "14",
        "arm.png, arm.html: the arm along that trajectory, raw and smoothed, and animated",
        &arm,
    )?;

    println!("\n== done in {:.1} s", began.elapsed().as_secs_f64());
    for (what, t) in &times {
        println!("  {what:<9} {:>7.2} s", t.as_secs_f64());
    }
    println!(
        "  pictures: {}, {}, {}, {}; animation: {}",
        a.out.join("data.png").display(),
        a.out.join("network.png").display(),
        path_pngs
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        arm_png.display(),
        arm_html.display()
    );
    let g = s(&graph);
    println!(
        "\nTry next (the demo's service has stopped; these plan in this process):\n  \
sonnplan plan --graph {g} --start {start} --goal {goal}\n  \
sonnplan plan --graph {g} --start {start} --goal {goal} --smooth --timed\n  \
sonnplan plan --graph {g} --start {start} --goal {goal} --obstacle box:0.2,0.1,0.3,0.05,0.05,0.05\n\
or serve it: sonnplan serve --graph {g}   and ask with --service instead of --graph."
    );
    Ok(())
}

/// The first trajectory's first and last samples as `--start`/`--goal` texts
/// (rounded to 1e-3 rad: a tool move under a millimetre).
fn try_pair(data: &Path) -> anyhow::Result<(String, String)> {
    let d = sonnplan::data::read_csv(data, None)
        .with_context(|| format!("reading {}", data.display()))?;
    if d.n_trajectories() == 0 {
        bail!("{} has no trajectories", data.display());
    }
    let t = d.trajectory(0);
    let dof = d.dof();
    let text = |q: &[f64]| {
        q.iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    Ok((text(&t[..dof]), text(&t[t.len() - dof..])))
}

/// Polls `sonnplan status` until the service answers (bounded: 30 s).
fn wait_until_serving(prefix: &str) -> anyhow::Result<()> {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let ok = Command::new(exe()?)
            .args(["status", "--prefix", prefix, "--timeout-ms", "500"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        if ok {
            return Ok(());
        }
        if Instant::now() > deadline {
            bail!("the demo service did not answer within 30 s: run `sonnplan serve` by hand to see why");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}
