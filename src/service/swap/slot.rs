//! The lock-free slot between the loader thread and the request loop: a
//! mailbox the loader puts a ready graph in, a graveyard the request loop
//! hands the replaced one back through, and the counters of the swaps. The
//! request loop's end is [`SwapHandle`]; it only exchanges pointers.

use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use sonnplan_ipc::SwapState;

use crate::service::planner::Planner;
#[cfg(test)]
use crate::service::planner::PlannerInfo;
#[cfg(test)]
use sonnplan_ipc::{PlanRequest, PlanResponse};

/// A planner handed between the loader and the request loop.
pub(super) struct Ready {
    pub(super) planner: Box<dyn Planner>,
    pub(super) path: String,
    pub(super) version: u64,
    pub(super) checksum: u64,
    pub(super) published_unix_ns: u64,
}

/// State shared by the request loop and the loader thread.
pub(super) struct Shared {
    /// Loader → request loop: the next graph (null = none).
    pub(super) mailbox: AtomicPtr<Ready>,
    /// Request loop → loader: the replaced graph, to be dropped there.
    pub(super) graveyard: AtomicPtr<Ready>,
    /// Set when the handle is dropped: the loader ends.
    pub(super) stop: AtomicBool,
    pub(super) active_version: AtomicU64,
    active_checksum: AtomicU64,
    swaps: AtomicU64,
    last_pause_ns: AtomicU64,
    max_pause_ns: AtomicU64,
    last_pub_to_active_ns: AtomicU64,
    /// The loader's part of the state (refusals, notices, loading version).
    pub(super) loader_view: Mutex<SwapState>,
}

impl Shared {
    /// Empty slots; `version` and `checksum` of the graph served at start.
    pub(super) fn new(version: u64, checksum: u64) -> Self {
        Shared {
            mailbox: AtomicPtr::new(std::ptr::null_mut()),
            graveyard: AtomicPtr::new(std::ptr::null_mut()),
            stop: AtomicBool::new(false),
            active_version: AtomicU64::new(version),
            active_checksum: AtomicU64::new(checksum),
            swaps: AtomicU64::new(0),
            last_pause_ns: AtomicU64::new(0),
            max_pause_ns: AtomicU64::new(0),
            last_pub_to_active_ns: AtomicU64::new(0),
            loader_view: Mutex::new(SwapState::default()),
        }
    }
}

// SAFETY of the raw pointers: each non-null pointer in `mailbox`/`graveyard`
// is a `Box<Ready>` owned by the slot; whoever swaps it out owns it. `Ready`
// is `Send` (planners are `Send`), so moving it across threads is sound.
impl Drop for Shared {
    fn drop(&mut self) {
        for slot in [&self.mailbox, &self.graveyard] {
            let p = slot.swap(std::ptr::null_mut(), Ordering::Acquire);
            if !p.is_null() {
                // SAFETY: see above; we are the last owner.
                drop(unsafe { Box::from_raw(p) });
            }
        }
    }
}

fn now_unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// The request loop's end of hot swap. Held by the [`crate::service::Server`].
pub struct SwapHandle {
    shared: Arc<Shared>,
    /// A replaced graph not yet taken by the loader (graveyard was full).
    retire: Option<Box<Ready>>,
    /// Last status snapshot of the loader's view (used when its lock is busy).
    cached: SwapState,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl SwapHandle {
    /// The request loop's end of `shared`; `thread` (the loader) is joined on drop.
    pub(super) fn new(shared: Arc<Shared>, thread: Option<std::thread::JoinHandle<()>>) -> Self {
        SwapHandle {
            shared,
            retire: None,
            cached: SwapState::default(),
            thread,
        }
    }

    /// Swaps in a ready graph, if one is waiting. Called by the request loop
    /// between two requests. Cost when nothing waits: one atomic load.
    /// When a graph waits: two pointer exchanges, no allocation, no free.
    #[inline]
    pub fn maybe_swap(&mut self, planner: &mut Box<dyn Planner>, path: &mut String) {
        if self.retire.is_some() {
            self.try_retire();
            if self.retire.is_some() {
                // The loader has not taken the last old graph yet: swap later,
                // so the request loop never has to free one itself.
                return;
            }
        }
        if self.shared.mailbox.load(Ordering::Relaxed).is_null() {
            return;
        }
        self.swap_now(planner, path);
    }

    #[cold]
    fn swap_now(&mut self, planner: &mut Box<dyn Planner>, path: &mut String) {
        let t0 = Instant::now();
        let p = self
            .shared
            .mailbox
            .swap(std::ptr::null_mut(), Ordering::Acquire);
        if p.is_null() {
            return;
        }
        // SAFETY: a non-null mailbox pointer is an owned `Box<Ready>` (see `Shared`).
        let mut ready = unsafe { Box::from_raw(p) };
        std::mem::swap(planner, &mut ready.planner);
        std::mem::swap(path, &mut ready.path);
        let published = ready.published_unix_ns;
        self.shared
            .active_version
            .store(ready.version, Ordering::Release);
        self.shared
            .active_checksum
            .store(ready.checksum, Ordering::Relaxed);
        // `ready` now holds the old graph: hand it back to the loader.
        self.retire = Some(ready);
        self.try_retire();
        let s = &self.shared;
        let pause = t0.elapsed().as_nanos() as u64;
        s.swaps.fetch_add(1, Ordering::Relaxed);
        s.last_pause_ns.store(pause, Ordering::Relaxed);
        s.max_pause_ns.fetch_max(pause, Ordering::Relaxed);
        if published != 0 {
            let d = now_unix_ns().saturating_sub(published);
            s.last_pub_to_active_ns.store(d, Ordering::Relaxed);
        }
    }

    fn try_retire(&mut self) {
        if let Some(r) = self.retire.take() {
            let p = Box::into_raw(r);
            // On failure `compare_exchange` returns the slot's occupant, not
            // ours: keep our own `p`.
            if self
                .shared
                .graveyard
                .compare_exchange(
                    std::ptr::null_mut(),
                    p,
                    Ordering::Release,
                    Ordering::Relaxed,
                )
                .is_err()
            {
                // SAFETY: `p` came from `Box::into_raw` just above and was not stored.
                self.retire = Some(unsafe { Box::from_raw(p) });
            }
        }
    }

    /// The swap state for a status answer (`active_path` = the served path).
    pub fn fill(&mut self, out: &mut SwapState, active_path: &str) {
        if let Ok(v) = self.shared.loader_view.try_lock() {
            self.cached = *v;
        }
        *out = self.cached;
        overlay(&self.shared, out);
        out.set_active_path(active_path);
    }
}

/// The request loop's counters over `out`.
pub(super) fn overlay(s: &Shared, out: &mut SwapState) {
    out.active_version = s.active_version.load(Ordering::Acquire);
    out.active_checksum = s.active_checksum.load(Ordering::Relaxed);
    out.swaps = s.swaps.load(Ordering::Relaxed);
    out.last_swap_pause_ns = s.last_pause_ns.load(Ordering::Relaxed);
    out.max_swap_pause_ns = s.max_pause_ns.load(Ordering::Relaxed);
    out.last_publish_to_active_ns = s.last_pub_to_active_ns.load(Ordering::Relaxed);
}

impl Drop for SwapHandle {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{allocs, frees, CountingAlloc};

    /// Counts allocations and frees of the current thread (other tests run
    /// on other threads and are not counted).
    #[global_allocator]
    static A: CountingAlloc = CountingAlloc;

    fn events() -> u64 {
        allocs() + frees()
    }

    /// A planner that owns heap memory (so a free in the request loop would show).
    struct Fake(#[allow(dead_code)] Vec<u8>, u64);
    impl Planner for Fake {
        fn info(&self) -> PlannerInfo {
            PlannerInfo {
                version: self.1,
                ..Default::default()
            }
        }
        fn plan(&mut self, _: &PlanRequest, _: Instant, _: &mut PlanResponse) {}
    }

    fn detached() -> SwapHandle {
        SwapHandle::new(Arc::new(Shared::new(1, 0)), None)
    }

    fn offer(h: &SwapHandle, v: u64) {
        let r = Box::new(Ready {
            planner: Box::new(Fake(vec![0; 4096], v)),
            path: format!("/g/graph-v{v:06}.sonn"),
            version: v,
            checksum: v,
            published_unix_ns: 0,
        });
        assert!(h
            .shared
            .mailbox
            .swap(Box::into_raw(r), Ordering::AcqRel)
            .is_null());
    }

    fn take_graveyard(h: &SwapHandle) -> Option<Box<Ready>> {
        let p = h
            .shared
            .graveyard
            .swap(std::ptr::null_mut(), Ordering::Acquire);
        (!p.is_null()).then(|| unsafe { Box::from_raw(p) })
    }

    #[test]
    fn swap_neither_allocates_nor_frees_in_the_request_loop() {
        let mut h = detached();
        let mut planner: Box<dyn Planner> = Box::new(Fake(vec![0; 4096], 1));
        let mut path = String::from("/g/graph-v000001.sonn");
        let before = events();
        h.maybe_swap(&mut planner, &mut path); // nothing waiting
        assert_eq!(events(), before);
        offer(&h, 2);
        let before = events();
        h.maybe_swap(&mut planner, &mut path);
        assert_eq!(events(), before, "the swap allocated or freed");
        assert_eq!(planner.info().version, 2);
        assert_eq!(path, "/g/graph-v000002.sonn");
        assert_eq!(h.shared.active_version.load(Ordering::Relaxed), 2);
        assert_eq!(h.shared.swaps.load(Ordering::Relaxed), 1);
        // The old planner went to the loader's side, not dropped here.
        let old = take_graveyard(&h).expect("old graph handed back");
        assert_eq!(old.planner.info().version, 1);
        assert_eq!(old.path, "/g/graph-v000001.sonn");
    }

    #[test]
    fn a_full_graveyard_defers_the_next_swap_instead_of_freeing() {
        let mut h = detached();
        let mut planner: Box<dyn Planner> = Box::new(Fake(vec![], 1));
        let mut path = String::new();
        offer(&h, 2);
        h.maybe_swap(&mut planner, &mut path);
        offer(&h, 3);
        // v2's predecessor still sits in the graveyard (loader busy).
        h.maybe_swap(&mut planner, &mut path);
        assert_eq!(planner.info().version, 3, "swapped, old one kept aside");
        assert!(h.retire.is_some());
        offer(&h, 4);
        h.maybe_swap(&mut planner, &mut path);
        assert_eq!(
            planner.info().version,
            3,
            "deferred while one is kept aside"
        );
        assert_eq!(take_graveyard(&h).unwrap().planner.info().version, 1);
        h.maybe_swap(&mut planner, &mut path);
        assert_eq!(planner.info().version, 4);
        let mut st = SwapState::default();
        h.fill(&mut st, &path);
        assert_eq!((st.active_version, st.swaps), (4, 3));
    }
}
