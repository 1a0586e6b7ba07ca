//! C API of the sonnplan client (`include/sonnplan_client.h`): a C or C++
//! controller links `libsonnplan_capi.so` (or `.a`) and plans through
//! iceoryx2 shared memory with the same [`sonnplan_ipc::Client`] the Rust
//! controllers use.
//!
//! Conventions, for every function:
//! - Functions returning `int32_t` return `SONNPLAN_E_OK` (0) or one of the
//!   `SONNPLAN_E_*` codes; on failure [`sonnplan_last_error`] holds a message.
//!   A plan the service refused is not an API failure: it returns
//!   `SONNPLAN_E_OK` and the response's `status`/`detail` say why.
//! - No panic crosses the boundary: each body runs under `catch_unwind`, a
//!   panic becomes `SONNPLAN_E_PANIC`.
//! - Threads: iceoryx2's `ipc` ports are not `Send`, so a client belongs to
//!   the thread that opened it. Every call on a client from another thread
//!   is refused with `SONNPLAN_E_WRONG_THREAD` (checked, not undefined).
//!   Different clients may be used on different threads at the same time.
//! - Per request the API allocates nothing: the request is built on the
//!   stack into iceoryx2's loaned sample; the response is copied once from
//!   shared memory into the caller's struct (its header and the used rows).

use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::{addr_of, addr_of_mut};
use std::sync::OnceLock;
use std::time::Duration;

use sonnplan_ipc::{
    Client, ClientError, ClientOptions, ClientWait, Detail, Obstacle, PlanRequest, PlanResponse,
    Status, StatusResponse, FLAG_OBSTACLES, MAX_DOF, MAX_OBSTACLES, MAX_WAYPOINTS,
};

/// Success.
pub const SONNPLAN_E_OK: i32 = 0;
/// A required pointer argument is NULL.
pub const SONNPLAN_E_NULL_ARGUMENT: i32 = 1;
/// An argument is out of range (dof, obstacle count, timeout 0, prefix not UTF-8).
pub const SONNPLAN_E_BAD_ARGUMENT: i32 = 2;
/// No service under the prefix (is `sonnplan serve` running with it?).
pub const SONNPLAN_E_NOT_FOUND: i32 = 3;
/// No response within the timeout.
pub const SONNPLAN_E_TIMEOUT: i32 = 4;
/// An iceoryx2 call failed.
pub const SONNPLAN_E_IPC: i32 = 5;
/// The iceoryx2 config file could not be loaded, or the runtime directory
/// or shared memory is not this user's (the message says which).
pub const SONNPLAN_E_CONFIG: i32 = 6;
/// The client was opened on another thread.
pub const SONNPLAN_E_WRONG_THREAD: i32 = 7;
/// A bug inside the library, caught at the boundary.
pub const SONNPLAN_E_PANIC: i32 = 8;

/// `SonnplanClientOptions::wait`: block on the client's own response event.
pub const SONNPLAN_CLIENT_WAIT_EVENT: u32 = 0;
/// `SonnplanClientOptions::wait`: poll the pending response (lowest latency, burns a core).
pub const SONNPLAN_CLIENT_WAIT_SPIN: u32 = 1;

/// Options of [`sonnplan_client_open`] (`SonnplanClientOptions` in C).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SonnplanClientOptions {
    /// `SONNPLAN_CLIENT_WAIT_EVENT` or `SONNPLAN_CLIENT_WAIT_SPIN`.
    pub wait: u32,
    /// Non-zero: notify the request event after sending (needed unless the
    /// server busy-polls).
    pub notify_server: u32,
    /// Wait up to this long for the service to appear; 0 = try once.
    pub connect_timeout_ms: u32,
    /// Reserved; 0.
    pub reserved: u32,
    /// iceoryx2 config file (NUL-terminated); NULL = iceoryx2's built-in defaults.
    pub iceoryx2_config: *const c_char,
}

/// An open client (opaque in C).
pub struct SonnplanClient {
    client: Client,
    thread: usize,
}

thread_local! {
    static LAST_ERROR: RefCell<(i32, Vec<u8>)> = RefCell::new((SONNPLAN_E_OK, vec![0]));
    static THREAD_MARK: u8 = const { 0 };
}

/// An id of the calling thread that costs no allocation or lock: the address
/// of a thread-local.
fn thread_id() -> usize {
    THREAD_MARK.with(|m| m as *const u8 as usize)
}

struct Failure(i32, String);

fn fail<T>(code: i32, msg: impl Into<String>) -> Result<T, Failure> {
    Err(Failure(code, msg.into()))
}

fn set_error(code: i32, msg: &str) {
    let _ = LAST_ERROR.try_with(|l| {
        let mut l = l.borrow_mut();
        l.0 = code;
        l.1.clear();
        l.1.extend(msg.bytes().filter(|b| *b != 0));
        l.1.push(0);
    });
}

fn from_client_error(e: ClientError) -> Failure {
    let code = match e {
        // A runtime directory or shared memory that is not ours: a setup
        // problem of the caller's environment, like a bad config.
        ClientError::Config { .. } | ClientError::Runtime(_) => SONNPLAN_E_CONFIG,
        ClientError::NotFound { .. } => SONNPLAN_E_NOT_FOUND,
        ClientError::Ipc { .. } => SONNPLAN_E_IPC,
        ClientError::Timeout(_) => SONNPLAN_E_TIMEOUT,
        ClientError::BadInput { .. } => SONNPLAN_E_BAD_ARGUMENT,
    };
    Failure(code, e.to_string())
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    let what = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    format!("internal error in libsonnplan_capi (a bug, please report): {what}")
}

/// Runs `f` under `catch_unwind`; a failure or panic is stored as the last error.
fn guard(f: impl FnOnce() -> Result<(), Failure>) -> i32 {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => SONNPLAN_E_OK,
        Ok(Err(Failure(code, msg))) => {
            set_error(code, &msg);
            code
        }
        Err(p) => {
            set_error(SONNPLAN_E_PANIC, &panic_message(p.as_ref()));
            SONNPLAN_E_PANIC
        }
    }
}

/// The client behind `c`, if it is non-NULL and this is its thread.
///
/// # Safety
/// `c` is NULL or a pointer from [`sonnplan_client_open`] not yet closed.
unsafe fn client_mut<'a>(c: *mut SonnplanClient) -> Result<&'a mut SonnplanClient, Failure> {
    let Some(c) = (unsafe { c.as_mut() }) else {
        return fail(SONNPLAN_E_NULL_ARGUMENT, "client is NULL");
    };
    if c.thread != thread_id() {
        return fail(
            SONNPLAN_E_WRONG_THREAD,
            "this client was opened on another thread; iceoryx2 ports are not thread-safe: open one client per thread",
        );
    }
    Ok(c)
}

fn timeout_of(timeout_us: u64) -> Result<Duration, Failure> {
    if timeout_us == 0 {
        return fail(
            SONNPLAN_E_BAD_ARGUMENT,
            "timeout_us is 0; give the time to wait for the response (e.g. 1000000)",
        );
    }
    Ok(Duration::from_micros(timeout_us))
}

/// Fills `*out` with the defaults: event wait, notify the server, try once,
/// iceoryx2 built-in config. Any thread.
///
/// # Safety
/// `out` is NULL (then nothing happens) or points to writable options.
#[no_mangle]
pub unsafe extern "C" fn sonnplan_client_options_default(out: *mut SonnplanClientOptions) {
    if !out.is_null() {
        unsafe {
            out.write(SonnplanClientOptions {
                wait: SONNPLAN_CLIENT_WAIT_EVENT,
                notify_server: 1,
                connect_timeout_ms: 0,
                reserved: 0,
                iceoryx2_config: std::ptr::null(),
            })
        };
    }
}

/// Connects to the planning service under `prefix` (NULL = `"sonnplan/"`)
/// with `opts` (NULL = defaults). Returns the client, or NULL with the reason
/// in [`sonnplan_last_error`] (`SONNPLAN_E_NOT_FOUND` when no server runs
/// under the prefix). Any thread; the client then belongs to this thread.
///
/// # Safety
/// `prefix` and `opts.iceoryx2_config` are NULL or NUL-terminated strings;
/// `opts` is NULL or points to options.
#[no_mangle]
pub unsafe extern "C" fn sonnplan_client_open(
    prefix: *const c_char,
    opts: *const SonnplanClientOptions,
) -> *mut SonnplanClient {
    let mut out = std::ptr::null_mut();
    guard(|| {
        let text = |p: *const c_char, what: &str| -> Result<Option<String>, Failure> {
            if p.is_null() {
                return Ok(None);
            }
            match unsafe { CStr::from_ptr(p) }.to_str() {
                Ok(s) => Ok(Some(s.to_string())),
                Err(_) => fail(SONNPLAN_E_BAD_ARGUMENT, format!("{what} is not UTF-8")),
            }
        };
        let o = match unsafe { opts.as_ref() } {
            Some(o) => *o,
            None => {
                let mut d = std::mem::MaybeUninit::uninit();
                unsafe {
                    sonnplan_client_options_default(d.as_mut_ptr());
                    d.assume_init()
                }
            }
        };
        let wait = match o.wait {
            SONNPLAN_CLIENT_WAIT_EVENT => ClientWait::Event,
            SONNPLAN_CLIENT_WAIT_SPIN => ClientWait::Spin,
            w => {
                return fail(
                    SONNPLAN_E_BAD_ARGUMENT,
                    format!(
                        "wait = {w}; use SONNPLAN_CLIENT_WAIT_EVENT or SONNPLAN_CLIENT_WAIT_SPIN"
                    ),
                )
            }
        };
        let copts = ClientOptions {
            prefix: text(prefix, "prefix")?
                .unwrap_or_else(|| sonnplan_ipc::names::DEFAULT_PREFIX.into()),
            wait,
            notify_server: o.notify_server != 0,
            iceoryx2_config: text(o.iceoryx2_config, "iceoryx2_config")?.map(Into::into),
        };
        let client = if o.connect_timeout_ms == 0 {
            Client::connect(copts)
        } else {
            Client::connect_wait(copts, Duration::from_millis(o.connect_timeout_ms.into()))
        }
        .map_err(from_client_error)?;
        out = Box::into_raw(Box::new(SonnplanClient {
            client,
            thread: thread_id(),
        }));
        Ok(())
    });
    out
}

/// Plans `start` → `goal` (`dof` joints each, rad) with `n_obstacles`
/// request-time obstacles (`FLAG_OBSTACLES` is added when `n_obstacles > 0`),
/// `flags` (`SONNPLAN_FLAG_*`), the service's time budget `deadline_us`, and
/// waits up to `timeout_us` for the answer. On `SONNPLAN_E_OK`, `*out_response`
/// holds the response: its fields up to `duration_s`, `waypoints[..n_waypoints]`,
/// `times[..n_waypoints]` and `blends[..n_waypoints]` are copied once from shared memory; rows from
/// `n_waypoints` on are left as they were. Only on the client's thread.
///
/// # Safety
/// `client` is from [`sonnplan_client_open`]; `start`, `goal` point to `dof`
/// floats; `obstacles` to `n_obstacles` obstacles (may be NULL if 0);
/// `out_response` to a writable, 8-byte aligned `SonnplanPlanResponse`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn sonnplan_plan(
    client: *mut SonnplanClient,
    start: *const f32,
    goal: *const f32,
    dof: u32,
    obstacles: *const Obstacle,
    n_obstacles: u32,
    flags: u32,
    deadline_us: u32,
    timeout_us: u64,
    out_response: *mut PlanResponse,
) -> i32 {
    guard(|| {
        let c = unsafe { client_mut(client) }?;
        if start.is_null() || goal.is_null() || out_response.is_null() {
            return fail(
                SONNPLAN_E_NULL_ARGUMENT,
                "start, goal and out_response must not be NULL",
            );
        }
        if dof == 0 || dof as usize > MAX_DOF {
            return fail(
                SONNPLAN_E_BAD_ARGUMENT,
                format!("dof = {dof}; give 1..={MAX_DOF} joints"),
            );
        }
        if n_obstacles as usize > MAX_OBSTACLES {
            return fail(
                SONNPLAN_E_BAD_ARGUMENT,
                format!("{n_obstacles} obstacles; a request carries at most {MAX_OBSTACLES}"),
            );
        }
        if n_obstacles > 0 && obstacles.is_null() {
            return fail(
                SONNPLAN_E_NULL_ARGUMENT,
                "obstacles is NULL but n_obstacles > 0",
            );
        }
        let timeout = timeout_of(timeout_us)?;
        let n = dof as usize;
        let mut req = PlanRequest::new(
            c.client.next_id(),
            unsafe { std::slice::from_raw_parts(start, n) },
            unsafe { std::slice::from_raw_parts(goal, n) },
            deadline_us,
        );
        req.flags = flags | if n_obstacles > 0 { FLAG_OBSTACLES } else { 0 };
        req.n_obstacles = n_obstacles;
        if n_obstacles > 0 {
            let obs = unsafe { std::slice::from_raw_parts(obstacles, n_obstacles as usize) };
            req.obstacles[..obs.len()].copy_from_slice(obs);
        }
        c.client
            .request_with(&req, timeout, |r| unsafe { copy_response(r, out_response) })
            .map_err(from_client_error)
    })
}

/// Bytes of `PlanResponse` before `waypoints`: the scalar fields.
const RESPONSE_HEADER: usize = std::mem::offset_of!(PlanResponse, waypoints);

/// Copies the scalar fields and the used rows of `r` into `out` (raw pointer
/// writes: the caller's memory need not be initialised).
///
/// # Safety
/// `out` points to a writable, aligned `PlanResponse`.
unsafe fn copy_response(r: &PlanResponse, out: *mut PlanResponse) {
    let n = (r.n_waypoints as usize).min(MAX_WAYPOINTS);
    unsafe {
        std::ptr::copy_nonoverlapping(
            (r as *const PlanResponse).cast::<u8>(),
            out.cast::<u8>(),
            RESPONSE_HEADER,
        );
        std::ptr::copy_nonoverlapping(
            addr_of!(r.waypoints).cast::<[f32; MAX_DOF]>(),
            addr_of_mut!((*out).waypoints).cast::<[f32; MAX_DOF]>(),
            n,
        );
        std::ptr::copy_nonoverlapping(
            addr_of!(r.times).cast::<f32>(),
            addr_of_mut!((*out).times).cast::<f32>(),
            n,
        );
        std::ptr::copy_nonoverlapping(
            addr_of!(r.blends).cast::<f32>(),
            addr_of_mut!((*out).blends).cast::<f32>(),
            n,
        );
    }
}

/// The timed trajectory of `response` (from [`sonnplan_plan`]), or the failure.
///
/// # Safety
/// `response` is NULL or points to a readable `PlanResponse`.
unsafe fn trajectory_of<'a>(
    response: *const PlanResponse,
) -> Result<sonnplan_ipc::trajectory::Trajectory<'a>, Failure> {
    let Some(r) = (unsafe { response.as_ref() }) else {
        return fail(SONNPLAN_E_NULL_ARGUMENT, "response is NULL");
    };
    sonnplan_ipc::trajectory::Trajectory::from_response(r)
        .or_else(|e| fail(SONNPLAN_E_BAD_ARGUMENT, e.to_string()))
}

/// Samples the timed trajectory of `response` at `t` (s from the start):
/// writes `dof` positions (rad) to `q` and, where not NULL, velocities
/// (rad/s) to `qd` and accelerations (rad/s²) to `qdd`. Before 0 the start,
/// from the end on the goal, at rest. `SONNPLAN_E_BAD_ARGUMENT` if the
/// response is not OK or not timed. Any thread; allocates nothing.
///
/// # Safety
/// `response` points to a `PlanResponse` filled by [`sonnplan_plan`]; `q`
/// (and `qd`, `qdd` unless NULL) to `dof` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn sonnplan_trajectory_sample(
    response: *const PlanResponse,
    t: f64,
    q: *mut f64,
    qd: *mut f64,
    qdd: *mut f64,
) -> i32 {
    guard(|| {
        if q.is_null() {
            return fail(SONNPLAN_E_NULL_ARGUMENT, "q is NULL");
        }
        let tr = unsafe { trajectory_of(response) }?;
        let s = tr.sample(t);
        let dof = tr.dof();
        for (out, v) in [(q, &s.q), (qd, &s.qd), (qdd, &s.qdd)] {
            if !out.is_null() {
                unsafe { std::ptr::copy_nonoverlapping(v.as_ptr(), out, dof) };
            }
        }
        Ok(())
    })
}

/// Writes the duration (s) of the timed trajectory of `response` to `*out`
/// (in double precision from its times and blends). Any thread.
///
/// # Safety
/// `response` as for [`sonnplan_trajectory_sample`]; `out` a writable double.
#[no_mangle]
pub unsafe extern "C" fn sonnplan_trajectory_duration(
    response: *const PlanResponse,
    out: *mut f64,
) -> i32 {
    guard(|| {
        if out.is_null() {
            return fail(SONNPLAN_E_NULL_ARGUMENT, "out is NULL");
        }
        let tr = unsafe { trajectory_of(response) }?;
        unsafe { *out = tr.duration() };
        Ok(())
    })
}

/// Asks the service for its state and counters, waits up to `timeout_us`.
/// Only on the client's thread.
///
/// # Safety
/// `client` is from [`sonnplan_client_open`]; `out` points to a writable
/// `SonnplanStatusResponse`.
#[no_mangle]
pub unsafe extern "C" fn sonnplan_status(
    client: *mut SonnplanClient,
    timeout_us: u64,
    out: *mut StatusResponse,
) -> i32 {
    guard(|| {
        let c = unsafe { client_mut(client) }?;
        if out.is_null() {
            return fail(SONNPLAN_E_NULL_ARGUMENT, "out is NULL");
        }
        let s = c
            .client
            .status(timeout_of(timeout_us)?)
            .map_err(from_client_error)?;
        unsafe { out.write(s) };
        Ok(())
    })
}

/// Closes the client and frees it; NULL is a no-op. Only on the client's
/// thread (from another, `SONNPLAN_E_WRONG_THREAD` and the client stays open).
///
/// # Safety
/// `client` is NULL or from [`sonnplan_client_open`] and not closed before.
#[no_mangle]
pub unsafe extern "C" fn sonnplan_client_close(client: *mut SonnplanClient) -> i32 {
    if client.is_null() {
        return SONNPLAN_E_OK;
    }
    guard(|| {
        unsafe { client_mut(client) }?;
        drop(unsafe { Box::from_raw(client) });
        Ok(())
    })
}

/// Message of the last failed call on this thread (empty if none): valid
/// until the next failing call on this thread. Any thread.
#[no_mangle]
pub extern "C" fn sonnplan_last_error() -> *const c_char {
    static EMPTY: &CStr = c"";
    LAST_ERROR
        .try_with(|l| l.borrow().1.as_ptr().cast::<c_char>())
        .unwrap_or(EMPTY.as_ptr())
}

/// Code of the last failed call on this thread (`SONNPLAN_E_OK` if none). Any thread.
#[no_mangle]
pub extern "C" fn sonnplan_last_error_code() -> i32 {
    LAST_ERROR
        .try_with(|l| l.borrow().0)
        .unwrap_or(SONNPLAN_E_OK)
}

fn names(all: impl Iterator<Item = &'static str>) -> Vec<CString> {
    all.map(|n| CString::new(n).expect("names have no NUL"))
        .collect()
}

/// Name of a `SonnplanStatus` value (`"OK"`, `"NO_PATH"`, ...; `"UNKNOWN"`
/// for others), a static string. Any thread.
#[no_mangle]
pub extern "C" fn sonnplan_status_name(status: u32) -> *const c_char {
    static N: OnceLock<Vec<CString>> = OnceLock::new();
    let n = N.get_or_init(|| names(Status::ALL.iter().map(|s| s.name())));
    n.get(status as usize)
        .map(|s| s.as_ptr())
        .unwrap_or(c"UNKNOWN".as_ptr())
}

/// Name of a `SonnplanDetail` value (`"NONE"`, `"FLAG_COMBINATION"`, ...;
/// `"UNKNOWN"` for others), a static string. Any thread.
#[no_mangle]
pub extern "C" fn sonnplan_detail_name(detail: u32) -> *const c_char {
    static N: OnceLock<Vec<CString>> = OnceLock::new();
    let n = N.get_or_init(|| names(Detail::ALL.iter().map(|(_, n)| *n)));
    n.get(detail as usize)
        .map(|s| s.as_ptr())
        .unwrap_or(c"UNKNOWN".as_ptr())
}
