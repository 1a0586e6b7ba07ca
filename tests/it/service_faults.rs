//! Faults between real processes: a client killed mid-request, a server
//! killed and restarted, shared-memory permissions.

use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::process::Stdio;
use std::time::{Duration, Instant};

use crate::support::*;
use sonnplan_ipc::{ClientWait, PlanRequest, Status};

const T: Duration = Duration::from_secs(5);

fn ok_request(c: &mut sonnplan_ipc::Client, id: u64) -> Status {
    let req = PlanRequest::new(id, &[0.001, 0.0], &[0.5, 0.0], 100_000);
    c.request_with(&req, T, |r| r.status()).expect("response")
}

#[test]
fn killed_clients_leave_the_server_serving() {
    let dir = tempfile::tempdir().unwrap();
    let (gp, cp) = write_inputs(dir.path(), &status_graph(), STATUS_CONFIG);
    let prefix = unique_prefix("killclient");
    let srv = serve(&prefix, Some(&gp), Some(&cp), "event");
    let mut c = connect(&prefix, ClientWait::Event);
    assert_eq!(ok_request(&mut c, 1), Status::Ok);
    let pid = c.status(T).unwrap().pid;
    assert_eq!(pid, srv.pid());
    for round in 0..3 {
        // A client in a tight request loop, SIGKILLed mid-stream (it is
        // between send and receive most of the time).
        let victim = Proc(
            sonnplan()
                .args(["bench", "--requests", "100000000", "--wait", "event"])
                .arg("--prefix")
                .arg(&prefix)
                .arg("--graph")
                .arg(&gp)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        );
        // Wait until the victim is actually sending.
        let before = c.status(T).unwrap().requests;
        let t0 = Instant::now();
        while c.status(T).unwrap().requests < before + 50 {
            assert!(t0.elapsed() < Duration::from_secs(20), "victim never sent");
            std::thread::sleep(Duration::from_millis(20));
        }
        drop(victim); // SIGKILL + reap
        for k in 0..20 {
            assert_eq!(ok_request(&mut c, 100 + round * 100 + k), Status::Ok);
        }
    }
    let s = c.status(T).unwrap();
    assert_eq!(s.pid, pid, "same server process throughout");
}

#[test]
fn a_restarted_server_is_found_again_by_a_waiting_client() {
    let dir = tempfile::tempdir().unwrap();
    let (gp, cp) = write_inputs(dir.path(), &status_graph(), STATUS_CONFIG);
    let prefix = unique_prefix("restart");
    let first = serve(&prefix, Some(&gp), Some(&cp), "event");
    let mut c = connect(&prefix, ClientWait::Event);
    assert_eq!(ok_request(&mut c, 1), Status::Ok);
    drop(first); // SIGKILL: no clean-up by the server
    let (gp2, cp2, p2) = (gp.clone(), cp.clone(), prefix.clone());
    let restarter = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(500));
        serve(&p2, Some(&gp2), Some(&cp2), "event")
    });
    let req = PlanRequest::new(2, &[0.001, 0.0], &[0.5, 0.0], 100_000);
    let t0 = Instant::now();
    let st = c
        .request_retry(
            &req,
            Duration::from_millis(200),
            Duration::from_secs(30),
            |r| r.status(),
        )
        .expect("the restarted server answers");
    assert_eq!(st, Status::Ok);
    assert!(
        t0.elapsed() >= Duration::from_millis(400),
        "answered by the dead server?"
    );
    let second = restarter.join().unwrap();
    assert_eq!(c.status(T).unwrap().pid, second.pid());
    assert_eq!(ok_request(&mut c, 3), Status::Ok);
}

#[test]
fn shared_memory_is_owner_only() {
    let t0 = std::time::SystemTime::now() - Duration::from_secs(1);
    let (_dir, _srv, prefix) = serve_status("perms", "event");
    let mut c = connect(&prefix, ClientWait::Event);
    assert_eq!(ok_request(&mut c, 1), Status::Ok);
    let uid = unsafe { libc::geteuid() };
    let mut checked = 0;
    let root = sonnplan_ipc::runtime::runtime_dir().join("iceoryx2");
    let prefix = sonnplan_ipc::runtime::iceoryx2_prefix();
    let dirs = [
        std::path::PathBuf::from("/dev/shm"),
        root.clone(),
        root.join("services"),
    ];
    for root in &dirs {
        let root = root.display();
        let Ok(rd) = std::fs::read_dir(root.to_string()) else {
            continue;
        };
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            let Ok(md) = e.metadata() else { continue };
            if !name.starts_with(&prefix) || md.uid() != uid || !md.is_file() {
                continue;
            }
            if md.modified().map(|m| m < t0).unwrap_or(true) {
                continue;
            }
            // iceoryx2 keeps one 16-byte id counter (`*.global_mgmt`) 0666 by
            // design; it holds no payload. Everything else must be 0600-ish.
            if name.ends_with(".global_mgmt") {
                continue;
            }
            let mode = md.permissions().mode() & 0o777;
            assert_eq!(mode & 0o077, 0, "{root}/{name} has mode {mode:o}");
            checked += 1;
        }
    }
    assert!(checked > 0, "found no iceoryx2 files to check");
}

#[test]
fn a_config_in_the_working_directory_is_not_picked_up() {
    let dir = tempfile::tempdir().unwrap();
    let (gp, cp) = write_inputs(dir.path(), &status_graph(), STATUS_CONFIG);
    // iceoryx2 would look here first if the config were not loaded explicitly.
    std::fs::create_dir_all(dir.path().join("config")).unwrap();
    std::fs::write(
        dir.path().join("config/iceoryx2.toml"),
        "[global]\nprefix = 'sonnplanevil_'\n",
    )
    .unwrap();
    let prefix = unique_prefix("cwdconfig");
    let _srv = Proc(
        sonnplan()
            .args(["serve", "--mode", "event", "--prefix", &prefix, "--graph"])
            .arg(&gp)
            .arg("--config")
            .arg(&cp)
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    // A client with iceoryx2's defaults, elsewhere, finds it.
    let mut c = connect(&prefix, ClientWait::Event);
    assert_eq!(ok_request(&mut c, 1), Status::Ok);
    let evil = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .any(|e| e.file_name().to_string_lossy().starts_with("sonnplanevil_"));
    assert!(!evil, "the service used ./config/iceoryx2.toml");
}
