//! The file with the real robot, the real planner and the real command line:
//! UR3 sweep bounds, identical wavefront plans on the mapped and in-memory
//! graphs, and `sonnplan export | inspect | verify` on a trained checkpoint.

use crate::support;
use std::process::Command;

use crate::support::graph_file::{queries, synth_graph};
use sonnplan::graph::file::{GraphFile, GraphMeta, ReadOptions};
use sonnplan::graph::Graph;
use sonnplan::plan::export::{point_segment_distance, write_graph, WriteOptions};
use sonnplan::plan::wavefront::Wavefront;
use sonnplan::plan::IndexedGraph;
use sonnplan::robot::Robot;

fn meta() -> GraphMeta {
    GraphMeta {
        model_kind: "gng".into(),
        ..GraphMeta::default()
    }
}

/// The f64 graph rounded to f32, as the file stores it (so both graphs have the same geometry).
fn as_f32(g: &Graph) -> Graph {
    let w = g.weights().iter().map(|&v| v as f32 as f64).collect();
    Graph::new(g.dof(), w, g.edges().to_vec()).unwrap()
}

#[test]
fn ur3_sweeps_contain_every_tool_capsule_point() {
    let robot = Robot::ur3();
    // Random configurations and long edges (up to ~1.5 rad per joint), where the
    // tool path bends well away from the straight capsule axis.
    let mut rng = support::graph_file::Lcg(8);
    let w: Vec<f64> = (0..40 * 6).map(|_| (rng.next_f64() - 0.5) * 1.5).collect();
    let edges: Vec<[u32; 2]> = (0..39u32).map(|i| [i, i + 1]).collect();
    let g = Graph::new(6, w, edges).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ur3.sonn");
    write_graph(&p, &g, &meta(), &robot, &WriteOptions::default()).unwrap();
    let f = GraphFile::open_with(
        &p,
        ReadOptions {
            expect_dof: Some(6),
        },
    )
    .unwrap();
    let mut worst = 0.0f64;
    for (e, &[a, b]) in f.edges().iter().enumerate() {
        let s = f.edge_sweep(e);
        let (pa, pb) = (s.a.map(|v| v as f64), s.b.map(|v| v as f64));
        let (qa, qb) = (g.weight(a as usize), g.weight(b as usize));
        for k in 0..=100 {
            let t = k as f64 / 100.0;
            let q: Vec<f64> = qa.iter().zip(qb).map(|(x, y)| x + t * (y - x)).collect();
            let tool = robot.capsules(&q).pop().unwrap();
            // Farthest capsule surface point from the axis [pa, pb]: an end point + radius.
            for end in [tool.a, tool.b] {
                let need = point_segment_distance(end, pa, pb) + tool.radius;
                worst = worst.max(need / s.radius as f64);
                assert!(
                    need <= s.radius as f64,
                    "edge {e} t {t}: needs {need}, bound {}",
                    s.radius
                );
            }
        }
    }
    assert!(
        worst > 0.3,
        "bounds are implausibly loose (worst use {worst})"
    );
}

#[test]
fn wavefront_plans_are_identical_on_file_and_memory() {
    let g = as_f32(&synth_graph(500, 2, 21));
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.sonn");
    write_graph(
        &p,
        &g,
        &meta(),
        &support::graph_file::TestArm,
        &WriteOptions::default(),
    )
    .unwrap();
    let f = GraphFile::open(&p).unwrap();
    let mem = IndexedGraph::new(g.clone());
    let mut wf = Wavefront::new(g.n_neurons()).with_max_snap(f64::INFINITY);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let qs = queries(200, 5);
    let mut found = 0;
    for pair in qs.chunks_exact(2) {
        let ra = wf.plan(&mem, &pair[0], &pair[1], &[], &mut a);
        let rb = wf.plan(&f.view(), &pair[0], &pair[1], &[], &mut b);
        assert_eq!(ra, rb);
        assert_eq!(a, b);
        found += ra.is_ok() as usize;
    }
    assert!(found > 10, "too few plans succeeded ({found}) to compare");
}

#[test]
fn cli_export_inspect_verify() {
    use sonnplan::sonn::checkpoint::AnyModel;
    use sonnplan::sonn::preset::Preset;
    use sonnplan::sonn::trainer::{train, TrainOptions};
    use sonnplan::sonn::Init;

    let data = support::synthetic(20, 30, 3);
    let preset = Preset::load(std::path::Path::new("configs/presets/gng-9.4.toml")).unwrap();
    let init = Init {
        data: &data,
        total_steps: 0,
        seed: 1,
    };
    let mut model = AnyModel::build(preset.model.kind, &preset.params, &init).unwrap();
    let opts = TrainOptions {
        stop_at: None,
        progress: false,
    };
    train(model.model_mut(), &data, 1, &opts).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("m.ckpt");
    support::checkpoint(&data, model).save(&ckpt).unwrap();

    let bin = env!("CARGO_BIN_EXE_sonnplan");
    let out = dir.path().join("g.sonn");
    let o = Command::new(bin)
        .args(["export", "--model-file"])
        .arg(&ckpt)
        .arg("--out")
        .arg(&out)
        .args(["--reduce", "--version", "42"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "export failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("graph version 42"));

    let o = Command::new(bin)
        .arg("verify")
        .arg(&out)
        .args(["--dof", "6"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "verify failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );

    let o = Command::new(bin)
        .arg("inspect")
        .arg(&out)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success());
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["graph_version"], 42);
    assert_eq!(j["model_kind"], "gng");
    assert_eq!(j["reduced"], true);
    assert_eq!(j["dof"], 6);
    // Provenance: the service refuses a graph whose meta names another robot.
    assert_eq!(j["meta"]["robot"], sonnplan::robot::Robot::ur3().name());
    assert_eq!(j["meta"]["model"], "gng");
    assert!(j["meta"]["params"].is_object(), "{}", j["meta"]);
    let f = GraphFile::open(&out).unwrap();
    assert_eq!(j["n_neurons"], f.n_neurons() as u64);

    // A corrupted copy: verify exits non-zero and names the defect.
    let bad = dir.path().join("bad.sonn");
    let mut bytes = std::fs::read(&out).unwrap();
    let last = bytes.len() - 100;
    bytes[last] ^= 0xff;
    std::fs::write(&bad, &bytes).unwrap();
    let o = Command::new(bin).arg("verify").arg(&bad).output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("payload checksum mismatch"), "{err}");
    // Wrong robot.
    let o = Command::new(bin)
        .arg("verify")
        .arg(&out)
        .args(["--dof", "7"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("joints per neuron"));
}
