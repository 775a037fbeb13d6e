//! The real-time runtime with a fake clock: rate-group firing through the executor, each
//! overrun policy with an injected slow tick or stalled wake-up, stopping on request, the
//! pacers (sleep, spin, hybrid) and the hybrid margin's warm-up and adaptation against
//! hand-computed values, the watchdog (measurements stopping or going invalid),
//! histogram/percentile arithmetic against hand-computed values, and the I/O-seam closed loop
//! against `Simulation`. No test reads a real clock.

use ddwmr_core::control::Measurement;
use ddwmr_core::runtime::executor::{Poll, Status};
use ddwmr_core::runtime::pacing::{
    self, Adjust, Budgeted, Margin, MarginConfig, MarginStats, Paced, Pacer, RtBudget, HYBRID_BELOW_PERIOD_NS,
};
use ddwmr_core::runtime::rates::{RateCounters, RateGroups};
use ddwmr_core::runtime::task::Outcome;
use ddwmr_core::runtime::watchdog::{is_valid, Verdict};
use ddwmr_core::{
    Actuators, Clock, Command, ControlTask, ControllerKind, Counters, Drive, Executor, ExecutorConfig,
    Histogram, ManualClock, OverrunPolicy, PlantIo, Reason, SafeCause, Scenario, Sensors, SimConfig,
    Simulation, Task, TickInfo, TickTimes, Watchdog,
};

// ---- histogram ---------------------------------------------------------------------------

#[test]
fn histogram_hand_computed() {
    // Bins [100,110) [110,120) [120,130) [130,140) [140,150); under < 100; over >= 150.
    let mut h = Histogram::<5>::new(100, 10).unwrap();
    assert_eq!((h.count(), h.min_ns(), h.max_ns(), h.mean_ns(), h.p50_ns()), (0, None, None, None, None));
    for x in [95, 100, 105, 112, 119, 120, 135, 149, 150, 1000] {
        h.record(x);
    }
    assert_eq!(h.bins(), &[2, 2, 1, 1, 1]);
    assert_eq!((h.underflow(), h.overflow(), h.count()), (1, 2, 10));
    assert_eq!((h.min_ns(), h.max_ns()), (Some(95), Some(1000)));
    assert_eq!(h.sum_ns(), 2085);
    assert_eq!(h.mean_ns(), Some(208.5));
    assert_eq!((h.edge_ns(0), h.edge_ns(5), h.hi_ns(), h.bin_width_ns()), (100, 150, 150, 10));
    // Nearest rank r = ceil(p/100 * 10); cumulative counts: under 1 | 3 | 5 | 6 | 7 | 8 | over 10.
    assert_eq!(h.percentile_ns(0.0), Some(100)); // r = 1 (clamped up): underflow -> lo
    assert_eq!(h.percentile_ns(10.0), Some(100)); // r = 1
    assert_eq!(h.percentile_ns(20.0), Some(110)); // r = 2: bin 0's upper edge
    assert_eq!(h.p50_ns(), Some(120)); // r = 5: bin 1 (true 5th smallest 119)
    assert_eq!(h.percentile_ns(70.0), Some(140)); // r = 7: bin 3 (true 135)
    assert_eq!(h.percentile_ns(80.0), Some(150)); // r = 8: bin 4 (true 149)
    assert_eq!(h.percentile_ns(80.1), Some(1000)); // r = 9: overflow -> exact max
    assert_eq!(h.percentile_ns(90.0), Some(1000)); // r = 9 exactly, despite 90/100*10 rounding
    assert_eq!(h.p99_ns(), Some(1000)); // r = 10
    assert_eq!(h.percentile_ns(100.0), Some(1000));
    assert_eq!(h.percentile_ns(100.5), None);
    assert_eq!(h.percentile_ns(-1.0), None);
    assert_eq!(h.percentile_ns(f64::NAN), None);
    h.clear();
    assert_eq!((h.count(), h.bins(), h.overflow(), h.max_ns()), (0, &[0; 5], 0, None));
}

#[test]
fn percentiles_are_clamped_to_the_samples() {
    // One sample in the middle of a bin: every percentile is that sample, not the bin edge.
    let mut h = Histogram::<4>::new(0, 1000).unwrap();
    h.record(1_234);
    for p in [0.0, 50.0, 99.0, 100.0] {
        assert_eq!(h.percentile_ns(p), Some(1_234));
    }
    // Below the range only: the estimate "lo" is clamped down to the max.
    let mut h = Histogram::<4>::new(10_000, 1000).unwrap();
    h.record(3);
    h.record(7);
    assert_eq!((h.p50_ns(), h.p99_ns(), h.underflow()), (Some(7), Some(7), 2));
}

#[test]
fn p99_of_a_latency_like_distribution() {
    // 1 µs bins over [0, 1 ms): 198 samples at 5.5 µs and 2 outliers at 42 µs.
    let mut h = Histogram::<1000>::new(0, 1000).unwrap();
    for _ in 0..198 {
        h.record(5_500);
    }
    h.record(42_000);
    h.record(42_000);
    assert_eq!(h.p50_ns(), Some(6_000)); // r = 100, bin [5000, 6000)
    assert_eq!(h.p99_ns(), Some(6_000)); // r = 198: still the bulk
    assert_eq!(h.percentile_ns(99.5), Some(42_000)); // r = 199: bin [42000, 43000) clamped to max
    assert_eq!(h.mean_ns(), Some((198.0 * 5_500.0 + 84_000.0) / 200.0));
}

#[test]
fn p999_is_the_rank_999_of_1000() {
    // Samples 0, 1, ..., 999 in 1 ns bins: rank ⌈0.999·1000⌉ = 999 is the sample 998, whose
    // bin's upper edge is 999.
    let mut h = Histogram::<2000>::new(0, 1).unwrap();
    for x in 0..1000 {
        h.record(x);
    }
    assert_eq!((h.p999_ns(), h.p99_ns(), h.p50_ns()), (Some(999), Some(990), Some(500)));
    h.record(5_000);
    assert_eq!(h.p999_ns(), Some(1000)); // rank ⌈999.999⌉ = 1000 of 1001: the sample 999
}

// ---- executor: a fake clock and small tasks -----------------------------------------------

const P: u64 = 1_000; // period, ns
const SLOTS: u64 = 10;

/// A task that costs `cost` ns of fake time per tick (`slow_cost` at `slow_slot`) and logs the
/// slots it ran and the lateness it was told about.
struct Costly<'c> {
    clock: &'c ManualClock,
    cost: u64,
    slow_slot: u64,
    slow_cost: u64,
    ran: Vec<u64>,
    behind: Vec<u64>,
    safe_calls: u32,
    stall_after: Option<(u64, u64)>, // (slot, extra wake latency for the next sleep)
}

impl<'c> Costly<'c> {
    fn new(clock: &'c ManualClock, slow_slot: u64, slow_cost: u64) -> Self {
        Self {
            clock,
            cost: 100,
            slow_slot,
            slow_cost,
            ran: vec![],
            behind: vec![],
            safe_calls: 0,
            stall_after: None,
        }
    }
}

impl Task for Costly<'_> {
    fn run(&mut self, t: &TickInfo) {
        self.ran.push(t.slot);
        self.behind.push(t.behind);
        self.clock.set_wake_latency(0);
        if let Some((slot, extra)) = self.stall_after {
            if t.slot == slot {
                self.clock.set_wake_latency(extra);
            }
        }
        self.clock.advance(if t.slot == self.slow_slot { self.slow_cost } else { self.cost });
    }
    fn safe_state(&mut self) {
        self.safe_calls += 1;
    }
}

fn executor(policy: OverrunPolicy, cap: u64) -> Executor<64> {
    let mut cfg = ExecutorConfig::new(P, policy).unwrap();
    cfg.catch_up_max = cap;
    Executor::new(cfg, TickTimes::new(0, 100).unwrap()).unwrap()
}

fn assert_consistent(c: &Counters) {
    assert_eq!(c.run + c.skipped, c.scheduled, "{c:?}");
}

/// Slot 3 costs 2.5 periods; everything else 0.1 period. Start at t = 0, so slot k is released
/// at (k + 1)·P and slot 3 ends at 6500, after its deadline 5000 and past slot 4's.
const SLOW: (u64, u64) = (3, 2_500);

#[test]
fn skip_drops_missed_slots_and_keeps_phase() {
    let clock = ManualClock::new(0);
    let mut task = Costly::new(&clock, SLOW.0, SLOW.1);
    let mut ex = executor(OverrunPolicy::Skip, 16);
    assert_eq!(ex.run(&mut &clock, &mut task, SLOTS), Status::Completed);
    let c = *ex.counters();
    assert_consistent(&c);
    assert_eq!(task.ran, [0, 1, 2, 3, 5, 6, 7, 8, 9]); // slot 4's window [5000, 6000) passed
    assert_eq!(
        c,
        Counters {
            scheduled: 10,
            run: 9,
            // Slot 3 overran (ended late), slot 5 woke for slot 4's release a period late.
            on_time: 7,
            skipped: 1,
            late_wakes: 1,
            overruns: 1,
            caught_up: 0,
            max_backlog: 1,
            faults: 0
        }
    );
    // The loop slept towards slot 4 (released 5000) and woke at 6500: latency 1500, although
    // slot 5 (released 6000), which then ran, started only 500 late. The phase is kept.
    let t = ex.times();
    assert_eq!((t.latency.count(), t.latency.max_ns(), t.latency.bins()[15]), (9, Some(1_500), 1));
    assert_eq!((t.compute.max_ns(), t.compute.min_ns()), (Some(2_500), Some(100)));
    assert_eq!(t.latency.sum_ns(), 1_500);
    // The run ends at the close of slot 9's window: 10 whole periods after slot 0's release.
    assert_eq!((ex.start_ns(), ex.end_ns(), ex.elapsed_ns()), (Some(1_000), Some(11_000), Some(10_000)));
    assert_eq!(ex.achieved_rate_hz(), Some(9.0 * 1e9 / 10_000.0));
    assert_eq!(task.safe_calls, 0);
}

#[test]
fn catch_up_runs_missed_slots_back_to_back() {
    let clock = ManualClock::new(0);
    let mut task = Costly::new(&clock, SLOW.0, SLOW.1);
    let mut ex = executor(OverrunPolicy::CatchUp, 16);
    assert_eq!(ex.run(&mut &clock, &mut task, SLOTS), Status::Completed);
    let c = *ex.counters();
    assert_consistent(&c);
    assert_eq!(task.ran, (0..10).collect::<Vec<_>>());
    // Slot 4 (released 5000) runs at 6500, one period behind, and ends at 6600 > 6000.
    assert_eq!(task.behind, [0, 0, 0, 0, 1, 0, 0, 0, 0, 0]);
    assert_eq!((c.run, c.skipped, c.late_wakes, c.overruns, c.caught_up, c.max_backlog), (10, 0, 1, 2, 1, 1));
    assert_eq!(ex.times().latency.max_ns(), Some(1_500));
    assert_eq!(ex.times().latency.sum_ns(), 1_500 + 600); // slot 4 then slot 5 (6000 -> 6600)
}

#[test]
fn catch_up_backlog_is_capped() {
    // Slot 3 costs 5.5 periods: it ends at 9500, so slot 4 wakes 4 periods late. With a cap
    // of 2 the two oldest overdue slots (4, 5) are dropped; 6 and 7 run back to back.
    let clock = ManualClock::new(0);
    let mut task = Costly::new(&clock, 3, 5_500);
    let mut ex = executor(OverrunPolicy::CatchUp, 2);
    ex.run(&mut &clock, &mut task, SLOTS);
    let c = *ex.counters();
    assert_consistent(&c);
    assert_eq!(task.ran, [0, 1, 2, 3, 6, 7, 8, 9]);
    assert_eq!(task.behind, [0, 0, 0, 0, 2, 1, 0, 0]);
    assert_eq!((c.run, c.skipped, c.late_wakes, c.overruns, c.caught_up, c.max_backlog), (8, 2, 2, 3, 2, 4));
    // Woken at 9500 for slot 4 (5000): 4500; then slot 7 (8000) at 9600, slot 8 (9000) at 9700.
    assert_eq!(ex.times().latency.max_ns(), Some(4_500));
    assert_eq!(ex.times().latency.sum_ns(), 4_500 + 1_600 + 700);
}

#[test]
fn fault_on_overrun_enters_safe_state_and_stops() {
    let clock = ManualClock::new(0);
    let mut task = Costly::new(&clock, SLOW.0, SLOW.1);
    let mut ex = executor(OverrunPolicy::Fault, 16);
    assert_eq!(ex.run(&mut &clock, &mut task, SLOTS), Status::Faulted { slot: 3 });
    let c = *ex.counters();
    assert_consistent(&c);
    assert_eq!(task.ran, [0, 1, 2, 3]);
    assert_eq!((c.scheduled, c.run, c.skipped, c.overruns, c.faults), (4, 4, 0, 1, 1));
    assert_eq!(task.safe_calls, 1);
    // Stopped at the end of slot 3 (6500), not at the planned end.
    assert_eq!(ex.elapsed_ns(), Some(5_500));
    // A stopped executor stays stopped.
    assert_eq!(ex.poll(&mut &clock, &mut task, SLOTS), Poll::Faulted);
    assert_eq!(task.safe_calls, 1);
}

#[test]
fn a_stalled_wake_up_under_each_policy() {
    // After slot 2 runs, the next sleep wakes 1.2 periods late: slot 3 (released 4000) wakes
    // at 5200, past its deadline, with no slow tick involved.
    let run = |policy| {
        let clock = ManualClock::new(0);
        let mut task = Costly::new(&clock, u64::MAX, 0);
        task.stall_after = Some((2, 1_200));
        let mut ex = executor(policy, 16);
        let status = ex.run(&mut &clock, &mut task, SLOTS);
        assert_consistent(ex.counters());
        (status, task.ran, *ex.counters(), task.safe_calls)
    };
    let (s, ran, c, _) = run(OverrunPolicy::Skip);
    assert_eq!(
        (s, ran, c.skipped, c.late_wakes, c.overruns),
        (Status::Completed, vec![0, 1, 2, 4, 5, 6, 7, 8, 9], 1, 1, 0)
    );
    let (s, ran, c, _) = run(OverrunPolicy::CatchUp);
    // Slot 3 runs at 5200, ends 5300 > 5000: an overrun; slot 4 (5000) then runs 300 late.
    assert_eq!(
        (s, ran.len(), c.skipped, c.late_wakes, c.overruns, c.caught_up),
        (Status::Completed, 10, 0, 1, 1, 1)
    );
    let (s, ran, c, safe) = run(OverrunPolicy::Fault);
    // Slot 3 is missed (skipped) and the loop stops in the safe state.
    assert_eq!(
        (s, ran, c.scheduled, c.skipped, c.faults, safe),
        (Status::Faulted { slot: 3 }, vec![0, 1, 2], 4, 1, 1, 1)
    );
}

#[test]
fn skipping_never_schedules_past_the_requested_slots() {
    // A stall at the last slots: the skipped count stops at the requested total.
    let clock = ManualClock::new(0);
    let mut task = Costly::new(&clock, 8, 50_000);
    let mut ex = executor(OverrunPolicy::Skip, 16);
    ex.run(&mut &clock, &mut task, SLOTS);
    let c = *ex.counters();
    assert_consistent(&c);
    assert_eq!((c.scheduled, c.run, c.skipped), (10, 9, 1));
    assert_eq!(ex.poll(&mut &clock, &mut task, SLOTS), Poll::Done);
}

#[test]
fn config_is_validated() {
    assert_eq!(ExecutorConfig::new(0, OverrunPolicy::Skip).unwrap_err().reason, Reason::NotPositive);
    assert_eq!(ExecutorConfig::from_rate_hz(10_000.0, OverrunPolicy::Skip).unwrap().period_ns, 100_000);
    assert_eq!(ExecutorConfig::from_rate_hz(20_000.0, OverrunPolicy::Skip).unwrap().period_ns, 50_000);
    assert_eq!(ExecutorConfig::from_rate_hz(30_000.0, OverrunPolicy::Skip).unwrap().period_ns, 33_333);
    assert_eq!(ExecutorConfig::from_rate_hz(0.0, OverrunPolicy::Skip).unwrap_err().param, "rate_hz");
    assert_eq!(
        ExecutorConfig::from_rate_hz(3e9, OverrunPolicy::Skip).unwrap_err().reason,
        Reason::OutOfRange
    );
    assert_eq!(
        ExecutorConfig::from_rate_hz(f64::NAN, OverrunPolicy::Skip).unwrap_err().reason,
        Reason::NotFinite
    );
}

// ---- rate groups through the executor -----------------------------------------------------

struct Groups {
    groups: RateGroups,
    counters: RateCounters,
    fired: Vec<[bool; 3]>,
    releases: Vec<u64>,
}

impl Task for Groups {
    fn run(&mut self, t: &TickInfo) {
        self.fired.push(self.counters.tick(&self.groups));
        self.releases.push(t.release_ns);
    }
    fn safe_state(&mut self) {}
}

#[test]
fn rate_groups_fire_on_their_divisors_and_phases() {
    let groups = RateGroups::new([1, 3, 4], [0, 2, 1]).unwrap();
    let mut task = Groups { groups, counters: RateCounters::new(&groups), fired: vec![], releases: vec![] };
    let clock = ManualClock::new(5_000);
    clock.set_wake_latency(7);
    let mut ex = executor(OverrunPolicy::Skip, 16);
    ex.run(&mut &clock, &mut task, 12);
    let col = |l: usize| task.fired.iter().map(|f| f[l]).collect::<Vec<_>>();
    let (t, f) = (true, false);
    assert_eq!(col(0), [t; 12]);
    assert_eq!(col(1), [f, f, t, f, f, t, f, f, t, f, f, t]);
    assert_eq!(col(2), [f, t, f, f, f, t, f, f, f, t, f, f]);
    // Releases on the absolute grid t0 + k·P (t0 = start + P), whatever the wake latency.
    assert_eq!(task.releases, (0..12).map(|k| 6_000 + k * P).collect::<Vec<_>>());
    assert_eq!((ex.times().latency.min_ns(), ex.times().latency.max_ns()), (Some(7), Some(7)));
}

#[test]
fn controller_levels_hold_between_their_ticks() {
    // High level every 4 base ticks, medium every 2 with phase 1, low every tick, at 10 kHz.
    let mut cfg = SimConfig::paper(ControllerKind::Switched, 10_000.0);
    cfg.controller.rates = RateGroups::new([4, 2, 1], [0, 1, 0]).unwrap();
    let scenario = Scenario::nominal();
    let io = PlantIo::new(&cfg, &scenario).unwrap();
    let mut task =
        ControlTask::new(&cfg.controller, &scenario.trajectory, Watchdog::new(1_000_000).unwrap(), io)
            .unwrap();
    let clock = ManualClock::new(0);
    let period = 100_000;
    let mut ex: Executor<16> = Executor::new(
        ExecutorConfig::new(period, OverrunPolicy::Skip).unwrap(),
        TickTimes::new(0, 1000).unwrap(),
    )
    .unwrap();
    let mut seen = vec![];
    for _ in 0..400 {
        assert!(matches!(ex.poll(&mut &clock, &mut task, 400), Poll::Ran { .. }));
        let s = task.last().signals;
        seen.push((s.omega_ref, s.theta));
    }
    for k in 1..seen.len() {
        let high = k % 4 == 0;
        let medium = k % 2 == 1;
        assert_eq!(seen[k].0 == seen[k - 1].0, !high, "omega_ref at tick {k}");
        if !medium {
            assert_eq!(seen[k].1, seen[k - 1].1, "theta held at tick {k}");
        }
    }
    assert!((1..seen.len()).filter(|k| k % 2 == 1).any(|k| seen[k].1 != seen[k - 1].1));
}

// ---- the I/O seam ---------------------------------------------------------------------------

#[test]
fn control_task_over_plant_io_is_the_simulation() {
    for name in ["nominal", "load-steps"] {
        for kind in [ControllerKind::Switched, ControllerKind::Average] {
            let scenario = Scenario::builtin(name).unwrap();
            let cfg = SimConfig::paper(kind, 10_000.0);
            let mut sim = Simulation::new(cfg, &scenario).unwrap();
            let io = PlantIo::new(&cfg, &scenario).unwrap();
            let wd = Watchdog::new(1_000_000).unwrap();
            let mut task = ControlTask::new(&cfg.controller, &scenario.trajectory, wd, io).unwrap();
            for k in 0..40_000u64 {
                let r = sim.step();
                assert_eq!(task.step(k * 100_000), Outcome::Ran);
                let l = task.last();
                let m = &l.measurement;
                assert_eq!((l.tick, l.t()), (r.tick, r.t));
                assert_eq!(
                    (m.pose, m.omega, m.v, m.i),
                    (r.pose, r.omega, r.v, r.i),
                    "{name}/{kind:?} tick {k}"
                );
                assert_eq!((l.pose_ref, l.signals.e, l.signals.theta), (r.pose_ref, r.e, r.v_ref));
                assert_eq!(l.command.u, r.u);
            }
            assert_eq!(task.io().plant().state(), sim.plant().state());
            assert_eq!(task.io().plant().scales(), sim.plant().scales());
        }
    }
}

#[test]
fn duty_drive_and_commands() {
    let scenario = Scenario::nominal();
    let cfg = SimConfig::paper(ControllerKind::Average, 10_000.0);
    let io = PlantIo::new(&cfg, &scenario).unwrap().with_drive(Drive::Duty);
    assert_eq!(io.drive(), Drive::Duty);
    let mut task =
        ControlTask::new(&cfg.controller, &scenario.trajectory, Watchdog::new(1).unwrap(), io).unwrap();
    for k in 0..20_000 {
        task.step(k);
        let l = task.last();
        assert_eq!(l.command.duty, l.signals.low);
        assert!(l.command.duty.iter().all(|d| (0.0..=1.0).contains(d)));
    }
    assert_eq!(task.io().tick(), 20_000);
    assert!(task.io().plant().state().pose.x > 0.1, "the averaged drive moves the robot");
    // Switched: the duty is the switch state.
    let cfg = SimConfig::paper(ControllerKind::Switched, 10_000.0);
    let io = PlantIo::new(&cfg, &scenario).unwrap();
    let mut task =
        ControlTask::new(&cfg.controller, &scenario.trajectory, Watchdog::new(1).unwrap(), io).unwrap();
    for k in 0..100 {
        task.step(k);
        assert_eq!(task.last().command.duty, task.last().command.u);
    }
    assert!(Command::SAFE.is_safe() && !Command { u: [1.0, 0.0], duty: [1.0, 0.0] }.is_safe());
}

#[test]
fn control_task_rejects_segments_shorter_than_a_tick() {
    let cfg = SimConfig::paper(ControllerKind::Switched, 10.0);
    let scenario = Scenario::nominal(); // 1 s segments; at 10 Hz a tick is 0.1 s: fine
    assert!(PlantIo::new(&cfg, &scenario).is_ok());
    let cfg = SimConfig::paper(ControllerKind::Switched, 0.5);
    let io = PlantIo::new(&cfg, &scenario).unwrap();
    let e =
        ControlTask::new(&cfg.controller, &scenario.trajectory, Watchdog::new(1).unwrap(), io).unwrap_err();
    assert_eq!(e.reason, Reason::ShorterThanTick);
    let mut bad = SimConfig::paper(ControllerKind::Switched, 10_000.0);
    bad.initial_pose.y = f64::INFINITY;
    assert_eq!(PlantIo::new(&bad, &scenario).unwrap_err().param, "initial_pose.y");
}

// ---- watchdog -------------------------------------------------------------------------------

fn good() -> Measurement {
    Measurement { omega: [1.0, 2.0], v: [3.0, 4.0], i: [0.1, 0.2], ..Default::default() }
}

#[test]
fn watchdog_trips_after_the_timeout_and_latches() {
    let mut wd = Watchdog::new(300).unwrap();
    let m = good();
    assert_eq!(wd.check(1_000, Some(&m)), Verdict::Fresh);
    // Gaps of 100, 200, 300 ns are not longer than the timeout; 400 is.
    assert_eq!(wd.check(1_100, None), Verdict::Hold);
    assert_eq!(wd.check(1_200, None), Verdict::Hold);
    assert_eq!(wd.check(1_300, None), Verdict::Hold);
    assert!(!wd.tripped());
    assert_eq!(wd.check(1_400, None), Verdict::Safe);
    assert_eq!((wd.tripped(), wd.tripped_at_ns(), wd.trips(), wd.missing()), (true, Some(1_400), 1, 4));
    // Latched: fresh data does not clear it.
    assert_eq!(wd.check(1_500, Some(&m)), Verdict::Safe);
    assert_eq!(wd.trips(), 1);
    wd.reset();
    assert!(!wd.tripped());
    assert_eq!(wd.check(9_000, None), Verdict::Hold); // re-armed at 9000: the gap starts now
    assert_eq!(wd.last_valid_ns(), Some(9_000));
    assert_eq!(wd.check(9_301, None), Verdict::Safe);
    assert_eq!(wd.trips(), 2);
}

#[test]
fn watchdog_counts_invalid_measurements() {
    let mut wd = Watchdog::new(250).unwrap();
    let mut bad = good();
    bad.v[1] = f64::NAN;
    assert!(!is_valid(&bad) && is_valid(&good()));
    let mut inf = good();
    inf.pose.phi = f64::NEG_INFINITY;
    assert!(!is_valid(&inf));
    assert_eq!(wd.check(0, Some(&good())), Verdict::Fresh);
    assert_eq!(wd.check(100, Some(&bad)), Verdict::Hold);
    assert_eq!(wd.check(200, Some(&good())), Verdict::Fresh); // a short glitch is tolerated
    assert_eq!(wd.check(300, Some(&bad)), Verdict::Hold);
    assert_eq!(wd.check(400, Some(&inf)), Verdict::Hold);
    assert_eq!(wd.check(500, None), Verdict::Safe); // 300 ns since 200
    assert_eq!((wd.invalid(), wd.missing()), (3, 1));
    assert_eq!(Watchdog::new(0).unwrap_err().reason, Reason::NotPositive);
    assert_eq!(Watchdog::from_seconds(1e-6).unwrap().timeout_ns(), 1_000);
    assert_eq!(Watchdog::from_seconds(0.0).unwrap_err().param, "watchdog.timeout_s");
    assert_eq!(Watchdog::from_seconds(f64::NAN).unwrap_err().reason, Reason::NotFinite);
}

/// The simulated plant behind a sensor that drops or corrupts samples on ticks [from, to),
/// recording every command written.
struct Faulty {
    inner: PlantIo,
    k: u64,
    from: u64,
    to: u64,
    nan: bool,
    written: Vec<Command>,
}

impl Sensors for Faulty {
    fn read(&mut self) -> Option<Measurement> {
        let m = self.inner.read();
        let k = self.k;
        self.k += 1;
        if !(self.from..self.to).contains(&k) {
            return m;
        }
        if self.nan {
            m.map(|mut m| {
                m.omega[0] = f64::NAN;
                m
            })
        } else {
            None
        }
    }
}

impl Actuators for Faulty {
    fn write(&mut self, cmd: &Command) {
        self.written.push(*cmd);
        self.inner.write(cmd);
    }
}

fn faulty_task(from: u64, to: u64, nan: bool) -> ControlTask<Faulty> {
    let scenario = Scenario::nominal();
    let cfg = SimConfig::paper(ControllerKind::Switched, 10_000.0);
    let inner = PlantIo::new(&cfg, &scenario).unwrap();
    let io = Faulty { inner, k: 0, from, to, nan, written: vec![] };
    // Period 100 µs; timeout 3 periods.
    ControlTask::new(&cfg.controller, &scenario.trajectory, Watchdog::new(300_000).unwrap(), io).unwrap()
}

#[test]
fn watchdog_in_the_loop_measurements_stop() {
    for nan in [false, true] {
        let mut task = faulty_task(5_000, u64::MAX, nan);
        let mut outcomes = vec![];
        for k in 0..5_010u64 {
            outcomes.push(task.step(k * 100_000));
        }
        assert!(outcomes[..5_000].iter().all(|o| *o == Outcome::Ran));
        // Ticks 5000-5002: gaps of 1, 2, 3 periods are held; tick 5003 (4 periods) trips.
        assert_eq!(outcomes[5_000..5_003], [Outcome::Held; 3]);
        assert!(outcomes[5_003..].iter().all(|o| *o == Outcome::Safe));
        let w = &task.io().written;
        assert!(w[5_000..5_003].iter().all(|c| *c == w[4_999]), "held commands repeat the last one");
        assert!(w[5_003..].iter().all(Command::is_safe));
        assert_eq!(task.safe_cause(), Some(SafeCause::Watchdog));
        assert_eq!(task.watchdog().trips(), 1);
        assert_eq!(task.watchdog().tripped_at_ns(), Some(5_003 * 100_000));
        assert_eq!(
            (task.watchdog().missing(), task.watchdog().invalid()),
            if nan { (0, 10) } else { (10, 0) }
        );
        assert_eq!(task.held(), 3);
        // The NaN never reached the controller: its own fault latch was not used.
        assert_eq!(task.controller().fault_count(), 0);
    }
}

#[test]
fn watchdog_in_the_loop_tolerates_a_short_gap() {
    let mut task = faulty_task(1_000, 1_003, true);
    for k in 0..2_000u64 {
        task.step(k * 100_000);
    }
    assert_eq!(task.safe_cause(), None);
    assert_eq!((task.held(), task.watchdog().invalid(), task.watchdog().trips()), (3, 3, 0));
    assert!(task.io().inner.plant().state().pose.x > 0.0);
}

#[test]
fn executor_fault_puts_the_control_task_in_the_safe_state() {
    // The fake clock makes every tick cost 1.5 periods: the first tick overruns.
    struct Slow<'c>(&'c ManualClock, ControlTask<Faulty>);
    impl Task for Slow<'_> {
        fn run(&mut self, t: &TickInfo) {
            self.1.run(t);
            self.0.advance(150_000);
        }
        fn safe_state(&mut self) {
            self.1.safe_state();
        }
    }
    let clock = ManualClock::new(0);
    let mut task = Slow(&clock, faulty_task(u64::MAX, u64::MAX, false));
    let mut ex: Executor<8> = Executor::new(
        ExecutorConfig::new(100_000, OverrunPolicy::Fault).unwrap(),
        TickTimes::new(0, 1).unwrap(),
    )
    .unwrap();
    assert_eq!(ex.run(&mut &clock, &mut task, 100), Status::Faulted { slot: 0 });
    assert_eq!(task.1.safe_cause(), Some(SafeCause::External));
    assert!(task.1.io().written.last().unwrap().is_safe());
    assert_eq!(task.1.io().written.len(), 2); // tick 0's command, then the safe state
                                              // Further steps keep writing the safe state.
    assert_eq!(task.1.step(1), Outcome::Safe);
}

// ---- stopping on request ----------------------------------------------------------------------

#[test]
fn run_until_stops_after_the_tick_that_saw_the_request() {
    let clock = ManualClock::new(0);
    let mut task = Costly::new(&clock, u64::MAX, 0);
    let mut ex = executor(OverrunPolicy::Skip, 16);
    let mut asked = 0;
    // The request is seen after slot 3 ran: the loop stops before slot 4, at once.
    let status = ex.run_until(&mut &clock, &mut task, SLOTS, || {
        asked += 1;
        asked == 4
    });
    assert_eq!(status, Status::Stopped { slot: 4 });
    assert_eq!(task.ran, [0, 1, 2, 3]);
    let c = *ex.counters();
    assert_eq!((c.scheduled, c.run, c.skipped, c.on_time, c.faults, task.safe_calls), (4, 4, 0, 4, 0, 0));
    // Slot 3 was released at 4000 and cost 100: no wait for the end of its window.
    assert_eq!((ex.end_ns(), ex.elapsed_ns()), (Some(4_100), Some(3_100)));
    assert_eq!(ex.status(), Status::Stopped { slot: 4 });
    // A request after the last slot changes nothing: the run completed.
    let mut ex = executor(OverrunPolicy::Skip, 16);
    let mut task = Costly::new(&clock, u64::MAX, 0);
    assert_eq!(ex.run_until(&mut &clock, &mut task, 3, || true), Status::Stopped { slot: 1 });
    let mut ex = executor(OverrunPolicy::Skip, 16);
    let mut calls = 0;
    assert_eq!(
        ex.run_until(&mut &clock, &mut task, 1, || {
            calls += 1;
            true
        }),
        Status::Completed
    );
    assert_eq!(calls, 0);
    // A restart clears the stop.
    ex.start_at(clock.now());
    assert_eq!(ex.status(), Status::Completed);
}

// ---- pacers with the fake clock ---------------------------------------------------------------

/// A fake clock whose sleeps wake `lateness[i]` ns after their deadline for the i-th sleep
/// that waits (cycling), and whose spins end exactly at their deadline.
struct Scripted {
    now: u64,
    lateness: Vec<u64>,
    sleeps: usize,
    spins: usize,
}

impl Scripted {
    fn new(lateness: Vec<u64>) -> Self {
        Self { now: 0, lateness, sleeps: 0, spins: 0 }
    }
}

impl Clock for Scripted {
    fn now_ns(&mut self) -> u64 {
        self.now
    }
    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        if deadline_ns > self.now {
            self.now = deadline_ns + self.lateness[self.sleeps % self.lateness.len()];
            self.sleeps += 1;
        }
    }
    fn spin_until_ns(&mut self, deadline_ns: u64) {
        if deadline_ns > self.now {
            self.now = deadline_ns;
            self.spins += 1;
        }
    }
}

#[test]
fn pacer_names_and_the_default_from_the_rate() {
    assert_eq!(Pacer::ALL.map(Pacer::name), ["sleep", "spin", "hybrid"]);
    for p in Pacer::ALL {
        assert_eq!(Pacer::parse(p.name()), Some(p));
    }
    assert_eq!(Pacer::parse("busy"), None);
    assert_eq!(HYBRID_BELOW_PERIOD_NS, 500_000);
    assert_eq!(Pacer::default_for_period(20_000), Pacer::Hybrid); // 50 kHz
    assert_eq!(Pacer::default_for_period(100_000), Pacer::Hybrid); // 10 kHz
    assert_eq!(Pacer::default_for_period(499_999), Pacer::Hybrid);
    assert_eq!(Pacer::default_for_period(500_000), Pacer::Sleep); // 2 kHz
    assert_eq!(Pacer::default_for_period(1_000_000), Pacer::Sleep); // 1 kHz
}

fn paced_run(pacer: Pacer, wake_latency: u64) -> (Vec<u64>, u64, u64, pacing::PacingReport) {
    // Period 100 µs, 50 slots, ticks of 10 µs; every sleep wakes `wake_latency` late.
    let clock = ManualClock::new(0);
    clock.set_wake_latency(wake_latency);
    let cfg = MarginConfig { warmup_sleeps: 10, warmup_sleep_ns: 20_000, ..MarginConfig::default() };
    let mut paced = Paced::new(&clock, pacer, &cfg).unwrap();
    let warmup_sleeps = clock.sleeps();
    struct Tick<'c>(&'c ManualClock, Vec<u64>);
    impl Task for Tick<'_> {
        fn run(&mut self, t: &TickInfo) {
            self.1.push(t.wake_ns - t.release_ns);
            self.0.advance(10_000);
        }
        fn safe_state(&mut self) {}
    }
    let mut task = Tick(&clock, vec![]);
    let mut ex: Executor<64> = Executor::new(
        ExecutorConfig::new(100_000, OverrunPolicy::Skip).unwrap(),
        TickTimes::new(0, 1000).unwrap(),
    )
    .unwrap();
    assert_eq!(ex.run(&mut paced, &mut task, 50), Status::Completed);
    assert_eq!(ex.counters().run, 50);
    (task.1, clock.sleeps() - warmup_sleeps, clock.spins(), paced.report())
}

#[test]
fn sleep_pays_the_wake_up_lateness_and_spin_does_not() {
    let (late, sleeps, spins, r) = paced_run(Pacer::Sleep, 7_000);
    assert!(late.iter().all(|&l| l == 7_000), "{late:?}");
    // 50 releases plus the end of the last window; no warm-up, no spinning.
    assert_eq!((sleeps, spins), (51, 0));
    assert_eq!((r.pacer, r.warmup, r.margin_ns, r.margin), (Pacer::Sleep, None, None, None));

    let (late, sleeps, spins, r) = paced_run(Pacer::Spin, 7_000);
    assert!(late.iter().all(|&l| l == 0), "{late:?}");
    assert_eq!((sleeps, spins), (0, 51));
    assert_eq!((r.pacer, r.warmup, r.margin), (Pacer::Spin, None, None));
}

#[test]
fn hybrid_sleeps_to_the_calibrated_margin_then_spins() {
    let (late, sleeps, spins, r) = paced_run(Pacer::Hybrid, 7_000);
    // Warm-up: every sleep 7 µs late, so p99.9 = 7 µs and the margin is 7 + 2 (guard) µs.
    let w = r.warmup.unwrap();
    assert_eq!(
        (w.sleeps, w.sleep_ns, w.p50_ns, w.p999_ns, w.max_ns, w.margin_ns),
        (10, 20_000, 7_000, 7_000, 7_000, 9_000)
    );
    assert_eq!(w.elapsed_ns, 10 * 27_000);
    // Each wait sleeps to release − 9 µs, wakes 2 µs early, spins the rest: latency 0.
    assert!(late.iter().all(|&l| l == 0), "{late:?}");
    assert_eq!((sleeps, spins), (51, 51));
    assert_eq!(r.margin_ns, Some(9_000));
    let m = r.margin.unwrap();
    assert_eq!(
        (m.initial_ns, m.sleeps, m.late_sleeps, m.raises, m.lowers, m.max_oversleep_ns),
        (9_000, 51, 0, 0, 0, 7_000)
    );
}

#[test]
fn hybrid_with_a_margin_of_a_period_or_more_only_spins() {
    let (late, sleeps, spins, r) = paced_run(Pacer::Hybrid, 95_000);
    // Margin 97 µs: the 100 µs period minus the 10 µs tick leaves no time to sleep. Only the
    // wait for the first release, a whole period after the start, has 3 µs to sleep.
    assert_eq!(r.warmup.unwrap().margin_ns, 97_000);
    assert!(late.iter().all(|&l| l == 0), "{late:?}");
    assert_eq!((sleeps, spins), (1, 51));
    let m = r.margin.unwrap();
    assert_eq!((m.sleeps, m.spin_only), (1, 50));
}

#[test]
fn hybrid_raises_its_margin_after_an_oversleep() {
    // Sleeps wake 7 µs late, except the 21st (the 11th after a 10-sleep warm-up), 15 µs late.
    let mut lateness = vec![7_000; 10 + 60];
    lateness[20] = 15_000;
    let cfg = MarginConfig { warmup_sleeps: 10, warmup_sleep_ns: 20_000, ..MarginConfig::default() };
    let mut paced = Paced::new(Scripted::new(lateness), Pacer::Hybrid, &cfg).unwrap();
    assert_eq!(paced.margin().ns(), 9_000);
    let mut ex: Executor<64> = Executor::new(
        ExecutorConfig::new(100_000, OverrunPolicy::Skip).unwrap(),
        TickTimes::new(0, 1000).unwrap(),
    )
    .unwrap();
    let unused = ManualClock::new(0);
    let mut task = Costly::new(&unused, u64::MAX, 0); // costs no scripted time
    ex.run(&mut paced, &mut task, 40);
    // Slot 10's sleep (aimed at release − 9 µs) woke 15 µs late: 6 µs after the release, the
    // only non-zero latency. The margin then became min(15 + 2, 2·9 + 2) = 17 µs.
    let lat = &ex.times().latency;
    assert_eq!((lat.count(), lat.max_ns(), lat.sum_ns()), (40, Some(6_000), 6_000));
    assert_eq!(paced.margin().ns(), 17_000);
    let m = *paced.margin().stats();
    assert_eq!(
        (m.late_sleeps, m.raises, m.lowers, m.peak_ns, m.low_ns, m.max_oversleep_ns),
        (1, 1, 0, 17_000, 9_000, 15_000)
    );
    assert_eq!(ex.counters().on_time, 40); // 6 µs late is still within the 100 µs window
}

fn small_margin_cfg() -> MarginConfig {
    MarginConfig { min_ns: 1_000, max_ns: 50_000, guard_ns: 500, window: 4, ..MarginConfig::default() }
}

#[test]
fn margin_adaptation_hand_computed() {
    let mut m = Margin::new(small_margin_cfg(), 4_000);
    assert_eq!(m.ns(), 4_000);
    assert_eq!(m.observe(3_000), Adjust::Kept); // woke before the release
                                                // Woke 9 µs after aiming 4 µs early: raised to min(9 + 0.5, 2·4 + 0.5) = 8.5 µs.
    assert_eq!(m.observe(9_000), Adjust::Raised);
    assert_eq!(m.ns(), 8_500);
    // A 100 µs stall at most doubles it: min(100.5, 17.5) = 17.5 µs.
    assert_eq!(m.observe(100_000), Adjust::Raised);
    assert_eq!(m.ns(), 17_500);
    // The window (4 sleeps) had late sleeps: not lowered.
    assert_eq!(m.observe(2_000), Adjust::Kept);
    assert_eq!(m.ns(), 17_500);
    // A clean window, worst 3 µs: lowered to max(3 + 0.5, 17.5 − 17.5/8) = 15.313 µs.
    for x in [1_000, 3_000, 2_000] {
        assert_eq!(m.observe(x), Adjust::Kept);
    }
    assert_eq!(m.observe(1_500), Adjust::Lowered);
    assert_eq!(m.ns(), 17_500 - 17_500 / 8);
    // More clean windows converge on the worst oversleep + guard, 3.5 µs, and stay there.
    let mut expect = m.ns();
    for _ in 0..40 {
        for x in [1_000, 3_000, 2_000, 1_500] {
            m.observe(x);
        }
        expect = (expect - expect / 8).max(3_500);
        assert_eq!(m.ns(), expect);
    }
    assert_eq!(m.ns(), 3_500);
    let s: MarginStats = *m.stats();
    assert_eq!((s.initial_ns, s.peak_ns, s.low_ns, s.late_sleeps, s.raises), (4_000, 17_500, 3_500, 2, 2));
    assert_eq!((s.sleeps, s.max_oversleep_ns, s.spin_only), (8 + 160, 100_000, 0));
    assert!(s.lowers >= 10);
}

#[test]
fn margin_stays_within_its_bounds() {
    let cfg = small_margin_cfg();
    let mut m = Margin::new(cfg, 1_000_000); // clamped to the maximum
    assert_eq!(m.ns(), 50_000);
    for _ in 0..10 {
        m.observe(10_000_000);
        assert_eq!(m.ns(), 50_000); // already at the bound: no raise
    }
    assert_eq!(m.stats().raises, 0);
    assert_eq!(m.stats().late_sleeps, 10);
    let mut m = Margin::new(cfg, 0); // clamped to the minimum
    assert_eq!(m.ns(), 1_000);
    for _ in 0..400 {
        m.observe(0);
    }
    assert_eq!(m.ns(), 1_000); // 0 + guard is below the minimum
                               // Repeated oversleeps double it (plus the guard) up to the maximum.
    let mut seen = vec![];
    for _ in 0..8 {
        m.observe(u64::MAX);
        seen.push(m.ns());
    }
    assert_eq!(seen, [2_500, 5_500, 11_500, 23_500, 47_500, 50_000, 50_000, 50_000]);
}

#[test]
fn warm_up_margin_is_the_p999_of_the_lateness() {
    let cfg = MarginConfig { warmup_sleeps: 1_000, warmup_sleep_ns: 10_000, ..MarginConfig::default() };
    // 998 sleeps 1 µs late, two 40 µs late: the 999th smallest (nearest rank of p99.9) is 40 µs.
    let mut lateness = vec![1_000; 1_000];
    lateness[100] = 40_000;
    lateness[700] = 40_000;
    let w = pacing::warm_up(&mut Scripted::new(lateness.clone()), &cfg).unwrap();
    assert_eq!((w.p50_ns, w.p999_ns, w.max_ns, w.margin_ns), (1_500, 40_000, 40_000, 42_000));
    assert_eq!(w.elapsed_ns, 1_000 * 10_000 + 998 * 1_000 + 2 * 40_000);
    // One outlier in a thousand does not set the margin: p99.9 is the 1 µs bin's upper edge.
    lateness[700] = 1_000;
    let w = pacing::warm_up(&mut Scripted::new(lateness), &cfg).unwrap();
    assert_eq!((w.p999_ns, w.max_ns, w.margin_ns), (1_500, 40_000, 3_500));
    // A lateness beyond the histogram (1.024 ms) is taken exactly, and the margin is bounded.
    let w = pacing::warm_up(&mut Scripted::new(vec![3_000_000]), &cfg).unwrap();
    assert_eq!((w.p999_ns, w.margin_ns), (3_000_000, 500_000));
}

#[test]
fn margin_config_is_validated() {
    let ok = MarginConfig::default();
    assert_eq!(ok.validate(), Ok(()));
    assert_eq!(MarginConfig::for_period(20_000).warmup_sleep_ns, 20_000);
    assert_eq!(MarginConfig::for_period(1_000_000).warmup_sleep_ns, pacing::WARMUP_SLEEP_MAX_NS);
    let bad = |c: MarginConfig| c.validate().unwrap_err().param;
    assert_eq!(bad(MarginConfig { min_ns: 0, ..ok }), "hybrid.min_margin_ns");
    assert_eq!(bad(MarginConfig { max_ns: 10, ..ok }), "hybrid.max_margin_ns");
    assert_eq!(bad(MarginConfig { max_ns: 2_000_000_000, ..ok }), "hybrid.max_margin_ns");
    assert_eq!(bad(MarginConfig { guard_ns: 600_000, ..ok }), "hybrid.guard_ns");
    assert_eq!(bad(MarginConfig { window: 0, ..ok }), "hybrid.window");
    assert_eq!(bad(MarginConfig { warmup_sleeps: 0, ..ok }), "hybrid.warmup_sleeps");
    assert_eq!(bad(MarginConfig { warmup_sleep_ns: 0, ..ok }), "hybrid.warmup_sleep_ns");
    // Invalid settings are refused before any sleep, for every pacer.
    let clock = ManualClock::new(0);
    for p in Pacer::ALL {
        assert!(Paced::new(&clock, p, &MarginConfig { window: 0, ..ok }).is_err());
    }
    assert_eq!(clock.sleeps(), 0);
}

// ---- staying under RT throttling ---------------------------------------------------------------

#[test]
fn rt_budget_hand_computed() {
    // Windows of 1000 ns with 600 ns of busy real-time time each.
    let mut b = RtBudget::new(1_000, 600);
    assert!(b.fifo());
    assert_eq!(b.account(0, 0), None); // the first window starts at 0
    assert_eq!(b.account(300, 300), None);
    assert_eq!(b.account(550, 200), None); // 500 busy (50 ns were asleep)
    assert_eq!(b.account(660, 110), Some(false)); // 610 ≥ 600: leave the real-time class
    assert!(!b.fifo());
    assert_eq!(b.account(900, 240), None); // out of it, nothing is counted
    assert_eq!(b.account(1_000, 100), Some(true)); // a new window at 1000
    assert_eq!(b.account(1_500, 500), None);
    assert_eq!(b.account(1_700, 200), Some(false)); // 700 ≥ 600
    let s = b.stats(1_800); // the open stretch 1700..1800 counts
    assert_eq!((s.window_ns, s.budget_ns, s.demotions, s.normal_ns), (1_000, 600, 2, 340 + 100));
    // A late call only lengthens the window: the next starts at that call.
    assert_eq!(b.account(2_900, 0), Some(true));
    assert_eq!(b.stats(2_900).normal_ns, 340 + 1_200);
    assert_eq!(b.account(3_800, 500), None); // window [2900, 3900): 500 busy
    assert_eq!(b.account(3_950, 50), None); // new window at 3950
    assert!(b.fifo());
}

#[test]
fn rt_budget_for_the_kernel_default() {
    // 950 ms of every 1 s: windows of 100 ms allowing 95 − 5 = 90 ms.
    let b = RtBudget::for_throttle(950_000, 1_000_000).unwrap();
    let s = b.stats(0);
    assert_eq!((s.window_ns, s.budget_ns), (pacing::BUDGET_WINDOW_NS, 90_000_000));
    assert_eq!(RtBudget::for_throttle(50_000, 1_000_000).unwrap().stats(0).budget_ns, 0);
    for (r, p) in [(-1, 1_000_000), (1_000_000, 1_000_000), (5, 0)] {
        assert_eq!(RtBudget::for_throttle(r, p), None, "{r} {p}");
    }
}

/// Records the scheduling switches with the time they happened.
struct Switches<'c>(&'c ManualClock, Vec<(u64, bool)>);

impl pacing::Scheduling for Switches<'_> {
    fn set_fifo(&mut self, fifo: bool) {
        self.1.push((self.0.now(), fifo));
    }
}

#[test]
fn a_spinning_loop_leaves_the_real_time_class_for_the_rest_of_each_window() {
    // Spin at a 20 µs period for 1 s (50 000 ticks of 1 µs) under the kernel's default
    // budget: busy all the time, so 90 ms of real-time running, then 10 ms out, per window.
    let clock = ManualClock::new(0);
    let budget = RtBudget::for_throttle(950_000, 1_000_000);
    let base = Budgeted::new(&clock, Switches(&clock, vec![]), budget);
    let mut paced = Paced::new(base, Pacer::Spin, &MarginConfig::default()).unwrap();
    struct Work<'c>(&'c ManualClock);
    impl Task for Work<'_> {
        fn run(&mut self, _: &TickInfo) {
            self.0.advance(1_000);
        }
        fn safe_state(&mut self) {}
    }
    let mut ex: Executor<8> = Executor::new(
        ExecutorConfig::new(20_000, OverrunPolicy::Skip).unwrap(),
        TickTimes::new(0, 1000).unwrap(),
    )
    .unwrap();
    assert_eq!(ex.run(&mut paced, &mut Work(&clock), 50_000), Status::Completed);
    let base = paced.inner();
    let switches = &base.scheduling().1;
    // 10 windows: out at 90 ms into each, back at its end (the last at the run's final wait).
    assert_eq!(switches.len(), 20, "{switches:?}");
    for (k, w) in switches.chunks(2).enumerate() {
        let start = 20_000 + k as u64 * 100_000_000; // the first wait starts the first window
        assert_eq!(w, [(start + 90_000_000, false), (start + 100_000_000, true)], "window {k}");
    }
    let s = base.budget().unwrap().stats(clock.now());
    assert_eq!(s.demotions, 10);
    assert_eq!(s.normal_ns, 10 * 10_000_000);
}

#[test]
fn a_loop_that_sleeps_enough_stays_in_the_real_time_class() {
    // Sleep at a 20 µs period with 15 µs of work: busy 75 % of the time < 90 % of the budget.
    let clock = ManualClock::new(0);
    let base = Budgeted::new(&clock, Switches(&clock, vec![]), RtBudget::for_throttle(950_000, 1_000_000));
    let mut paced = Paced::new(base, Pacer::Sleep, &MarginConfig::default()).unwrap();
    struct Work<'c>(&'c ManualClock);
    impl Task for Work<'_> {
        fn run(&mut self, _: &TickInfo) {
            self.0.advance(15_000);
        }
        fn safe_state(&mut self) {}
    }
    let mut ex: Executor<8> = Executor::new(
        ExecutorConfig::new(20_000, OverrunPolicy::Skip).unwrap(),
        TickTimes::new(0, 1000).unwrap(),
    )
    .unwrap();
    ex.run(&mut paced, &mut Work(&clock), 50_000);
    assert!(paced.inner().scheduling().1.is_empty());
    assert_eq!(paced.inner().budget().unwrap().stats(clock.now()).demotions, 0);
    // Without a budget nothing is ever switched, whatever the pacer.
    let base = Budgeted::new(&clock, Switches(&clock, vec![]), None);
    let mut paced = Paced::new(base, Pacer::Spin, &MarginConfig::default()).unwrap();
    let mut ex: Executor<8> = Executor::new(
        ExecutorConfig::new(20_000, OverrunPolicy::Skip).unwrap(),
        TickTimes::new(0, 1000).unwrap(),
    )
    .unwrap();
    ex.run(&mut paced, &mut Work(&clock), 1_000);
    assert!(paced.inner().scheduling().1.is_empty() && paced.inner().budget().is_none());
}
