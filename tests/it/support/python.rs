//! Python for the tests that check Rust against Python: pinned packages that
//! each test installs itself with pip into `python3` (nothing is assumed to be
//! on the machine), the IPC package installed into a virtual environment, and
//! one way to run a script and read what it prints.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Mutex, OnceLock};

/// Serialises the pip runs of the test binary: its tests run in parallel threads.
static PIP: Mutex<()> = Mutex::new(());

/// The IPC package's source directory.
pub const PY_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/ipc/python");

/// The Python of a virtual environment (kept in Cargo's test tmp dir across
/// runs) into which the package is installed as a user would:
/// `pip install ./ipc/python[numpy]` (this pulls `iceoryx2==0.10.0` from PyPI
/// on a fresh machine). Reinstalled once per test process, so the tests see
/// the working tree's package.
pub fn venv_python() -> &'static Path {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let _guard = PIP.lock().unwrap_or_else(|e| e.into_inner());
        let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sonnplan-pyvenv");
        let py = venv.join("bin").join("python");
        if !py.exists() {
            let st = Command::new("python3")
                .args(["-m", "venv"])
                .arg(&venv)
                .status()
                .expect("python3 on PATH");
            assert!(st.success(), "python3 -m venv {} failed", venv.display());
        }
        pip_install(&py, &format!("{PY_DIR}[numpy]"));
        py
    })
}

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
        pip_install(Path::new("python3"), &format!("{dist}=={version}"));
    }
}

/// `python -m pip install SPEC` (quietly); panics with pip's standard error.
/// Callers hold [`PIP`].
fn pip_install(python: &Path, spec: &str) {
    let out = Command::new(python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            spec,
        ])
        .output()
        .expect("python -m pip");
    assert!(
        out.status.success(),
        "pip install {spec} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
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
