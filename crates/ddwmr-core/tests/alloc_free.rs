//! Proves that stepping allocates nothing: a counting global allocator wraps the system one,
//! and full 16.8 s runs of both hierarchies on all built-in scenarios (including the events'
//! rediscretisations) must leave the count unchanged after construction.
//! Own binary (harness = false) so no test-harness thread allocates concurrently.

use ddwmr_alloc_count::{allocations, assert_installed, Counting};
use ddwmr_core::{ControllerKind, MetricsAccumulator, Scenario, SimConfig, Simulation};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    // The counter must see allocations at all, or the check below proves nothing.
    assert_installed();

    let mut checked = 0;
    for name in ddwmr_core::scenario::BUILTIN {
        let scenario = Scenario::builtin(name).expect("built-in");
        for kind in [ControllerKind::Switched, ControllerKind::Average] {
            let mut sim = Simulation::new(SimConfig::paper(kind, 50_000.0), &scenario).expect("valid");
            let mut acc = MetricsAccumulator::new(2.0);
            let n = sim.ticks_for(16.8);
            let start = allocations();
            for _ in 0..n {
                let r = sim.step();
                acc.push_record(&r);
            }
            sim.reset();
            let m = acc.finish();
            let allocated = allocations() - start;
            assert_eq!(allocated, 0, "{name}/{kind:?}: {allocated} allocations during {n} steps");
            assert!(m.samples > 0);
            checked += 1;
        }
    }
    println!("alloc_free: 6 runs x 840000 steps, 0 allocations");
    println!("{checked} passed, 0 failed");
}
