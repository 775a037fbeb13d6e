//! The runner on the real monotonic clock. Nothing here asserts on how long anything took:
//! only ordering facts (a sleep to a deadline never returns before it) and count consistency.

use ddwmr_core::runtime::executor::Status;
use ddwmr_core::{Clock, ControllerKind, OverrunPolicy, Reason, Scenario, SimConfig, Task, TickInfo};
use ddwmr_rt::privileges::{ErrnoName, Grant};
use ddwmr_rt::{MonotonicClock, RtGuard, RtOptions, RtStatus, RunConfig};

#[test]
fn clock_is_monotonic_and_sleeps_reach_their_deadline() {
    let mut c = MonotonicClock;
    let mut last = c.now_ns();
    for _ in 0..1000 {
        let now = c.now_ns();
        assert!(now >= last);
        last = now;
    }
    for step in [0, 1, 1_000, 50_000] {
        let deadline = c.now_ns() + step;
        c.sleep_until_ns(deadline);
        assert!(c.now_ns() >= deadline);
    }
    // A deadline in the past returns at once (and still satisfies the contract).
    let now = c.now_ns();
    c.sleep_until_ns(now.saturating_sub(1_000_000));
    assert!(c.now_ns() >= now);
}

struct Count(u64, u64);

impl Task for Count {
    fn run(&mut self, t: &TickInfo) {
        assert!(t.wake_ns >= t.release_ns, "woke before the release");
        self.0 += 1;
    }
    fn safe_state(&mut self) {
        self.1 += 1;
    }
}

#[test]
fn counts_agree_for_every_policy() {
    for policy in [OverrunPolicy::Skip, OverrunPolicy::CatchUp, OverrunPolicy::Fault] {
        let cfg = RunConfig { rt: RtOptions::none(), ..RunConfig::new(5_000.0, 0.05, policy).unwrap() };
        assert_eq!(cfg.ticks, 250);
        let mut task = Count(0, 0);
        let r = ddwmr_rt::run(&cfg, &mut task).unwrap();
        assert!(r.consistent(), "{r:?}");
        assert_eq!(r.counters.run, task.0);
        assert_eq!((r.period_ns, r.ticks_planned), (200_000, 250));
        match r.status {
            Status::Completed => assert_eq!((r.counters.scheduled, task.1), (250, 0)),
            Status::Faulted { .. } => assert_eq!((policy, task.1), (OverrunPolicy::Fault, 1)),
        }
        assert!(r.elapsed_ns > 0 && r.achieved_rate_hz > 0.0);
        assert_eq!(r.rt, RtStatus::default());
        assert!(r.warning().is_none());
    }
}

#[test]
fn closed_loop_runs_and_stays_out_of_the_safe_state() {
    let sim = SimConfig::paper(ControllerKind::Switched, 10_000.0);
    let mut task = ddwmr_rt::simulated_loop(&sim, &Scenario::nominal(), 0.005).unwrap();
    let cfg = RunConfig::new(10_000.0, 0.1, OverrunPolicy::Skip).unwrap();
    let r = ddwmr_rt::run(&cfg, &mut task).unwrap();
    assert!(r.consistent());
    assert_eq!(task.tick(), r.counters.run);
    assert_eq!(task.io().tick(), r.counters.run);
    assert_eq!(task.safe_cause(), None);
    // Whatever was granted, the warning is one line and names what was refused.
    if let Some(w) = r.warning() {
        let text = w.to_string();
        assert!(!text.contains('\n') && text.starts_with("real-time privileges not granted ("));
    }
}

#[test]
fn privileges_are_given_back() {
    // SAFETY-free check through the public API: after the guard drops, the thread is back on
    // its previous scheduler whether or not SCHED_FIFO was granted.
    #[allow(unsafe_code)]
    let policy = || unsafe { libc::sched_getscheduler(0) } & !libc::SCHED_RESET_ON_FORK;
    let before = policy();
    {
        let g = RtGuard::acquire(&RtOptions { lock_memory: false, ..RtOptions::default() });
        if g.status().sched_fifo == Grant::Granted {
            assert_eq!(policy(), libc::SCHED_FIFO);
        }
        assert_eq!(g.status().fifo_priority, ddwmr_rt::privileges::DEFAULT_FIFO_PRIORITY);
    }
    assert_eq!(policy(), before);
    let none = RtGuard::acquire(&RtOptions::none());
    assert_eq!(*none.status(), RtStatus::default());
}

#[test]
fn warning_text() {
    let s = RtStatus {
        memory_lock: Grant::Denied(libc::ENOMEM),
        sched_fifo: Grant::Denied(libc::EPERM),
        fifo_priority: 80,
        timer_slack: Grant::Granted,
    };
    let w = s.warning().unwrap().to_string();
    assert!(w.starts_with("real-time privileges not granted (mlockall: ENOMEM, SCHED_FIFO: EPERM); "), "{w}");
    assert!(!w.contains('\n'));
    assert!(RtStatus { memory_lock: Grant::Granted, ..Default::default() }.warning().is_none());
    assert_eq!(ErrnoName(12345).to_string(), "errno 12345");
    assert_eq!(Grant::Denied(libc::EPERM).to_string(), "denied (EPERM)");
}

#[test]
fn config_errors() {
    assert_eq!(RunConfig::new(0.0, 1.0, OverrunPolicy::Skip).unwrap_err().param, "rate_hz");
    assert_eq!(RunConfig::new(1e3, -1.0, OverrunPolicy::Skip).unwrap_err().reason, Reason::Negative);
    assert_eq!(RunConfig::new(1e3, f64::NAN, OverrunPolicy::Skip).unwrap_err().reason, Reason::NotFinite);
    let mut cfg = RunConfig::new(1e3, 0.01, OverrunPolicy::Skip).unwrap();
    cfg.compute_bin_ns = 0;
    assert_eq!(ddwmr_rt::run(&cfg, &mut Count(0, 0)).unwrap_err().param, "histogram.bin_width_ns");
    let sim = SimConfig::paper(ControllerKind::Switched, 10_000.0);
    assert_eq!(
        ddwmr_rt::simulated_loop(&sim, &Scenario::nominal(), 0.0).unwrap_err().param,
        "watchdog.timeout_s"
    );
}
