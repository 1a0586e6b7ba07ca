//! Service prefixes: every test (and every engineer's service on the same
//! machine) gets its own, so tests run in parallel in one process.

/// A prefix no other test (or engineer) uses.
pub fn unique_prefix(name: &str) -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    format!("sonnplan-test/{}-{t}-{name}/", std::process::id())
}
