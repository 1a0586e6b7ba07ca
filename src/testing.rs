//! The counting allocator of the allocation tests (this crate's unit tests and
//! `tests/no_alloc.rs`). Defined here so that both use the same one; nothing is
//! installed unless a test binary declares it `#[global_allocator]`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::thread::LocalKey;

/// Passes every call to [`System`], counting the current thread's allocations
/// (`alloc`, `realloc`) and frees: tests running on other threads are not
/// counted.
pub struct CountingAlloc;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
    static FREES: Cell<u64> = const { Cell::new(0) };
}

fn bump(n: &'static LocalKey<Cell<u64>>) {
    // `try_with`: an exiting thread frees after its thread-locals are gone.
    let _ = n.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        bump(&ALLOCS);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        bump(&FREES);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        bump(&ALLOCS);
        unsafe { System.realloc(p, l, n) }
    }
}

/// Allocations (`alloc`, `realloc`) of the current thread so far.
pub fn allocs() -> u64 {
    ALLOCS.with(|c| c.get())
}

/// Frees of the current thread so far.
pub fn frees() -> u64 {
    FREES.with(|c| c.get())
}
