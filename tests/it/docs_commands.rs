//! The commands README.md ("Try it") and docs/clients.md ("From the shell")
//! show, run as written: every line of their `sh` blocks, in a scratch
//! directory that holds the repository's `ipc/` and `configs/` (links), the
//! built `target/release` (a link to the built libraries) and the graph of a
//! quick demo at `out/demo/`. Tools are found on `PATH` as a user has them:
//! `cargo run --release [-p example-controller] -- ARGS` runs the binary this
//! test was built with (what that cargo command would run), `cargo build
//! --release -p sonnplan-capi` is already done, `python`/`pip` are the
//! tests' venv under target/. A private `SONNPLAN_RUNTIME_DIR` makes the
//! default prefix `sonnplan/` this test's own.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::support::python::venv_python;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The lines of every ```sh block of `text` after the heading `section`
/// (up to the next heading of the same level).
pub(crate) fn sh_lines(text: &str, section: &str) -> Vec<String> {
    let start = text
        .find(section)
        .unwrap_or_else(|| panic!("no section {section:?}"));
    let level = section.chars().take_while(|&c| c == '#').count();
    let rest = &text[start + section.len()..];
    let end = rest
        .match_indices('\n')
        .map(|(i, _)| i + 1)
        .find(|&i| {
            let l = &rest[i..];
            l.starts_with(&"#".repeat(level)) && !l.starts_with(&"#".repeat(level + 1))
        })
        .unwrap_or(rest.len());
    let mut out = Vec::new();
    let mut inside = false;
    for l in rest[..end].lines() {
        if l.starts_with("```") {
            inside = !inside && l.trim() == "```sh";
            continue;
        }
        if inside && !l.trim().is_empty() && !l.trim_start().starts_with('#') {
            out.push(l.trim().to_string());
        }
    }
    assert!(!out.is_empty(), "section {section:?} shows no commands");
    out
}

fn write_exe(path: &Path, text: &str) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::write(path, text).unwrap();
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// Kills the background commands at the end.
struct Background(Vec<Child>);

impl Drop for Background {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

#[test]
fn documented_commands_run_as_written() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap();
    let clients = std::fs::read_to_string(format!("{ROOT}/docs/clients.md")).unwrap();
    let mut lines = sh_lines(&readme, "## Try it");
    lines.extend(sh_lines(&clients, "## From the shell"));

    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for name in ["ipc", "configs"] {
        std::os::unix::fs::symlink(format!("{ROOT}/{name}"), d.join(name)).unwrap();
    }
    std::fs::create_dir(d.join("target")).unwrap();
    std::os::unix::fs::symlink(crate::ipc_capi::lib_dir(), d.join("target/release")).unwrap();
    let run_dir = d.join("run");
    std::fs::create_dir(&run_dir).unwrap();
    std::fs::set_permissions(
        &run_dir,
        std::os::unix::fs::PermissionsExt::from_mode(0o700),
    )
    .unwrap();
    let bin = d.join("bin");
    std::fs::create_dir(&bin).unwrap();
    let sonnplan = env!("CARGO_BIN_EXE_sonnplan");
    let controller = crate::service_tools::tool("example-controller");
    write_exe(
        &bin.join("cargo"),
        &format!(
            "#!/bin/bash\n\
case \"$*\" in\n\
  'build --release -p sonnplan-capi') exit 0 ;;\n\
  'run --release -p sonnplan-example-controller -- '*) shift 5; exec {} \"$@\" ;;\n\
  'run --release -- '*) shift 3; exec {sonnplan} \"$@\" ;;\n\
  *) echo \"docs_commands: no stand-in for cargo $*\" >&2; exit 99 ;;\n\
esac\n",
            controller.display()
        ),
    );
    let py = venv_python();
    for (name, target) in [
        ("python", py.to_path_buf()),
        ("python3", py.to_path_buf()),
        ("pip", py.with_file_name("pip")),
    ] {
        // A script, not a link: Python finds its venv from the path it runs as.
        write_exe(
            &bin.join(name),
            &format!("#!/bin/sh\nexec {} \"$@\"\n", target.display()),
        );
    }
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let shell = |line: &str| {
        let mut c = Command::new("bash");
        c.args(["-c", line])
            .current_dir(d)
            .env("PATH", &path)
            .env("SONNPLAN_RUNTIME_DIR", &run_dir)
            .env("PIP_DISABLE_PIP_VERSION_CHECK", "1")
            // The documented rpath decides which C library loads, as for a
            // user; Cargo's LD_LIBRARY_PATH would put target/<profile> first.
            .env_remove("LD_LIBRARY_PATH")
            .stdin(Stdio::null());
        c
    };

    // The demo's graph, made quickly (a small run of the same commands).
    let out = shell("cargo run --release -- demo --quick --requests 200")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(d.join("out/demo/graph.sonn").exists());
    let demo = String::from_utf8_lossy(&out.stdout);
    assert!(demo.contains("Try next"), "{demo}");

    let mut background = Background(Vec::new());
    for line in &lines {
        if let Some(cmd) = line.strip_suffix('&') {
            let child = shell(cmd.trim())
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap();
            background.0.push(child);
            // Until the service answers.
            let t0 = Instant::now();
            while !shell("cargo run --release -- status")
                .output()
                .unwrap()
                .status
                .success()
            {
                assert!(
                    t0.elapsed() < Duration::from_secs(30),
                    "`{cmd}` did not start serving"
                );
                std::thread::sleep(Duration::from_millis(200));
            }
            continue;
        }
        let out = shell(line).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "`{line}` failed:\n{text}\n{err}");
        assert!(!err.contains("No config file"), "`{line}`: {err}");
        assert!(!err.contains('\x1b'), "`{line}` coloured its log: {err}");
    }
    assert!(!background.0.is_empty(), "the docs start a service");
}

/// docs/service.md "Scaling": the script's quick variant, run as written from
/// the repository (the full one takes minutes and is only shown); its table
/// has a row per size, the finer training the larger graph.
#[test]
fn scaling_script_runs_as_documented() {
    let text = std::fs::read_to_string(format!("{ROOT}/docs/service.md")).unwrap();
    let lines = sh_lines(&text, "### Scaling");
    assert!(lines.iter().any(|l| l == "scripts/scaling.sh"), "{lines:?}");
    let quick: Vec<&String> = lines.iter().filter(|l| l.contains("--quick")).collect();
    assert_eq!(quick.len(), 1, "{lines:?}");
    let out = Command::new("bash")
        .args(["-c", quick[0]])
        .current_dir(ROOT)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "`{}` failed:\n{stdout}\n{}",
        quick[0],
        String::from_utf8_lossy(&out.stderr)
    );
    let table = std::fs::read_to_string(format!("{ROOT}/target/scaling/table.md")).unwrap();
    let rows: Vec<Vec<f64>> = table
        .lines()
        .skip(2)
        .map(|l| {
            // "| 20, 1 | n | m | bytes | ms (labels) | p50 | p99 | w50 (w99) | no_path |"
            l.split(['|', '(', ')', ','])
                .filter_map(|c| c.trim().parse::<f64>().ok())
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 2, "{table}");
    for r in &rows {
        let [_lambda, _runs, n, m, bytes, export, labels, p50, p99, w50, w99, no_path] = r[..]
        else {
            panic!("row {r:?} of\n{table}");
        };
        assert!(n > 0.0 && m > 0.0 && bytes > 24.0 * n, "{table}");
        assert!(labels <= export && p50 > 0.0 && p50 <= p99, "{table}");
        assert!(2.0 <= w50 && w50 <= w99 && no_path >= 0.0, "{table}");
    }
    assert!(
        rows[1][2] > rows[0][2],
        "lambda 5 gives more neurons than 20:\n{table}"
    );
    assert!(
        rows[1][4] > rows[0][4],
        "the larger graph's file is larger:\n{table}"
    );
}
