//! `publish` tells the truth: it chooses a version above the running
//! service's active one, exits 0 only when the service serves the announced
//! file (version, path and checksum), and the service decides its refusal
//! reasons in the documented order (a path error before any version error).

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use crate::support::*;
use sonnplan::client::publish::{describe, Announcer, Outcome, Placed};
use sonnplan_ipc::swap::MAX_GRAPH_VERSION;
use sonnplan_ipc::{ClientWait, RefusalCode};

const T: Duration = Duration::from_secs(20);

/// The command lines of docs/hot-swap.md's `publish-truth` block, each with
/// its comment (the expected outcome).
fn documented_lines() -> Vec<(String, String)> {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/hot-swap.md")).unwrap();
    let block = doc
        .split("<!-- publish-truth -->")
        .nth(1)
        .expect("docs/hot-swap.md has the publish-truth block");
    let body = block.split("```sh\n").nth(1).unwrap().split("```").next();
    body.unwrap()
        .lines()
        .filter(|l| l.starts_with("sonnplan "))
        .map(|l| {
            let (cmd, note) = l.split_once('#').unwrap_or((l, ""));
            (cmd.trim().to_string(), note.trim().to_string())
        })
        .collect()
}

/// A [`chain_graph`] written as version `v` at `dir/name`.
fn graph_file(dir: &Path, name: &str, extra: usize, v: u64) -> std::path::PathBuf {
    let p = write_version(dir, &chain_graph(100, extra), v);
    let to = dir.join(name);
    std::fs::rename(&p, &to).unwrap();
    to
}

#[test]
fn the_documented_publish_lines_tell_the_truth() {
    let s = setup();
    let cwd = s.dir.path();
    graph_file(cwd, "g.sonn", 0, 1);
    graph_file(cwd, "new.sonn", 4, 1);
    std::fs::create_dir(cwd.join("elsewhere")).unwrap();
    let prefix = unique_prefix("truth");
    let lines = documented_lines();
    assert_eq!(lines.len(), 4, "{lines:?}");
    let args = |cmd: &str| -> Vec<String> {
        cmd.trim_end_matches('&')
            .split_whitespace()
            .skip(1)
            .map(|w| {
                if w == "truth/" {
                    prefix.clone()
                } else {
                    w.into()
                }
            })
            .collect()
    };
    let (serve_line, _) = &lines[0];
    assert!(serve_line.ends_with('&'), "{serve_line}");
    let _srv = Proc(
        sonnplan()
            .args(args(serve_line))
            .current_dir(cwd)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let mut c = connect(&prefix, ClientWait::Event);
    let g = std::fs::canonicalize(cwd.join("g.sonn")).unwrap();
    let st = c.status(T).unwrap().swap;
    assert_eq!(
        (st.active_version, st.active_path()),
        (1, g.to_str().unwrap())
    );
    let graphs = std::fs::canonicalize(&s.graphs).unwrap();
    let mut outs = Vec::new();
    for (cmd, note) in &lines[1..] {
        let o = sonnplan()
            .args(args(cmd))
            .current_dir(cwd)
            .output()
            .unwrap();
        let (out, err) = (
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        );
        let fails = note.starts_with("exits 1");
        assert_eq!(o.status.success(), !fails, "{cmd}: {out}{err}");
        if fails {
            assert_eq!(o.status.code(), Some(1), "{cmd}");
        }
        outs.push(out + &err);
    }
    // Version 1 is the active number, but of another file: refused, not "served".
    assert!(outs[0].contains("REFUSED it (not_newer)"), "{}", outs[0]);
    assert!(!outs[0].contains("serves version"), "{}", outs[0]);
    // Chosen above the served version, confirmed by path.
    let v2 = graphs.join("graph-v000002.sonn");
    assert!(
        outs[1].contains(&format!(
            "the service serves version 2 from {}",
            v2.display()
        )),
        "{}",
        outs[1]
    );
    // Another directory: bad_path, though version 3 would be newer.
    assert!(outs[2].contains("REFUSED it (bad_path)"), "{}", outs[2]);
    assert!(
        outs[2].contains("not a file of the graph directory"),
        "{}",
        outs[2]
    );
    let st = c.status(T).unwrap().swap;
    assert_eq!(
        (st.active_version, st.active_path()),
        (2, v2.to_str().unwrap())
    );
    assert_eq!(st.refusals, 2);
}

#[test]
fn a_version_taken_by_another_file_is_not_reported_as_served() {
    // The start-up graph (version 5) lies in the graph directory; another
    // file announced under the same number by a publisher that skips the
    // checks (the path and checksum differ): refused, never "active".
    let s = setup();
    let v5 = write_version(&s.graphs, &chain_graph(100, 0), 5);
    let prefix = unique_prefix("samever");
    let _srv = serve_dir(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Event);
    let other = s.graphs.join("other.sonn");
    std::fs::rename(graph_file(s.dir.path(), "other.sonn", 3, 5), &other).unwrap();
    let placed = describe(&std::fs::canonicalize(&other).unwrap()).unwrap();
    assert_eq!(placed.version, 5);
    let mut ann = Announcer::new(&prefix, None).unwrap();
    let sent = ann.announce(&placed).unwrap();
    match ann.wait_outcome(&placed, sent, T) {
        Outcome::Refused { code, .. } => assert_eq!(code, RefusalCode::NotNewer.name()),
        o => panic!("{o:?}"),
    }
    let st = c.status(T).unwrap().swap;
    assert_eq!(st.active_version, 5);
    assert_eq!(
        st.active_path(),
        std::fs::canonicalize(&v5).unwrap().to_str().unwrap()
    );
    // The active file itself, announced again: that one is served.
    let (ok, j, err) = publish_json(&prefix, s.graphs.to_str().unwrap(), &v5, &[]);
    assert!(ok, "{j} {err}");
    assert_eq!(j["result"]["outcome"], "active", "{j}");
    assert_eq!(j["result"]["active_path"], st.active_path(), "{j}");
}

#[test]
fn a_service_without_a_graph_directory_refuses_with_bad_path_whatever_the_version() {
    let s = setup();
    let g = graph_file(s.dir.path(), "g.sonn", 0, 1);
    let prefix = unique_prefix("nodir");
    let _srv = serve_args(
        &prefix,
        "event",
        &[
            "--config".as_ref(),
            s.config.as_os_str(),
            "--graph".as_ref(),
            g.as_os_str(),
        ],
    );
    let mut c = connect(&prefix, ClientWait::Event);
    let gd = s.graphs.to_str().unwrap();
    let new = graph_file(s.dir.path(), "new.sonn", 2, 1);
    // Version 1 (the active number) and the next one: the same refusal.
    for extra in [&["--version", "1"][..], &[]] {
        let (ok, j, err) = publish_json(&prefix, gd, &new, extra);
        assert!(!ok, "{j}");
        assert_eq!(j["result"]["code"], RefusalCode::BadPath.name(), "{j}");
        assert!(
            j["result"]["reason"]
                .as_str()
                .unwrap()
                .contains("no graph directory"),
            "{j}"
        );
        assert!(err.contains("refused (bad_path)"), "{err}");
    }
    assert_eq!(c.status(T).unwrap().swap.active_version, 1);
}

#[test]
fn a_notice_from_outside_the_graph_directory_is_bad_path_whatever_its_version() {
    let (s, prefix, _srv, mut c) = serve_chain("outside", 3, "event");
    let elsewhere = s.dir.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    let new = graph_file(s.dir.path(), "new.sonn", 2, 1);
    let ed = elsewhere.to_str().unwrap();
    // Older, equal and newer than the active 3.
    for v in ["2", "3", "9"] {
        let (ok, j, _) = publish_json(&prefix, ed, &new, &["--version", v]);
        assert!(!ok, "{j}");
        assert_eq!(
            j["result"]["code"],
            RefusalCode::BadPath.name(),
            "v{v}: {j}"
        );
    }
    // Without --version, into an empty directory: chosen above the
    // service's active 3, not 1.
    let empty = s.dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let (ok, j, _) = publish_json(&prefix, empty.to_str().unwrap(), &new, &[]);
    assert!(!ok, "{j}");
    assert_eq!(j["published"]["version"], 4, "{j}");
    assert_eq!(j["result"]["code"], RefusalCode::BadPath.name(), "{j}");
    assert_eq!(c.status(T).unwrap().swap.active_version, 3);
}

#[test]
fn refusal_reasons_follow_the_documented_order() {
    let (s, prefix, _srv, mut c) = serve_chain("order", 3, "event");
    let graphs = std::fs::canonicalize(&s.graphs).unwrap();
    let outside = std::fs::canonicalize(s.dir.path()).unwrap().join("x.sonn");
    let mut ann = Announcer::new(&prefix, None).unwrap();
    let mut ask = |path: std::path::PathBuf, version: u64| {
        let placed = Placed {
            version,
            path,
            size: 1,
            checksum: 1,
            dof: 2,
            copied: false,
        };
        let sent = ann.announce(&placed).unwrap();
        match ann.wait_outcome(&placed, sent, T) {
            Outcome::Refused { code, reason } => (code, reason),
            o => panic!("{placed:?}: {o:?}"),
        }
    };
    // Outside the directory, missing, above the maximum and not newer at
    // once: the path decides.
    let (code, _) = ask(outside, MAX_GRAPH_VERSION + 1);
    assert_eq!(code, RefusalCode::BadPath.name());
    // Inside (missing), above the maximum: the range.
    let (code, r) = ask(graphs.join("graph-v999999.sonn"), MAX_GRAPH_VERSION + 1);
    assert_eq!(code, RefusalCode::NoticeMismatch.name(), "{r}");
    // Inside, missing, not newer: the version before the file.
    let (code, r) = ask(graphs.join("graph-v000002.sonn"), 2);
    assert_eq!(code, RefusalCode::NotNewer.name(), "{r}");
    // Inside, missing, newer: the file.
    let (code, r) = ask(graphs.join("graph-v000007.sonn"), 7);
    assert_eq!(code, RefusalCode::Invalid.name(), "{r}");
    // A valid newer file with a wrong notice: the file is fine, the notice not.
    let v8 = write_version(&s.graphs, &chain_graph(100, 1), 8);
    let (code, r) = ask(std::fs::canonicalize(v8).unwrap(), 8);
    assert_eq!(code, RefusalCode::NoticeMismatch.name(), "{r}");
    let st = c.status(T).unwrap().swap;
    assert_eq!((st.active_version, st.refusals), (3, 5));
}

#[test]
fn publish_without_a_service_exits_non_zero() {
    let s = setup();
    let new = graph_file(s.dir.path(), "new.sonn", 0, 1);
    let prefix = unique_prefix("noservice");
    let (ok, j, err) = publish_json(
        &prefix,
        s.graphs.to_str().unwrap(),
        &new,
        &["--wait-ms", "200"],
    );
    assert!(!ok, "{j}");
    assert_eq!(j["result"]["outcome"], "no_service", "{j}");
    assert!(err.contains("no service answered"), "{err}");
    assert!(s.graphs.join("graph-v000001.sonn").exists());
}
