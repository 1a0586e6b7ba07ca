//! `study --shard i/n` and `study merge`: two shards of a tiny study merge into what one
//! run of it reports (every row, in the same order, with the same numbers and verdicts),
//! and incomplete or mixed shard sets are refused with what to do; a stopped run
//! resumes from the rows it wrote (`--resume`).

use serde_json::Value;

use crate::study::close;
use crate::support;

const TINY: [&str; 15] = [
    "study",
    "--data",
    crate::study::FIXTURE,
    "--table",
    "models",
    "--models",
    "gng,mgng",
    "--seeds",
    "2",
    "--runs",
    "1",
    "--queries",
    "12",
    "--max-snap",
    "100",
];

fn run(extra: &[&str]) -> String {
    let mut a = TINY.to_vec();
    a.extend_from_slice(extra);
    let (ok, out, err) = support::output(&a);
    assert!(ok, "{extra:?}: {out}{err}");
    err
}

fn merge(dirs: &[&str], out: &str) -> (bool, String) {
    let mut a = vec!["study", "merge"];
    a.extend_from_slice(dirs);
    a.extend_from_slice(&["--out", out]);
    let (ok, _, err) = support::output(&a);
    (ok, err)
}

/// `a` and `b` agree everywhere but in timings (which no two runs share).
fn same(a: &Value, b: &Value, at: &str) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys = |m: &serde_json::Map<String, Value>| {
                let mut k: Vec<String> = m
                    .keys()
                    .filter(|k| !k.contains("seconds") && !k.contains("_us"))
                    .cloned()
                    .collect();
                k.sort();
                k
            };
            assert_eq!(keys(x), keys(y), "{at}");
            for k in keys(x) {
                same(&x[&k], &y[&k], &format!("{at}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                same(p, q, &format!("{at}[{i}]"));
            }
        }
        _ => close(a, b, at),
    }
}

fn section<'a>(md: &'a str, from: &str) -> &'a str {
    let s = &md[md.find(from).unwrap_or_else(|| panic!("no {from}:\n{md}"))..];
    &s[..s.find("\n\n").unwrap_or(s.len())]
}

#[test]
fn two_shards_merge_into_one_run_and_bad_sets_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let (one, a, b, m, other) = (p("one"), p("a"), p("b"), p("m"), p("other"));
    run(&["--out", &one]);
    let e1 = run(&["--shard", "1/2", "--out", &a]);
    let e2 = run(&["--shard", "2/2", "--out", &b]);
    // Four trainings (2 rows x 2 seeds) and the sampling baseline, split between the
    // shards; neither writes a report.
    let items = |e: &str, which: &str| -> usize {
        let at = e.find(which).unwrap_or_else(|| panic!("{e}")) + which.len();
        let n = e[at..].split(" of 5 grid items").next().unwrap();
        n.trim().parse().unwrap_or_else(|_| panic!("{e}"))
    };
    let (n1, n2) = (items(&e1, "shard 1/2: "), items(&e2, "shard 2/2: "));
    assert!(n1 > 0 && n2 > 0 && n1 + n2 == 5, "{n1} + {n2}");
    assert!(!std::path::Path::new(&a).join("study.md").exists());
    // Given in either order.
    let (ok, err) = merge(&[&b, &a], &m);
    assert!(ok, "{err}");
    let read = |d: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(format!("{d}/study.json")).unwrap()).unwrap()
    };
    let (r1, rm) = (read(&one), read(&m));
    let reps = |r: &Value| -> Vec<(String, Value)> {
        r["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| {
                (
                    x["id"].as_str().unwrap().to_string(),
                    x["replicate"].clone(),
                )
            })
            .collect()
    };
    assert_eq!(reps(&r1), reps(&rm));
    assert_eq!(reps(&rm).len(), 4);
    same(&r1["rows"], &rm["rows"], "rows");
    for k in [
        "data",
        "data_seeds",
        "seeds",
        "eval",
        "runs_override",
        "skipped",
    ] {
        same(&r1[k], &rm[k], k);
    }
    assert_eq!(rm["shards"].as_array().unwrap().len(), 2);
    // The sampling baseline: every query tried, RRT-Connect's steps within its step.
    let paths = rm["sampling"][0]["paths"].as_array().unwrap();
    assert_eq!(paths.len(), 12);
    assert!(paths.iter().any(|p| !p.is_null()), "{paths:?}");
    for p in paths.iter().filter(|p| !p.is_null()) {
        assert!(p["max_step"].as_f64().unwrap() <= 0.35 + 1e-6, "{p}");
    }
    same(&r1["sampling"], &rm["sampling"], "sampling");
    let (md1, mdm) = (
        std::fs::read_to_string(format!("{one}/study.md")).unwrap(),
        std::fs::read_to_string(format!("{m}/study.md")).unwrap(),
    );
    for s in [
        "### The four verdicts",
        "## Parameter study",
        "## SONN comparison",
    ] {
        if md1.contains(s) {
            assert_eq!(section(&md1, s), section(&mdm, s), "{s}");
        }
    }
    assert!(mdm.contains("Run as 2 shards"), "{mdm}");
    assert!(mdm.contains("| `given` | RRT-Connect | "), "{mdm}");
    assert!(mdm.contains("| `given` | MGNG | "), "{mdm}");
    assert!(mdm.contains("* shard 2/2: `"), "{mdm}");

    // Refusals, each naming what to do.
    let refused = |dirs: &[&str], want: &str| {
        let (ok, err) = merge(dirs, &p("never"));
        assert!(!ok, "{dirs:?} merged");
        assert!(err.contains(want), "{dirs:?}: {err}");
    };
    refused(&[&a], "shards 2 of 2 are missing: run them");
    refused(&[&a, &a], "shard 1/2 is given twice");
    refused(&[&a, &one], "shard.cbor");
    run(&["--shard", "2/2", "--query-seed", "8", "--out", &other]);
    refused(&[&a, &other], "query-seed is '8' there, '7' in");
    run(&["--shard", "2/3", "--out", &other]);
    refused(&[&a, &other], "is shard 2/3 but");
    // A truncated file (a shard killed while writing would leave none: it writes by rename).
    let f = format!("{b}/shard.cbor");
    let bytes = std::fs::read(&f).unwrap();
    std::fs::write(&f, &bytes[..bytes.len() / 2]).unwrap();
    refused(&[&a, &b], "is not a study shard file");
    assert!(!std::path::Path::new(&p("never")).exists());
}

#[test]
fn a_stopped_run_resumes_from_its_rows_and_trains_what_it_lacks() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r").to_str().unwrap().to_string();
    let read = || -> Value {
        serde_json::from_str(&std::fs::read_to_string(format!("{out}/study.json")).unwrap())
            .unwrap()
    };
    run(&["--out", &out]);
    let first = read();
    // The run stopped while it trained a row: that row's result is not there.
    let ckpt = first["rows"][1]["checkpoint"].as_str().unwrap();
    let stem = ckpt.strip_suffix(".ckpt").unwrap();
    std::fs::remove_file(format!("{out}/{stem}.row.cbor")).unwrap();
    let err = run(&["--resume", "--out", &out]);
    assert!(err.contains("resumed: 3 of 4 rows read back"), "{err}");
    assert!(
        err.contains(") read back: #N") && err.contains(") done: #N"),
        "{err}"
    );
    same(&first["rows"], &read()["rows"], "rows");
    // Other settings: every row trained again.
    let err = run(&["--resume", "--query-seed", "8", "--out", &out]);
    assert!(err.contains("resumed: 0 of 4 rows read back"), "{err}");
}

#[test]
fn scheduler_scripts_parse_and_run_shards_then_the_merge() {
    // Neither Slurm nor GNU parallel is installed here: the scripts are checked for
    // syntax, and for running each shard and then the merge.
    for s in ["scripts/study-slurm.sh", "scripts/study-parallel.sh"] {
        let o = std::process::Command::new("bash")
            .args(["-n", s])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{s}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let text = std::fs::read_to_string(format!("{}/{s}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let (shard, merge) = (
            text.find("study --shard").expect("runs shards"),
            text.find("study merge").expect("merges"),
        );
        assert!(shard < merge, "{s}: the merge comes after the shards");
    }
}
