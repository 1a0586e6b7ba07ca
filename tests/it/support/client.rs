//! Connecting to a test service, asking it and waiting on its status.

use std::time::{Duration, Instant};

use sonnplan_ipc::{Client, ClientOptions, ClientWait, PlanRequest, PlanResponse, StatusResponse};

/// Client options for `prefix`.
pub fn opts(prefix: &str, wait: ClientWait) -> ClientOptions {
    ClientOptions {
        prefix: prefix.into(),
        wait,
        notify_server: true,
        iceoryx2_config: None,
    }
}

/// Connects, waiting up to 20 s for the server to come up.
pub fn connect(prefix: &str, wait: ClientWait) -> Client {
    let t0 = Instant::now();
    Client::connect_wait(opts(prefix, wait), Duration::from_secs(20))
        .unwrap_or_else(|e| panic!("no service after {:?}: {e}", t0.elapsed()))
}

/// Polls the status (≤ `limit`) until `f` holds; panics with the last status.
pub fn wait_status(
    c: &mut Client,
    limit: Duration,
    what: &str,
    f: impl Fn(&StatusResponse) -> bool,
) -> StatusResponse {
    let t0 = Instant::now();
    let mut last = None;
    while t0.elapsed() < limit {
        if let Ok(s) = c.status(Duration::from_secs(2)) {
            if f(&s) {
                return s;
            }
            last = Some(s);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!(
        "timed out after {limit:?} waiting for {what}; last swap state: {:?}",
        last.map(|s| (
            s.swap.active_version,
            s.swap.refusal_code,
            s.swap.reason().to_string()
        ))
    );
}

/// Sends `req` and copies its response out of shared memory (panics after 10 s).
pub fn ask(c: &mut Client, req: &PlanRequest) -> Box<PlanResponse> {
    let mut out = Box::<PlanResponse>::default();
    c.request_with(req, Duration::from_secs(10), |r| *out = *r)
        .expect("the service answers");
    out
}

/// The waypoints of `r` as rows of `f64` (`r.dof` joints each).
pub fn rows(r: &PlanResponse) -> Vec<Vec<f64>> {
    (0..r.n_waypoints as usize)
        .map(|i| {
            r.waypoint(i)[..r.dof as usize]
                .iter()
                .map(|&x| x as f64)
                .collect()
        })
        .collect()
}

/// `q` as the wire's `f32`.
pub fn q32(q: &[f64]) -> Vec<f32> {
    q.iter().map(|&x| x as f32).collect()
}
