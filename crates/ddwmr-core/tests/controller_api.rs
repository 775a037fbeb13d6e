//! `Controller`'s accessors and reset, with values fixed by hand (found by mutation testing,
//! docs/mutants.md): the hierarchy it reports, the signals it holds, the fault count, and a
//! reset that replays a fresh controller exactly.

use ddwmr_core::trajectory::RefSample;
use ddwmr_core::{Controller, ControllerConfig, ControllerKind, Measurement, Pose, Signals};

fn measurement(k: u32) -> Measurement {
    let t = f64::from(k) * 2e-5;
    Measurement {
        pose: Pose::new(0.3 * t - 0.01, 0.002, 0.01),
        omega: [4.0 + t, 4.5 - t],
        v: [6.0 + 0.1 * (300.0 * t).sin(), 5.5],
        i: [0.05, 0.3 * (900.0 * t).cos()],
    }
}

fn refs() -> RefSample {
    RefSample { v: 0.3, w: 0.1, v_dot: 0.0, w_dot: 0.0 }
}

fn run(c: &mut Controller, ticks: u32) -> Vec<Signals> {
    (0..ticks)
        .map(|k| c.update(&measurement(k), &Pose::new(0.3 * f64::from(k) * 2e-5, 0.0, 0.0), &refs()))
        .collect()
}

#[test]
fn kind_is_the_configured_hierarchy() {
    for kind in [ControllerKind::Switched, ControllerKind::Average] {
        let c = Controller::new(&ControllerConfig { kind, ..ControllerConfig::default() }).unwrap();
        assert_eq!(c.kind(), kind);
    }
}

#[test]
fn signals_are_the_last_update_s_and_reset_replays_a_fresh_controller() {
    for kind in [ControllerKind::Switched, ControllerKind::Average] {
        let cfg = ControllerConfig { kind, ..ControllerConfig::default() };
        let mut c = Controller::new(&cfg).unwrap();
        assert_eq!(*c.signals(), Signals::default(), "{kind:?}: before the first tick");
        let mut last = Signals::default();
        for (k, s) in run(&mut c, 300).into_iter().enumerate() {
            // Every tick's signals are non-trivial: the robot is behind and beside its reference.
            assert!(s.e[0] > 0.0 && s.theta.iter().all(|&x| x > 0.0), "{kind:?} tick {k}: {s:?}");
            last = s;
        }
        assert_eq!(*c.signals(), last, "{kind:?}: signals() is the last update's");
        c.reset();
        assert_eq!(*c.signals(), Signals::default(), "{kind:?}: reset clears the signals");
        let fresh = run(&mut Controller::new(&cfg).unwrap(), 300);
        assert_eq!(run(&mut c, 300), fresh, "{kind:?}: after reset the controller runs as a new one");
        assert_eq!(c.fault_count(), 0);
    }
}

#[test]
fn fault_count_counts_each_entry_into_the_safe_state() {
    let mut c = Controller::new(&ControllerConfig::default()).unwrap();
    let mut m = measurement(0);
    assert_eq!(c.fault_count(), 0);
    for n in 1..=3u32 {
        m.v[1] = f64::NAN;
        assert!(c.update(&m, &Pose::default(), &refs()).fault);
        // Latched: further ticks do not count again.
        m.v[1] = 5.0;
        assert!(c.update(&m, &Pose::default(), &refs()).fault);
        assert_eq!(c.fault_count(), n);
        c.reset();
        assert!(!c.update(&m, &Pose::default(), &refs()).fault);
        assert_eq!(c.fault_count(), n, "reset keeps the count");
    }
}

#[test]
fn any_single_non_finite_measurement_trips_and_finite_ones_do_not() {
    // Each of the nine measured values on its own, as NaN, +inf and -inf, on a controller that
    // has run (so its signals are non-zero) and on both hierarchies.
    let set: [fn(&mut Measurement, f64); 9] = [
        |m, x| m.pose.x = x,
        |m, x| m.pose.y = x,
        |m, x| m.pose.phi = x,
        |m, x| m.omega[0] = x,
        |m, x| m.omega[1] = x,
        |m, x| m.v[0] = x,
        |m, x| m.v[1] = x,
        |m, x| m.i[0] = x,
        |m, x| m.i[1] = x,
    ];
    for kind in [ControllerKind::Switched, ControllerKind::Average] {
        let cfg = ControllerConfig { kind, ..ControllerConfig::default() };
        for (n, put) in set.iter().enumerate() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut c = Controller::new(&cfg).unwrap();
                let ok = run(&mut c, 100);
                assert!(ok.iter().all(|s| !s.fault), "{kind:?}: finite measurements must not trip");
                let mut m = measurement(100);
                put(&mut m, bad);
                let s = c.update(&m, &Pose::new(0.3 * 100.0 * 2e-5, 0.0, 0.0), &refs());
                assert_eq!(s, Signals { fault: true, ..Signals::default() }, "{kind:?} field {n} = {bad}");
                assert_eq!(c.fault_count(), 1);
            }
        }
    }
}
