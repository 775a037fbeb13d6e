//! Proves that stepping allocates nothing: a counting global allocator wraps the system one,
//! and full 16.8 s runs of both hierarchies on all built-in scenarios (including the events'
//! rediscretisations) must leave the count unchanged after construction.
//! Own binary (harness = false) so no test-harness thread allocates concurrently.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use ddwmr_core::{ControllerKind, MetricsAccumulator, Scenario, SimConfig, Simulation};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to `System` unchanged; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    // The counter must see allocations at all, or the check below proves nothing.
    let before = ALLOCS.load(Ordering::SeqCst);
    let v: Vec<u8> = Vec::with_capacity(16);
    std::hint::black_box(&v);
    assert!(ALLOCS.load(Ordering::SeqCst) > before, "counting allocator is not installed");

    let mut checked = 0;
    for name in ddwmr_core::scenario::BUILTIN {
        let scenario = Scenario::builtin(name).expect("built-in");
        for kind in [ControllerKind::Switched, ControllerKind::Average] {
            let mut sim = Simulation::new(SimConfig::paper(kind, 50_000.0), &scenario).expect("valid");
            let mut acc = MetricsAccumulator::new(2.0);
            let n = sim.ticks_for(16.8);
            let start = ALLOCS.load(Ordering::SeqCst);
            for _ in 0..n {
                let r = sim.step();
                acc.push_record(&r);
            }
            sim.reset();
            let m = acc.finish();
            let allocated = ALLOCS.load(Ordering::SeqCst) - start;
            assert_eq!(allocated, 0, "{name}/{kind:?}: {allocated} allocations during {n} steps");
            assert!(m.samples > 0);
            checked += 1;
        }
    }
    println!("alloc_free: 6 runs x 840000 steps, 0 allocations");
    println!("{checked} passed, 0 failed");
}
