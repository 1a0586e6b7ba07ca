//! What the binary writes: nothing but its output on a closed pipe.

mod common;

use std::os::unix::process::ExitStatusExt as _;
use std::process::Stdio;

use common::bin;

#[test]
fn a_closed_pipe_ends_every_command_quietly() {
    let file = "tests/data/v1-small.sonn";
    for args in [
        &["inspect", "--json", file][..],
        &["inspect", file],
        &["verify", file],
        &["--help"],
    ] {
        // The reader is gone before the command starts: its first write fails.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let o = bin()
            .args(args)
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            o.status.success() || o.status.signal() == Some(libc::SIGPIPE),
            "{args:?}: {:?} {err}",
            o.status
        );
    }
}
