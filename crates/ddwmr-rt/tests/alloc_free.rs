//! Proves that the wall-clock runner allocates nothing: a counting global allocator wraps the
//! system one, and whole real-time runs of the paper's closed loop (both hierarchies, every
//! overrun policy, privileges requested and not) must leave the count unchanged from the call
//! to `ddwmr_rt::run` to its return, taking and giving back the privileges included.
//! Own binary (harness = false) so no test-harness thread allocates concurrently.

use ddwmr_alloc_count::{allocations, assert_installed, Counting};
use ddwmr_core::{ControllerKind, OverrunPolicy, Scenario, SimConfig};
use ddwmr_rt::{RtOptions, RunConfig};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    // The counter must see allocations at all, or the check below proves nothing.
    assert_installed();

    let scenario = Scenario::load_steps();
    let mut passed = 0;
    for kind in [ControllerKind::Switched, ControllerKind::Average] {
        for policy in [OverrunPolicy::Skip, OverrunPolicy::CatchUp, OverrunPolicy::Fault] {
            for rt in [RtOptions::default(), RtOptions::none()] {
                let sim = SimConfig::paper(kind, 10_000.0);
                let mut task = ddwmr_rt::simulated_loop(&sim, &scenario, 0.005).expect("valid");
                let cfg = RunConfig { rt, ..RunConfig::new(10_000.0, 0.1, policy).expect("valid") };
                let start = allocations();
                let report = ddwmr_rt::run(&cfg, &mut task).expect("valid");
                let allocated = allocations() - start;
                assert_eq!(allocated, 0, "{kind:?}/{policy:?}: {allocated} allocations in the run");
                assert!(report.consistent(), "{report:?}");
                // Fault may stop at the first late wake-up; the others run every slot.
                assert!(report.counters.run > 0 || policy == OverrunPolicy::Fault, "{report:?}");
                passed += 1;
            }
        }
    }
    println!("alloc_free: {passed} real-time runs of up to 1000 ticks at 10 kHz, 0 allocations");
    println!("{passed} passed, 0 failed");
}
