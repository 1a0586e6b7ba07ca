//! `python3` for the tests that check Rust against Python: pinned packages that
//! each test installs itself with pip (nothing is assumed to be on the machine),
//! and one way to run a script and read what it prints.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;

/// Serialises the pip runs of one test binary: its tests run in parallel threads.
static PIP: Mutex<()> = Mutex::new(());

/// Installs `dist==version` for `python3` unless that exact version is installed.
pub fn ensure_package(dist: &str, version: &str) {
    let _guard = PIP.lock().unwrap_or_else(|e| e.into_inner());
    let check = format!(
        "import importlib.metadata as m, sys\n\
try:\n    sys.exit(0 if m.version({dist:?}) == {version:?} else 1)\n\
except m.PackageNotFoundError:\n    sys.exit(1)\n"
    );
    let have = Command::new("python3")
        .args(["-c", &check])
        .status()
        .expect("python3 on PATH");
    if !have.success() {
        let spec = format!("{dist}=={version}");
        let st = Command::new("python3")
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                &spec,
            ])
            .status()
            .expect("python3 -m pip");
        assert!(st.success(), "pip install {spec} failed");
    }
}

/// Runs `code` with `python3 -c` (extra `PYTHONPATH` entry if given) and returns
/// its standard output; panics with its standard error if it fails.
pub fn run(code: &str, pythonpath: Option<&Path>) -> String {
    let mut cmd = Command::new("python3");
    cmd.arg("-c").arg(code).stdin(Stdio::null());
    if let Some(p) = pythonpath {
        cmd.env("PYTHONPATH", p);
    }
    let out = cmd.output().expect("python3 on PATH");
    assert!(
        out.status.success(),
        "python failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("python prints UTF-8")
}

/// Parses whitespace-separated numbers of one output line.
pub fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace()
        .map(|v| v.parse().unwrap_or_else(|_| panic!("not a number: {v}")))
        .collect()
}

/// Writes `flat` to `path`, `dof` numbers a line, in Rust's shortest round-trip form
/// (which `numpy.loadtxt` reads back to the same doubles); returns the path as text.
pub fn write_rows(path: &Path, flat: &[f64], dof: usize) -> String {
    let rows: Vec<String> = flat
        .chunks(dof)
        .map(|r| {
            r.iter()
                .map(|v| format!("{v:?}"))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    std::fs::write(path, rows.join("\n")).expect("temp file writable");
    path.display().to_string()
}

/// Parses a line of `a-b` index pairs (as the scripts print edges).
pub fn pairs(line: &str) -> Vec<(u32, u32)> {
    line.split_whitespace()
        .map(|t| {
            let (a, b) = t.split_once('-').expect("a-b");
            (a.parse().expect("index"), b.parse().expect("index"))
        })
        .collect()
}
