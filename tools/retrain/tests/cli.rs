//! `sonnplan-retrain` as a process: its options, and errors that say what
//! was wrong (the full train → publish → swap path is tested through
//! `sonnplan retrain` in the main crate's `tests/swap_retrain.rs`).

use std::process::Command;

fn run(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sonnplan-retrain"))
        .args(args)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

#[test]
fn help_lists_the_retraining_options() {
    let (ok, text) = run(&["--help"]);
    assert!(ok);
    for opt in [
        "--data",
        "--resume",
        "--graph-dir",
        "--checkpoint-out",
        "--wait-ms",
        "--json",
    ] {
        assert!(text.contains(opt), "{opt} missing from:\n{text}");
    }
}

#[test]
fn errors_say_what_is_missing() {
    let (ok, text) = run(&["--data", "/nonexistent/new.csv"]);
    assert!(!ok);
    assert!(text.contains("graph directory"), "{text}");
    let dir = std::env::temp_dir().join(format!("sonnplan-retrain-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (ok, text) = run(&[
        "--data",
        "/nonexistent/new.csv",
        "--graph-dir",
        dir.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(text.contains("/nonexistent/new.csv"), "{text}");
    let _ = std::fs::remove_dir_all(dir);
}
