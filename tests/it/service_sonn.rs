//! The service on a real `.sonn` file: mapped and validated by the graph-file
//! reader, planned by the wavefront, edge sweeps checked against the
//! table-and-barrier scene; a corrupted file is refused with a reason.

use std::process::Stdio;
use std::time::Duration;

use crate::support::*;
use sonnplan_ipc::{ClientWait, Detail, Status};

const T: Duration = Duration::from_secs(5);

#[test]
fn serves_a_sonn_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.sonn");
    let g = write_sonn(&path, 400);
    let prefix = unique_prefix("sonn");
    let _srv = serve(&prefix, Some(&path), None, "event");
    let mut c = connect(&prefix, ClientWait::Event);
    let s = c.status(T).unwrap();
    assert_eq!(
        (s.ready, s.dof, s.n_neurons, s.graph_version),
        (1, 6, 400, 42)
    );
    let q = |i: usize| g.weight(i).iter().map(|&x| x as f32).collect::<Vec<f32>>();
    let mut oks = 0;
    for k in 0..20 {
        let (a, b) = (q(k), q(399 - k));
        let out = c.plan(&a, &b, 100_000, T).unwrap();
        assert!(
            matches!(out.status, Status::Ok | Status::InCollision),
            "{:?}",
            out.status
        );
        if out.status == Status::Ok {
            oks += 1;
            assert_eq!(out.graph_version, 42);
            assert_eq!(out.waypoints[0], a);
            assert_eq!(*out.waypoints.last().unwrap(), b);
            // Every waypoint is a neuron here (the ends are neurons), and
            // consecutive distinct ones are graph edges.
            let index = |w: &[f32]| {
                (0..g.n_neurons())
                    .find(|&i| q(i) == w)
                    .unwrap_or_else(|| panic!("waypoint {w:?} is no neuron"))
            };
            let ids: Vec<usize> = out.waypoints.iter().map(|w| index(w)).collect();
            assert!(ids.len() >= 3);
            for w in ids.windows(2).filter(|w| w[0] != w[1]) {
                let e = [w[0].min(w[1]) as u32, w[0].max(w[1]) as u32];
                assert!(
                    g.edges()
                        .iter()
                        .any(|x| [x[0].min(x[1]), x[0].max(x[1])] == e),
                    "{e:?} is no edge"
                );
            }
        }
    }
    assert!(oks > 0, "no path at all near the upright pose");
    // Into the table (shoulder_lift 1.5 rad): refused as a start in collision
    // with the static scene, before any snapping.
    let out = c
        .plan(&[0.0, 1.5, 0.0, 0.0, 0.0, 0.0], &q(0), 100_000, T)
        .unwrap();
    assert_eq!(
        (out.status, out.detail),
        (Status::InCollision, Detail::StartInCollision as u32)
    );
    // Free but far from every neuron (base turned by 3 rad): out of the learned space.
    let mut far = q(0);
    far[0] += 3.0;
    let out = c.plan(&far, &q(0), 100_000, T).unwrap();
    assert_eq!(out.status, Status::StartUnreachable);
}

#[test]
fn a_corrupted_sonn_file_is_refused_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.sonn");
    write_sonn(&path, 50);
    let mut bytes = std::fs::read(&path).unwrap();
    let n = bytes.len();
    bytes[n - 10] ^= 0xff;
    std::fs::write(&path, &bytes).unwrap();
    let out = sonnplan()
        .args(["serve", "--prefix", &unique_prefix("badsonn"), "--graph"])
        .arg(&path)
        .stdout(Stdio::null())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("refused"), "{err}");
}
