//! Real-time deployment of the serving thread (`[realtime]`, `sonnplan serve
//! --cpu N --mlock --rt-priority P`): the request loop pinned to one CPU with
//! every other thread of the service kept off it, all memory locked and
//! faulted in before the first request, and a `SCHED_FIFO` priority.
//!
//! Order matters, because a thread inherits its creator's CPU mask and
//! scheduling policy: [`Realtime::prepare`] (before any thread is started)
//! checks the priority is permitted and moves the process off the serving CPU;
//! [`Realtime::enter`] (on the serving thread, after the loader started and
//! every mapping exists) pins it, locks memory and raises its priority.

use thiserror::Error;

/// Keeps large allocations (a graph's private copy, the planner's per-graph
/// buffers) in mappings of their own, returned to the system when freed:
/// glibc otherwise raises its mmap threshold after the first large free and
/// serves the next graph's buffers from the heap, so resident memory grows a
/// little with every swap. Call once, before serving.
pub fn steady_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes allocator settings; called before the
    // service's threads start.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 256 * 1024);
    }
}

pub use super::config::RealtimeSettings;

/// Why a real-time setting could not be applied.
#[derive(Debug, Error)]
pub enum RealtimeError {
    /// The CPU is not one this process may run on.
    #[error("--cpu {cpu}: this process may run on CPUs {allowed} only; pick one of them")]
    NoSuchCpu {
        /// The CPU asked for.
        cpu: i64,
        /// The CPUs allowed (`taskset -p` of this process).
        allowed: String,
    },
    /// Pinning would leave the loader and the other threads no CPU.
    #[error("--cpu {0}: it is the only CPU this process may use, so the loader would share it with the serving thread; allow a second CPU (taskset) or do not pin")]
    OnlyCpu(i64),
    /// `sched_setaffinity` / `sched_getaffinity` failed.
    #[error("cannot set the CPU affinity: {0}")]
    Affinity(#[source] std::io::Error),
    /// The priority is out of range.
    #[error("--rt-priority {0}: SCHED_FIFO priorities are 1..=99 (0 = normal scheduling)")]
    PriorityRange(u32),
    /// The kernel refused `SCHED_FIFO` (no `CAP_SYS_NICE`, `RLIMIT_RTPRIO` too low).
    #[error("--rt-priority {prio}: SCHED_FIFO is not permitted here ({source}); run as root, grant CAP_SYS_NICE (`setcap cap_sys_nice+ep sonnplan`) or raise RLIMIT_RTPRIO (`ulimit -r {prio}`, limits.conf `rtprio`), or drop the option")]
    Priority {
        /// The priority asked for.
        prio: u32,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// `mlockall` failed (`RLIMIT_MEMLOCK` too low, or out of memory).
    #[error("--mlock: mlockall failed ({0}); raise RLIMIT_MEMLOCK (`ulimit -l unlimited`, limits.conf `memlock`) or run as root, or drop the option")]
    Lock(#[source] std::io::Error),
}

/// What [`Realtime::prepare`] set up, for [`Realtime::enter`].
#[derive(Debug)]
pub struct Realtime {
    settings: RealtimeSettings,
}

fn allowed_cpus() -> Result<libc::cpu_set_t, RealtimeError> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; the call fills it.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::sched_getaffinity(0, std::mem::size_of_val(&set), &mut set) };
    if r != 0 {
        return Err(RealtimeError::Affinity(std::io::Error::last_os_error()));
    }
    Ok(set)
}

fn set_cpus(set: &libc::cpu_set_t) -> Result<(), RealtimeError> {
    // pid 0 = the calling thread (threads it starts later inherit the mask).
    // SAFETY: `set` is a valid cpu_set_t of the size given.
    let r = unsafe { libc::sched_setaffinity(0, std::mem::size_of_val(set), set) };
    if r != 0 {
        return Err(RealtimeError::Affinity(std::io::Error::last_os_error()));
    }
    Ok(())
}

fn cpus_of(set: &libc::cpu_set_t) -> Vec<usize> {
    (0..libc::CPU_SETSIZE as usize)
        // SAFETY: `i` is below CPU_SETSIZE.
        .filter(|&i| unsafe { libc::CPU_ISSET(i, set) })
        .collect()
}

fn set_policy(policy: libc::c_int, prio: u32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: prio as libc::c_int,
    };
    // SAFETY: plain call on the calling thread with a valid param.
    let r = unsafe { libc::pthread_setschedparam(libc::pthread_self(), policy, &param) };
    if r != 0 {
        return Err(std::io::Error::from_raw_os_error(r));
    }
    Ok(())
}

impl Realtime {
    /// Checks the settings and prepares the process, on the main thread
    /// before any other thread is started: the priority is tried (and
    /// dropped again) so a refusal comes before anything is loaded, and the
    /// thread's CPU mask becomes "all allowed but the serving CPU", which the
    /// loader, the load workers and every later thread inherit.
    pub fn prepare(settings: &RealtimeSettings) -> Result<Realtime, RealtimeError> {
        let prio = settings.rt_priority;
        if prio > 99 {
            return Err(RealtimeError::PriorityRange(prio));
        }
        if prio > 0 {
            set_policy(libc::SCHED_FIFO, prio)
                .map_err(|source| RealtimeError::Priority { prio, source })?;
            // Back to normal until `enter`: threads started meanwhile would
            // inherit SCHED_FIFO.
            set_policy(libc::SCHED_OTHER, 0).map_err(RealtimeError::Affinity)?;
        }
        if settings.cpu >= 0 {
            let cpu = settings.cpu;
            let mut set = allowed_cpus()?;
            let allowed = cpus_of(&set);
            if !allowed.contains(&(cpu as usize)) {
                return Err(RealtimeError::NoSuchCpu {
                    cpu,
                    allowed: format!("{allowed:?}"),
                });
            }
            if allowed.len() < 2 {
                return Err(RealtimeError::OnlyCpu(cpu));
            }
            // SAFETY: `cpu` is below CPU_SETSIZE (it is in the allowed set).
            unsafe { libc::CPU_CLR(cpu as usize, &mut set) };
            set_cpus(&set)?;
        }
        Ok(Realtime {
            settings: settings.clone(),
        })
    }

    /// On the serving thread, after every other thread started and before the
    /// first request: pins it to the serving CPU, locks and faults in all
    /// memory, and switches it to `SCHED_FIFO`.
    pub fn enter(&self) -> Result<(), RealtimeError> {
        let s = &self.settings;
        if s.cpu >= 0 {
            // SAFETY: a zeroed cpu_set_t is empty; `cpu` was checked in `prepare`.
            let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
            unsafe { libc::CPU_SET(s.cpu as usize, &mut set) };
            set_cpus(&set)?;
        }
        if s.mlock {
            // SAFETY: plain call; MCL_FUTURE also locks graphs loaded later
            // (faulted in on the loader thread, not here).
            if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
                return Err(RealtimeError::Lock(std::io::Error::last_os_error()));
            }
        }
        if s.rt_priority > 0 {
            set_policy(libc::SCHED_FIFO, s.rt_priority).map_err(|source| {
                RealtimeError::Priority {
                    prio: s.rt_priority,
                    source,
                }
            })?;
        }
        Ok(())
    }

    /// A line for the log: what is in force.
    pub fn describe(&self) -> String {
        let s = &self.settings;
        format!(
            "serving thread: cpu {}, memory {}, scheduling {}",
            if s.cpu >= 0 {
                s.cpu.to_string()
            } else {
                "any".into()
            },
            if s.mlock { "locked" } else { "pageable" },
            if s.rt_priority > 0 {
                format!("SCHED_FIFO {}", s.rt_priority)
            } else {
                "normal".into()
            }
        )
    }
}
