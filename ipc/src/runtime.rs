//! Where sonnplan's iceoryx2 state lives, and who may use it: the one place
//! every party (server, clients, tools) takes the iceoryx2 root from, so they
//! all find the same services.
//!
//! - The runtime directory is `$SONNPLAN_RUNTIME_DIR` if set, else
//!   `$XDG_RUNTIME_DIR/sonnplan`, else `/run/sonnplan` for root, else
//!   `/tmp/sonnplan-<uid>`. It is created (mode 0700) if missing and refused
//!   unless it is a directory (not a link) owned by this user with no access
//!   for group or others: so no other user can create, read or replace the
//!   services in it.
//! - Without an iceoryx2 config file, iceoryx2's root is `<runtime dir>/iceoryx2/`
//!   and its file prefix `sonnplan<uid>_` (shared-memory names in `/dev/shm`
//!   are per user, so two users' services never collide). With a config file,
//!   its `global.root-path` is checked the same way.
//! - Shared-memory files (`/dev/shm/<prefix>*`) owned by another user are
//!   refused: iceoryx2 would otherwise open a segment someone else planted.
//! - One server per service prefix: [`PrefixLock`], an advisory `flock` on a
//!   file in `<root>/sonnplan-locks/` that the kernel releases when its
//!   process dies.

use std::os::unix::fs::{DirBuilderExt as _, MetadataExt as _, OpenOptionsExt as _};
use std::path::{Path, PathBuf};

use iceoryx2::prelude::{Config, FileName, SemanticString as _};
use thiserror::Error;

/// Environment variable naming the runtime directory (deployments, tests).
pub const RUNTIME_DIR_ENV: &str = "SONNPLAN_RUNTIME_DIR";

/// Why the runtime directory or the shared memory cannot be trusted or used.
#[derive(Debug, Error)]
pub enum RuntimeError {
    /// The directory belongs to another user.
    #[error("permission denied: {dir} belongs to uid {owner}, not to you (uid {me}); the sonnplan service there is that user's: ask its owner to run your program as that user, or set {RUNTIME_DIR_ENV} to a directory of your own for your own service")]
    NotOwned {
        /// The directory.
        dir: PathBuf,
        /// Its owner.
        owner: u32,
        /// Our effective uid.
        me: u32,
    },
    /// The directory is open to group or others, or not a plain directory.
    #[error("{dir} {what}; sonnplan needs it to be a directory of yours with mode 0700: if it is yours, `chmod 700` it; otherwise someone else created it, remove it (as root) or set {RUNTIME_DIR_ENV}")]
    BadMode {
        /// The directory.
        dir: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// Shared memory with our prefix belongs to another user.
    #[error("{file} belongs to uid {owner}, not to you (uid {me}): another user planted shared memory under sonnplan's iceoryx2 prefix; remove it (as root) before starting")]
    ForeignShm {
        /// The file.
        file: PathBuf,
        /// Its owner.
        owner: u32,
        /// Our effective uid.
        me: u32,
    },
    /// Another server holds the prefix.
    #[error("another `sonnplan serve` (pid {pid}) already serves prefix {prefix:?}; stop it first or start this one with another --prefix")]
    PrefixBusy {
        /// The prefix.
        prefix: String,
        /// The running server's pid (as it wrote it; `?` if unreadable).
        pid: String,
    },
    /// A file-system call failed.
    #[error("{op} {path}: {source}")]
    Io {
        /// What was done.
        op: &'static str,
        /// On what.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The path does not fit iceoryx2's path type.
    #[error("{0} cannot be used as the iceoryx2 root (too long or not a plain path); set {RUNTIME_DIR_ENV} to a short absolute path")]
    BadPath(PathBuf),
}

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// The runtime directory (see the module docs); not created here.
pub fn runtime_dir() -> PathBuf {
    if let Some(d) = std::env::var_os(RUNTIME_DIR_ENV).filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_RUNTIME_DIR").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("sonnplan");
    }
    match euid() {
        0 => PathBuf::from("/run/sonnplan"),
        uid => std::env::temp_dir().join(format!("sonnplan-{uid}")),
    }
}

/// The iceoryx2 file prefix of this user's services (`sonnplan<uid>_`).
pub fn iceoryx2_prefix() -> String {
    format!("sonnplan{}_", euid())
}

/// Makes sure `dir` is a directory owned by this user with mode 0700,
/// creating it (and, with mode 0700, missing parents) if absent.
pub fn ensure_private_dir(dir: &Path) -> Result<(), RuntimeError> {
    let io = |op, source| RuntimeError::Io {
        op,
        path: dir.into(),
        source,
    };
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            create_private(dir).map_err(|e| io("create", e))?;
        }
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => {
            return Err(match dir.parent().and_then(|p| std::fs::metadata(p).ok()) {
                Some(m) if m.uid() != euid() => RuntimeError::NotOwned {
                    dir: dir.into(),
                    owner: m.uid(),
                    me: euid(),
                },
                _ => io("stat", e),
            })
        }
        Err(e) => return Err(io("stat", e)),
        Ok(_) => {}
    }
    let md = std::fs::symlink_metadata(dir).map_err(|e| io("stat", e))?;
    if md.file_type().is_symlink() || !md.is_dir() {
        return Err(RuntimeError::BadMode {
            dir: dir.into(),
            what: "is not a directory (or is a symbolic link)".into(),
        });
    }
    if md.uid() != euid() {
        return Err(RuntimeError::NotOwned {
            dir: dir.into(),
            owner: md.uid(),
            me: euid(),
        });
    }
    if md.mode() & 0o077 != 0 {
        return Err(RuntimeError::BadMode {
            dir: dir.into(),
            what: format!(
                "has mode {:04o}, open to group or others",
                md.mode() & 0o7777
            ),
        });
    }
    Ok(())
}

/// Creates `dir` and its missing parents with mode 0700 each. The mode is
/// set after creation because the umask applies to `mkdir` and may clear even
/// the owner's bits; one made meanwhile by someone else is left to the caller's
/// ownership and mode checks.
fn create_private(dir: &Path) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt as _;
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        if std::fs::symlink_metadata(parent)
            .is_err_and(|e| e.kind() == std::io::ErrorKind::NotFound)
        {
            create_private(parent)?;
        }
    }
    match std::fs::DirBuilder::new().mode(0o700).create(dir) {
        Ok(()) => std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700)),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
        Err(e) => Err(e),
    }
}

/// The iceoryx2 root of `cfg` as a path.
pub fn root_of(cfg: &Config) -> PathBuf {
    PathBuf::from(cfg.global.root_path().to_string())
}

/// Points `cfg` (iceoryx2's built-in defaults) at this user's root and prefix.
pub fn apply_defaults(cfg: &mut Config) -> Result<(), RuntimeError> {
    let root = runtime_dir().join("iceoryx2");
    let mut s = root.display().to_string();
    if !s.ends_with('/') {
        s.push('/');
    }
    let p = iceoryx2::prelude::Path::new(s.as_bytes())
        .map_err(|_| RuntimeError::BadPath(root.clone()))?;
    cfg.global.set_root_path(&p);
    let prefix = iceoryx2_prefix();
    cfg.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|_| RuntimeError::BadPath(root))?;
    Ok(())
}

/// Checks (and creates) the root of `cfg` and refuses shared memory under its
/// prefix that another user owns. Every party runs this before creating its
/// iceoryx2 node.
pub fn check(cfg: &Config) -> Result<(), RuntimeError> {
    let root = root_of(cfg);
    if let Some(parent) = root.parent() {
        // The runtime directory itself (when the root sits in one of ours).
        if parent == runtime_dir() {
            ensure_private_dir(parent)?;
        }
    }
    ensure_private_dir(&root)?;
    let prefix = cfg.global.prefix.to_string();
    let me = euid();
    if let Ok(rd) = std::fs::read_dir("/dev/shm") {
        for e in rd.flatten() {
            if !e.file_name().to_string_lossy().starts_with(&prefix) {
                continue;
            }
            if let Ok(md) = e.metadata() {
                if md.uid() != me {
                    return Err(RuntimeError::ForeignShm {
                        file: e.path(),
                        owner: md.uid(),
                        me,
                    });
                }
            }
        }
    }
    Ok(())
}

/// An exclusive claim on one service prefix, held while this value (and so
/// the process) lives; the kernel drops it when the process dies, however.
#[derive(Debug)]
pub struct PrefixLock {
    _file: std::fs::File,
    /// The lock file.
    pub path: PathBuf,
}

/// Claims `prefix` under the root of `cfg` for this process, or says which
/// process holds it.
pub fn lock_prefix(cfg: &Config, prefix: &str) -> Result<PrefixLock, RuntimeError> {
    use std::io::{Read as _, Seek as _, Write as _};
    let dir = root_of(cfg).join("sonnplan-locks");
    ensure_private_dir(&dir)?;
    // The prefix may contain `/`; the hex of its bytes is a safe file name.
    let name: String = prefix.bytes().map(|b| format!("{b:02x}")).collect();
    let path = dir.join(format!("{name}.lock"));
    let io = |op, source| RuntimeError::Io {
        op,
        path: path.clone(),
        source,
    };
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .mode(0o600)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
        .open(&path)
        .map_err(|e| io("open", e))?;
    // SAFETY: flock on a descriptor we own; no memory is involved.
    let r = unsafe {
        libc::flock(
            std::os::fd::AsRawFd::as_raw_fd(&f),
            libc::LOCK_EX | libc::LOCK_NB,
        )
    };
    if r != 0 {
        let e = std::io::Error::last_os_error();
        if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
            let mut s = String::new();
            let _ = f.read_to_string(&mut s);
            let pid = s.trim();
            return Err(RuntimeError::PrefixBusy {
                prefix: prefix.into(),
                pid: if pid.is_empty() {
                    "?".into()
                } else {
                    pid.into()
                },
            });
        }
        return Err(io("lock", e));
    }
    f.set_len(0).map_err(|e| io("truncate", e))?;
    f.rewind().map_err(|e| io("seek", e))?;
    writeln!(f, "{}", std::process::id()).map_err(|e| io("write", e))?;
    Ok(PrefixLock { _file: f, path })
}
