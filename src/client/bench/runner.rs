//! The request loop of the latency client: N requests closed loop or at a
//! fixed rate, over IPC ([`run_ipc`]) or in process ([`run_in_process`]),
//! and the offline [`exhaustive_check`].

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use sonnplan_ipc::{Client, PlanResponse, Status};

use super::pairs::Pair;
use super::report::{BenchReport, Counts, Exhaustive, Percentiles};
use crate::service::Planner;

/// Settings of a run.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Requests to send.
    pub requests: u64,
    /// Fixed rate (Hz); `None` = closed loop (next request after each response).
    pub rate_hz: Option<f64>,
    /// Per-request deadline (µs).
    pub deadline_us: u32,
    /// `FLAG_*` bits of every request.
    pub flags: u32,
    /// Per-request timeout.
    pub timeout: Duration,
    /// Resend after a timeout until this much time passed for one request
    /// (survives a restarted server); `None` = a timeout is an error.
    pub retry_total: Option<Duration>,
    /// In process: plans per request, the least compute kept (at least 1).
    pub best_of: u32,
}

struct Acc {
    rt: Vec<u64>,
    compute: Vec<u64>,
    searches: Vec<u64>,
    excluded: Vec<u64>,
    checked: Vec<u64>,
    bridged_cut: u64,
    waypoints: Vec<u64>,
    statuses: BTreeMap<String, u64>,
    errors: u64,
    versions: Vec<u64>,
    last_version: Option<u64>,
    regressions: u64,
    swap_rt_max: u64,
}

impl Acc {
    fn new(n: u64) -> Self {
        Self {
            rt: Vec::with_capacity(n as usize),
            compute: Vec::with_capacity(n as usize),
            searches: Vec::with_capacity(n as usize),
            excluded: Vec::with_capacity(n as usize),
            checked: Vec::with_capacity(n as usize),
            bridged_cut: 0,
            waypoints: Vec::with_capacity(n as usize),
            statuses: BTreeMap::new(),
            errors: 0,
            versions: Vec::new(),
            last_version: None,
            regressions: 0,
            swap_rt_max: 0,
        }
    }

    fn add(&mut self, rt_ns: u64, a: Answer) {
        let Answer {
            status,
            compute_ns,
            version,
            searches,
            excluded,
            checked,
            done_flags,
            waypoints,
        } = a;
        self.checked.push(checked as u64);
        self.bridged_cut +=
            (status == Status::Ok && done_flags & sonnplan_ipc::DONE_BRIDGED_CUT != 0) as u64;
        if status == Status::Ok {
            self.waypoints.push(waypoints as u64);
        }
        self.searches.push(searches as u64);
        self.excluded.push(excluded as u64);
        if self.last_version != Some(version) {
            if let Some(last) = self.last_version {
                if version < last {
                    self.regressions += 1;
                }
                self.swap_rt_max = self.swap_rt_max.max(rt_ns);
            }
            if !self.versions.contains(&version) {
                self.versions.push(version);
            }
            self.last_version = Some(version);
        }
        self.rt.push(rt_ns);
        self.compute.push(compute_ns as u64);
        *self.statuses.entry(status.name().to_string()).or_insert(0) += 1;
    }

    fn report(mut self, requests: u64) -> BenchReport {
        BenchReport {
            requests,
            statuses: self.statuses,
            round_trip_us: Percentiles::from_ns(&mut self.rt),
            server_compute_us: Percentiles::from_ns(&mut self.compute),
            errors: self.errors,
            graph_versions_seen: self.versions,
            graph_version_regressions: self.regressions,
            max_round_trip_at_swap_us: self.swap_rt_max as f64 / 1e3,
            searches: Counts::of(&mut self.searches),
            excluded_edges: Counts::of(&mut self.excluded),
            edges_checked: Counts::of(&mut self.checked),
            bridged_cut: self.bridged_cut,
            waypoints: Counts::of(&mut self.waypoints),
            exhaustive: None,
            reference: None,
        }
    }
}

/// What the benchmark keeps of one response.
#[derive(Clone, Copy)]
struct Answer {
    status: Status,
    compute_ns: u32,
    version: u64,
    searches: u32,
    excluded: u32,
    checked: u32,
    done_flags: u32,
    waypoints: u32,
}

impl Answer {
    fn of(r: &PlanResponse) -> Answer {
        Answer {
            status: r.status(),
            compute_ns: r.compute_ns,
            version: r.graph_version,
            searches: r.searches,
            excluded: r.excluded_edges,
            checked: r.edges_checked,
            done_flags: r.done_flags,
            waypoints: r.n_waypoints,
        }
    }
}

fn pace(t0: Instant, i: u64, rate: Option<f64>) {
    if let Some(hz) = rate {
        let due = t0 + Duration::from_secs_f64(i as f64 / hz);
        while Instant::now() < due {
            let left = due - Instant::now();
            if left > Duration::from_micros(200) {
                std::thread::sleep(left - Duration::from_micros(100));
            } else {
                std::hint::spin_loop();
            }
        }
    }
}

/// Runs the benchmark against a running service.
pub fn run_ipc(client: &mut Client, pairs: &[Pair], opts: &BenchOptions) -> BenchReport {
    let mut acc = Acc::new(opts.requests);
    let t0 = Instant::now();
    for i in 0..opts.requests {
        pace(t0, i, opts.rate_hz);
        let pair = &pairs[i as usize % pairs.len()];
        let id = client.next_id();
        let req = pair.request(id, opts.deadline_us, opts.flags);
        let ts = Instant::now();
        let f = Answer::of;
        let res = match opts.retry_total {
            Some(total) => client.request_retry(&req, opts.timeout, total, f),
            None => client.request_with(&req, opts.timeout, f),
        };
        match res {
            Ok(a) => acc.add(ts.elapsed().as_nanos() as u64, a),
            Err(e) => {
                acc.errors += 1;
                tracing::debug!(error = %e, "request failed");
            }
        }
    }
    acc.report(opts.requests)
}

/// Runs the same planner without IPC (compute only; round trip = call time).
pub fn run_in_process(
    planner: &mut dyn Planner,
    pairs: &[Pair],
    opts: &BenchOptions,
) -> BenchReport {
    let mut acc = Acc::new(opts.requests);
    let mut out = Box::<PlanResponse>::default();
    let t0 = Instant::now();
    for i in 0..opts.requests {
        pace(t0, i, opts.rate_hz);
        let pair = &pairs[i as usize % pairs.len()];
        let req = pair.request(i + 1, opts.deadline_us, opts.flags);
        let mut ns = u64::MAX;
        for _ in 0..opts.best_of.max(1) {
            let ts = Instant::now();
            // Zeroed in place as the server zeroes its loaned sample (a
            // `PlanResponse::default()` built and copied cost twice that).
            bytemuck::write_zeroes(&mut *out);
            planner.plan(&req, ts, &mut out);
            ns = ns.min(ts.elapsed().as_nanos() as u64);
        }
        let a = Answer {
            compute_ns: ns.min(u32::MAX as u64) as u32,
            version: planner.info().version,
            ..Answer::of(&out)
        };
        acc.add(ns, a);
    }
    acc.report(opts.requests)
}

/// Plans each pair with `planner` (deadline `deadline_us`) and with
/// `unbounded` (no deadline, a search budget of every edge) and counts how
/// often the first answers `OK` where the second finds a free path.
pub fn exhaustive_check(
    planner: &mut dyn Planner,
    unbounded: &mut dyn Planner,
    pairs: &[Pair],
    deadline_us: u32,
    flags: u32,
) -> Exhaustive {
    let mut x = Exhaustive::default();
    let mut out = Box::<PlanResponse>::default();
    for (i, pair) in pairs.iter().enumerate() {
        *out = PlanResponse::default();
        let req = pair.request(i as u64 + 1, deadline_us, flags);
        planner.plan(&req, Instant::now(), &mut out);
        let ok = out.status() == Status::Ok;
        *out = PlanResponse::default();
        unbounded.plan(
            &pair.request(i as u64 + 1, u32::MAX, flags),
            Instant::now(),
            &mut out,
        );
        let free = out.status() == Status::Ok;
        x.pairs += 1;
        x.free_path += free as u64;
        x.answered_ok += (ok && free) as u64;
        x.ok_without_free_path += (ok && !free) as u64;
    }
    x
}
