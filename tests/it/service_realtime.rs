//! `sonnplan serve --cpu N --mlock --rt-priority P` as a real process: the
//! serving thread pinned, SCHED_FIFO and memory locked; the loader on the
//! other CPUs at normal priority; refusals with what to do.

use std::os::unix::process::CommandExt as _;
use std::time::Duration;

use crate::support::*;
use sonnplan_ipc::{ClientWait, Status};

/// (`Cpus_allowed_list`, scheduling policy, real-time priority) of one thread.
fn thread_sched(pid: u32, tid: u32) -> (String, u64, u64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/status")).unwrap();
    let cpus = status
        .lines()
        .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
        .unwrap()
        .trim()
        .to_string();
    let stat = std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/stat")).unwrap();
    // Fields after the command name (which may hold spaces): state is field 3.
    let rest: Vec<&str> = stat
        .rsplit_once(')')
        .unwrap()
        .1
        .split_whitespace()
        .collect();
    // rt_priority is field 40, policy field 41 (rest[0] is field 3).
    (
        cpus,
        rest[41 - 3].parse().unwrap(),
        rest[40 - 3].parse().unwrap(),
    )
}

/// The thread ids of `pid` named `name`.
fn threads_named(pid: u32, name: &str) -> Vec<u32> {
    std::fs::read_dir(format!("/proc/{pid}/task"))
        .unwrap()
        .flatten()
        .filter_map(|e| {
            let tid: u32 = e.file_name().to_str()?.parse().ok()?;
            let comm = std::fs::read_to_string(e.path().join("comm")).ok()?;
            (comm.trim() == name).then_some(tid)
        })
        .collect()
}

fn vm_locked_kb(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    s.lines()
        .find_map(|l| l.strip_prefix("VmLck:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap()
}

#[test]
fn the_serving_thread_is_pinned_locked_and_fifo_and_the_loader_stays_off_its_cpu() {
    if unsafe { libc::geteuid() } != 0 || std::thread::available_parallelism().unwrap().get() < 2 {
        println!("skipped: needs root (SCHED_FIFO) and two CPUs");
        return;
    }
    let s = setup();
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    let prefix = unique_prefix("realtime");
    let srv = serve_args(
        &prefix,
        "event",
        &[
            "--config".as_ref(),
            s.config.as_os_str(),
            "--graph-dir".as_ref(),
            s.graphs.as_os_str(),
            "--cpu".as_ref(),
            "1".as_ref(),
            "--mlock".as_ref(),
            "--rt-priority".as_ref(),
            "10".as_ref(),
        ],
    );
    let mut c = connect(&prefix, ClientWait::Event);
    let out = c
        .plan(&[0.001, 0.0], &[0.5, 0.0], 100_000, Duration::from_secs(10))
        .unwrap();
    assert_eq!(out.status, Status::Ok);
    let pid = srv.pid();
    // The main thread serves.
    let (cpus, policy, prio) = thread_sched(pid, pid);
    assert_eq!(cpus, "1");
    assert_eq!((policy, prio), (libc::SCHED_FIFO as u64, 10));
    let loaders = threads_named(pid, "sonnplan-loader");
    assert_eq!(loaders.len(), 1);
    let (cpus, policy, prio) = thread_sched(pid, loaders[0]);
    assert!(!cpus.split(',').any(|c| c == "1"), "loader on CPUs {cpus}");
    assert_eq!((policy, prio), (libc::SCHED_OTHER as u64, 0));
    assert!(vm_locked_kb(pid) > 1024, "VmLck {} kB", vm_locked_kb(pid));
}

#[test]
fn impossible_real_time_settings_are_refused_with_what_to_do() {
    let s = setup();
    let serve = |extra: &[&str]| {
        let mut args = vec!["serve", "--config", s.config.to_str().unwrap()];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--max-requests", "0"]);
        let (ok, _, err) = run(&args, Duration::from_secs(30));
        assert!(!ok, "{extra:?} started");
        err
    };
    let err = serve(&["--rt-priority", "100"]);
    assert!(err.contains("priorities are 1..=99"), "{err}");
    let err = serve(&["--cpu", "4000"]);
    assert!(err.contains("may run on CPUs"), "{err}");
    if unsafe { libc::geteuid() } != 0 {
        println!("skipped the unprivileged SCHED_FIFO case: needs root to run as another user");
        return;
    }
    // `nobody`: no CAP_SYS_NICE, RLIMIT_RTPRIO 0.
    let out = sonnplan()
        .args(["serve", "--rt-priority", "10", "--max-requests", "0"])
        .uid(65534)
        .gid(65534)
        .output();
    let Ok(out) = out else {
        println!("skipped: cannot run the binary as uid 65534");
        return;
    };
    let err = String::from_utf8_lossy(&out.stderr);
    if err.contains("Permission denied (os error 13)") && !err.contains("SCHED_FIFO") {
        println!("skipped: uid 65534 cannot execute the test binary here: {err}");
        return;
    }
    assert!(!out.status.success());
    assert!(
        err.contains("SCHED_FIFO is not permitted") && err.contains("CAP_SYS_NICE"),
        "{err}"
    );
}

#[test]
fn the_worst_case_script_runs_short() {
    if std::thread::available_parallelism().unwrap().get() < 2 {
        println!("skipped: the script pins the service and the client to two CPUs");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let g = dir.path().join("g.sonn");
    write_sonn(&g, 300);
    let out = dir.path().join("out");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/worst-case.sh");
    let o = std::process::Command::new(script)
        .args(["--requests", "2000", "--modes", "event", "--hogs", "none"])
        .args(["--no-install", "--data", "", "--graph", g.to_str().unwrap()])
        .args(["--out", out.to_str().unwrap()])
        .env("SONNPLAN", env!("CARGO_BIN_EXE_sonnplan"))
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{text}");
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    assert!(summary.contains("event, hog none"), "{summary}");
    assert!(summary.contains("bench exit 0"), "{summary}");
    assert!(summary.contains("p99.99"), "{summary}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("event-none.json")).unwrap())
            .unwrap();
    assert_eq!(j["requests"], 2000, "{j}");
    assert_eq!(j["errors"], 0, "{j}");
    let have_cyclictest = std::process::Command::new("cyclictest")
        .arg("--help")
        .output()
        .is_ok();
    if have_cyclictest {
        let max = summary
            .split("cyclictest max ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|v| v.parse::<u64>().ok());
        assert!(max.is_some(), "no cyclictest figure: {summary}");
    }
}
