//! `sonnplan study` end to end through the binary, its agreement with `eval`, the shared
//! `metrics::evaluate` against numbers the pre-refactor `eval` printed, and bad arguments.

use crate::support;
use std::path::Path;

use serde_json::Value;

pub(crate) fn close(a: &Value, b: &Value, what: &str) {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => assert!(
            (x - y).abs() <= 1e-12 * x.abs().max(1.0),
            "{what}: {x} vs {y}"
        ),
        _ => assert_eq!(a, b, "{what}"),
    }
}

pub(crate) const FIXTURE: &str = "tests/data/study-8traj.csv";

#[test]
fn study_rows_agree_with_eval_on_their_checkpoints() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let out_s = out.to_str().unwrap();
    // Named out of order: the table keeps the paper's order.
    let (ok, stdout, err) = support::output(&[
        "study",
        "--data",
        FIXTURE,
        "--table",
        "models",
        "--models",
        "sgng,gng,mgng",
        "--seeds",
        "1",
        "--runs",
        "1",
        "--queries",
        "12",
        "--max-snap",
        "100",
        "--out",
        out_s,
        "--jobs",
        "2",
    ]);
    assert!(ok, "{stdout}{err}");
    // One progress line per row start and end.
    assert_eq!(err.matches(" done: #N ").count(), 3, "{err}");
    let rep: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let rows = rep["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["model"].as_str().unwrap()).collect();
    assert_eq!(names, ["gng", "mgng", "sgng"]);
    assert_eq!(rep["runs_override"], 1);
    assert_eq!(rep["data"][0][0], "given");
    assert_eq!(rep["data"][0][1]["samples"], 391);
    for r in rows {
        let ck = out.join(r["checkpoint"].as_str().unwrap());
        let (ok, o, e) = support::output(&[
            "eval",
            "--model-file",
            ck.to_str().unwrap(),
            "--data",
            FIXTURE,
            "--queries",
            "12",
            "--max-snap",
            "100",
            "--json",
        ]);
        assert!(ok, "{e}");
        let ev: Value = serde_json::from_str(o.trim()).unwrap();
        let st = &r["evaluation"];
        for k in [
            "neurons",
            "edges",
            "edges_reduced",
            "qe",
            "te",
            "cm",
            "cm_reduced",
            "components",
            "unreachable_pairs",
            "reduction",
        ] {
            close(&st[k], &ev[k], &format!("{}: {k}", r["model"]));
        }
        for k in [
            "success_rate",
            "resolution_median",
            "length_median",
            "failures",
        ] {
            close(&st["paths"][k], &ev["paths"][k], &format!("paths.{k}"));
        }
        assert_eq!(r["deleted_neurons"], ev["deleted_neurons"]);
        assert_eq!(r["steps"], ev["steps"]);
        // The per-row JSON is the same row.
        let stem = r["checkpoint"].as_str().unwrap().trim_end_matches(".ckpt");
        let one: Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("{stem}.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(one["evaluation"]["edges"], st["edges"]);
    }
    // The paper's numbers sit beside ours, cited by row.
    let md = std::fs::read_to_string(out.join("study.md")).unwrap();
    assert_eq!(md, stdout.trim_end_matches('\n').to_string() + "\n");
    for paper in ["24303 / 13.90", "54571 / 7.25", "22884 / 12.29", "0.0501"] {
        assert!(md.contains(paper), "missing paper value {paper}:\n{md}");
    }
    assert!(md.contains("#R overridden to 1"), "{md}");
    let png = std::fs::read(out.join("study.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn gng_parameter_table_has_the_seven_tests() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g");
    let (ok, o, err) = support::output(&[
        "study",
        "--data",
        FIXTURE,
        "--table",
        "gng-params",
        "--queries",
        "5",
        "--seeds",
        "1",
        "--no-cm",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let rep: Value = serde_json::from_str(o.trim()).unwrap();
    let ids: Vec<&str> = rep["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["1.1", "1.4", "1.6", "9.1", "9.2", "9.3", "9.4"]);
    for r in rep["rows"].as_array().unwrap() {
        // Each row trains with its own preset: R·N·4^int steps, the paper's row beside it.
        let (runs, int) = (
            r["train"]["runs"].as_u64().unwrap(),
            r["train"]["interpolate"].as_u64().unwrap(),
        );
        assert_eq!(r["samples_per_run"].as_u64().unwrap() > 391, int > 0);
        assert_eq!(
            r["steps"].as_u64().unwrap(),
            runs * r["samples_per_run"].as_u64().unwrap()
        );
        assert_eq!(r["paper"]["row"], r["id"]);
        assert!(r["evaluation"]["cm"].is_null(), "--no-cm");
    }
    assert_eq!(rep["rows"][6]["paper"]["edges"], 24303);
    assert_eq!(rep["rows"][3]["train"]["interpolate"], 2);
    assert_eq!(rep["rows"][4]["train"]["runs"], 4);
}

#[test]
fn bad_arguments_say_what_to_do() {
    let cases: [(&[&str], &str); 5] = [
        (
            &["--models", "gng,foo"],
            "unknown model 'foo' in --models: choose from som, ng",
        ),
        (&["--models", "gng,gng"], "given twice"),
        (&["--models", ","], "--models is empty"),
        (
            &["--table", "gng-params", "--models", "gng"],
            "use --table models",
        ),
        (
            &["--table", "everything"],
            "choose gng-params, models, readings or all",
        ),
    ];
    for (args, want) in cases {
        let mut a = vec![
            "study",
            "--data",
            FIXTURE,
            "--out",
            "/nonexistent/never-written",
        ];
        a.extend_from_slice(args);
        let (ok, _, err) = support::output(&a);
        assert!(!ok, "{args:?} should fail");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert!(!Path::new("/nonexistent/never-written").exists());
}

#[test]
fn evaluate_equals_the_pre_refactor_eval_numbers() {
    // tests/data/study-8traj-eval-old.json: `sonnplan eval --queries 30 --json` of the
    // build before the evaluation moved into the library, on GNG test 1.4 trained on the
    // fixture (timings removed).
    use sonnplan::sonn::checkpoint::AnyModel;
    use sonnplan::sonn::preset::Preset;
    use sonnplan::sonn::trainer::{train, TrainOptions};
    use sonnplan::sonn::Init;
    let data = sonnplan::data::read_csv(Path::new(FIXTURE), None).unwrap();
    let preset = Preset::load(Path::new("configs/presets/gng-1.4.toml")).unwrap();
    let init = Init {
        data: &data,
        total_steps: data.n_samples() as u64,
        seed: preset.train.seed,
    };
    let mut m = AnyModel::build(preset.model.kind, &preset.params, &init).unwrap();
    train(m.model_mut(), &data, 1, &TrainOptions::default()).unwrap();
    let opts = sonnplan::metrics::EvalOptions {
        queries: 30,
        ..Default::default()
    };
    let e = sonnplan::metrics::evaluate(&m.model().graph(), &data, &opts);
    let got = serde_json::to_value(&e).unwrap();
    let old: Value = serde_json::from_str(
        &std::fs::read_to_string("tests/data/study-8traj-eval-old.json").unwrap(),
    )
    .unwrap();
    let mut compared = 0;
    for (k, v) in old.as_object().unwrap() {
        // The path measures are now planned by the service's planner (its snap
        // distance and search), no longer by the spec wavefront the old output used.
        if matches!(k.as_str(), "paths" | "paths_unreduced" | "bidirectional") {
            continue;
        }
        let Some(g) = got.get(k) else { continue };
        match v {
            Value::Object(o) => {
                for (kk, vv) in o {
                    close(&g[kk], vv, &format!("{k}.{kk}"));
                    compared += 1;
                }
            }
            _ => {
                close(g, v, k);
                compared += 1;
            }
        }
    }
    // Every graph measure of the old output but the path measures was compared
    // (9 top-level, reduction 5), not just a lucky subset.
    assert_eq!(compared, 14);
}

#[test]
fn plan_keeps_the_paper_order_and_skips_unbuilt_models_with_a_note() {
    use sonnplan::sonn::ModelKind;
    use sonnplan::study::{plan, TableChoice, TableId};
    let p = plan(TableChoice::All, None).unwrap();
    let gng: Vec<&str> = p
        .rows
        .iter()
        .filter(|r| r.table == TableId::GngParams)
        .map(|r| r.id.as_str())
        .collect();
    assert_eq!(gng, sonnplan::study::GNG_PARAM_TESTS);
    // Every kind is either a row (in ModelKind::ALL order) or skipped with the reason.
    let mut seen: Vec<ModelKind> = p
        .rows
        .iter()
        .filter(|r| r.table == TableId::Models)
        .map(|r| r.kind)
        .chain(p.skipped.iter().map(|s| s.model))
        .collect();
    seen.sort_by_key(|k| ModelKind::ALL.iter().position(|x| x == k));
    assert_eq!(seen, ModelKind::ALL);
    for s in &p.skipped {
        assert!(s.reason.contains("not available in this build"), "{s:?}");
    }
    // The paper's rows are attached where the paper has them.
    let paper = |k: ModelKind| {
        p.rows
            .iter()
            .find(|r| r.table == TableId::Models && r.kind == k)
            .map(|r| r.paper.is_some())
    };
    assert_eq!(paper(ModelKind::Gng), Some(true));
    assert_eq!(paper(ModelKind::Sgng), Some(true));
    assert!(matches!(paper(ModelKind::Som), None | Some(false)));
    // A selection keeps the paper's order.
    let sel = plan(
        TableChoice::Models,
        Some(&[ModelKind::Sgng, ModelKind::Gng]),
    )
    .unwrap();
    let ids: Vec<&str> = sel.rows.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids, ["gng", "sgng"]);
}
