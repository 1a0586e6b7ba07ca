//! Python for the tests that check Rust against Python: one virtual
//! environment under `target/py-venv` (created with `python3 -m venv`, shared
//! by every test and test process, never the system Python), pinned packages
//! that each test installs into it with pip, the IPC package installed as a
//! user would, and one way to run a script and read what it prints.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Mutex, OnceLock};

/// Serialises the pip runs of the test binary: its tests run in parallel threads.
static PIP: Mutex<()> = Mutex::new(());

/// The IPC package's source directory.
pub const PY_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/ipc/python");

/// Cargo's target directory (the parent of `CARGO_TARGET_TMPDIR`): the only
/// place the tests install anything.
pub fn target_dir() -> PathBuf {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    tmp.parent()
        .expect("CARGO_TARGET_TMPDIR is target/tmp")
        .to_path_buf()
}

/// The tests' virtual environment.
pub fn venv_dir() -> PathBuf {
    target_dir().join("py-venv")
}

/// Holds the pip lock of this process and the lock file `target/py-venv.lock`
/// shared with other test processes (released on drop).
struct PipLock {
    _thread: std::sync::MutexGuard<'static, ()>,
    file: File,
}

impl Drop for PipLock {
    fn drop(&mut self) {
        let _ = self.file.unlock();
    }
}

fn pip_lock() -> PipLock {
    let thread = PIP.lock().unwrap_or_else(|e| e.into_inner());
    let dir = target_dir();
    std::fs::create_dir_all(&dir).expect("target directory writable");
    let file = File::create(dir.join("py-venv.lock")).expect("lock file in target/");
    file.lock().expect("lock target/py-venv.lock");
    PipLock {
        _thread: thread,
        file,
    }
}

/// The Python of the tests' virtual environment, created on first use.
pub fn python() -> &'static Path {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let _lock = pip_lock();
        let venv = venv_dir();
        let py = venv.join("bin").join("python");
        if !py.exists() {
            let st = Command::new("python3")
                .args(["-m", "venv"])
                .arg(&venv)
                .status()
                .expect("python3 on PATH (with the venv module)");
            assert!(
                st.success(),
                "python3 -m venv {} failed: the tests need python3 with venv and pip",
                venv.display()
            );
        }
        py
    })
}

/// The venv's Python with the IPC package installed as a user would:
/// `pip install ./ipc/python[numpy]` (this pulls `iceoryx2==0.10.0` from PyPI
/// on a fresh machine). Reinstalled once per test process, so the tests see
/// the working tree's package.
pub fn venv_python() -> &'static Path {
    static PY: OnceLock<&'static Path> = OnceLock::new();
    PY.get_or_init(|| {
        let py = python();
        let _lock = pip_lock();
        pip_install(py, &format!("{PY_DIR}[numpy]")).unwrap_or_else(|e| panic!("{e}"));
        py
    })
}

/// Installs `dist==version` into the venv unless that exact version is installed.
pub fn ensure_package(dist: &str, version: &str) {
    let py = python();
    let _lock = pip_lock();
    let check = format!(
        "import importlib.metadata as m, sys\n\
try:\n    sys.exit(0 if m.version({dist:?}) == {version:?} else 1)\n\
except m.PackageNotFoundError:\n    sys.exit(1)\n"
    );
    let have = Command::new(py)
        .args(["-c", &check])
        .status()
        .expect("the venv's python runs");
    if !have.success() {
        pip_install(py, &format!("{dist}=={version}")).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// The installation prefix (`sys.prefix`) of `python`, if it lies under the
/// target directory; an error naming it otherwise. Every install goes through
/// this check, so no test can change the machine's Python.
pub fn install_prefix(python: &Path) -> Result<PathBuf, String> {
    let out = Command::new(python)
        .args(["-c", "import sys; print(sys.prefix)"])
        .output()
        .map_err(|e| format!("cannot run {}: {e}", python.display()))?;
    let prefix = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    let canon = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    let target = canon(&target_dir());
    let prefix = canon(&prefix);
    if out.status.success() && prefix.starts_with(&target) {
        Ok(prefix)
    } else {
        Err(format!(
            "refusing to pip install into {} (sys.prefix {}): the tests install only under {}",
            python.display(),
            prefix.display(),
            target.display()
        ))
    }
}

/// `python -m pip install SPEC` (quietly) into a Python under target/; an
/// error with pip's standard error, or the refusal of [`install_prefix`].
/// Callers hold the pip lock.
fn pip_install(python: &Path, spec: &str) -> Result<(), String> {
    install_prefix(python)?;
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
        .map_err(|e| format!("cannot run {} -m pip: {e}", python.display()))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "pip install {spec} failed (the tests need a reachable package index): {}",
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// Runs `code` with the venv's `python -c` (extra `PYTHONPATH` entry if given)
/// and returns its standard output; panics with its standard error if it fails.
pub fn run(code: &str, pythonpath: Option<&Path>) -> String {
    let mut cmd = Command::new(python());
    cmd.arg("-c").arg(code).stdin(Stdio::null());
    if let Some(p) = pythonpath {
        cmd.env("PYTHONPATH", p);
    }
    let out = cmd.output().expect("the venv's python runs");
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
