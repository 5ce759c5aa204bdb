//! The counting global allocator of every test binary that includes this support module
//! (developers' rule: per-tick code allocates nothing). It counts the allocations and
//! reallocations of the calling thread and the largest size one asked for, so the harness's
//! other threads, running the binary's other tests, do not disturb a measurement.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    ALLOCATIONS.with(|c| c.set(c.get() + 1));
    LARGEST.with(|l| l.set(l.get().max(size)));
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Allocations (and reallocations) made by this thread so far.
pub fn allocations_so_far() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Allocations this thread makes while running `f`.
pub fn allocations_during(f: impl FnOnce()) -> usize {
    measure(f).1
}

/// `f`'s result, the allocations this thread makes while running it, and the largest of them
/// in bytes (0 if none).
pub fn measure<T>(f: impl FnOnce() -> T) -> (T, usize, usize) {
    let count = allocations_so_far();
    let outer_largest = LARGEST.with(|l| l.replace(0));
    let out = f();
    let largest = LARGEST.with(|l| l.replace(outer_largest.max(l.get())));
    (out, allocations_so_far() - count, largest)
}
