//! Construction rejects what would make the loop compute NaN a tick later: derived quantities,
//! the plant's discretisation at the base rate (per load an event sets), events on one tick;
//! and the step notes the tick the safe state latched on.

use ddwmr_core::{
    AverageGains, Buck, ControllerKind, Converter, Event, Motor, Params, Plant, PlantModel, Pose, Quantity,
    Reason, Robot, Scenario, Segment, SimConfig, Simulation, SwitchedGains, Trajectory,
};

fn derived(e: ddwmr_core::ConfigError) -> (&'static str, f64) {
    assert!(matches!(e.reason, Reason::Derived { .. }), "{e}");
    (e.param, e.value)
}

#[test]
fn derived_quantities_of_the_value_types() {
    assert_eq!(derived(Motor::first_order(0.02, 5e-324).unwrap_err()), ("motor.K", 5e-324));
    assert_eq!(derived(Motor::new(0.02, 0.6, 1.2, 1.2, 5e-324, 2e-3).unwrap_err()), ("motor.Ra", 5e-324));
    assert_eq!(derived(Motor::first_order(5e-324, 0.6).unwrap_err()), ("motor.tau", 5e-324));
    assert_eq!(derived(Buck::new(1e-2, 2.2e-4, 5e-324, 28.0).unwrap_err()), ("buck.R", 5e-324));
    assert_eq!(derived(Buck::new(5e-324, 2.2e-4, 100.0, 28.0).unwrap_err()), ("buck.L", 5e-324));
    assert_eq!(derived(Robot::new(1e308, 0.19).unwrap_err()), ("r", 1e308));
    assert_eq!(derived(Robot::new(0.075, 5e-324).unwrap_err()), ("l", 5e-324));
    let a = AverageGains::default();
    assert_eq!(derived(AverageGains::new(a.upper, a.a2, a.xi2, 1e308).unwrap_err()), ("wn2", 1e308));
    let s = SwitchedGains::default();
    let mut u = s.upper;
    u.wn1 = 1e308;
    assert_eq!(derived(SwitchedGains::new(u, s.kp, s.ki, 0.0).unwrap_err()), ("wn1", 1e308));
    u = s.upper;
    u.k2 = 1e200;
    assert_eq!(derived(SwitchedGains::new(u, s.kp, s.ki, 0.0).unwrap_err()), ("K2", 1e200));
    // The paper's values pass.
    assert!(Params::new(Robot::default(), Params::default().motor, Params::default().buck).is_ok());
}

fn plant(params: Params, rate: f64, pose: Pose) -> Result<Plant, ddwmr_core::ConfigError> {
    Plant::new(PlantModel::Coupled, params, rate, pose)
}

#[test]
fn the_plant_is_discretisable_or_the_value_to_blame_is_named() {
    let mut p = Params::default();
    p.buck[0].l = 1e-308;
    let e = plant(p, 50_000.0, Pose::default()).unwrap_err();
    assert_eq!((e.param, e.value, e.reason), ("buck_r.L", 1e-308, Reason::NotDiscretisable));
    let mut p = Params::default();
    p.buck[1].c = 1e-308;
    assert_eq!(plant(p, 50_000.0, Pose::default()).unwrap_err().param, "buck_l.C");
    // A motor value, on either wheel (the names are per wheel).
    for (j, name) in [(0, "motor_r.La"), (1, "motor_l.La")] {
        let mut p = Params::default();
        let m = p.motor[j];
        p.motor[j] = ddwmr_core::Motor::new(m.tau, m.k, m.ke, m.km, m.ra, 1e-300).unwrap();
        let e = plant(p, 50_000.0, Pose::default()).unwrap_err();
        assert_eq!((e.param, e.value, e.reason), (name, 1e-300, Reason::NotDiscretisable));
    }
    // Nothing but the rate to blame: a tick of 1e300 s.
    let e = plant(Params::default(), 1e-300, Pose::default()).unwrap_err();
    assert_eq!((e.param, e.reason), ("rate_hz", Reason::NotDiscretisable));
    let e = plant(Params::default(), 5e-324, Pose::default()).unwrap_err();
    assert_eq!(derived(e), ("rate_hz", 5e-324));
    let e = plant(Params::default(), 50_000.0, Pose::new(f64::NAN, 0.0, 0.0)).unwrap_err();
    assert_eq!((e.param, e.reason), ("initial_pose.x", Reason::NotFinite));
}

#[test]
fn checked_scales_leave_the_plant_alone_when_rejected() {
    let mut p = plant(Params::default(), 20_000.0, Pose::default()).unwrap();
    assert_eq!(p.check_load_scale(0, 0.09), Ok(()));
    let e = p.set_scales_checked([1e-300, 1.0], [1.0; 2]).unwrap_err();
    assert_eq!((e.param, e.index, e.value, e.reason), ("R", Some(0), 1e-300, Reason::NotDiscretisable));
    let e = p.set_scales_checked([1.0; 2], [1.0, -0.5]).unwrap_err();
    assert_eq!((e.param, e.index, e.reason), ("E", Some(1), Reason::Negative));
    let e = p.set_scales_checked([1.0; 2], [1e308, 1.0]).unwrap_err();
    assert_eq!((e.param, e.index), ("E", Some(0)));
    assert_eq!(p.scales(), ([1.0; 2], [1.0; 2]));
    p.set_scales_checked([0.09, 1.0], [0.0, 1.0]).unwrap();
    assert_eq!(p.scales(), ([0.09, 1.0], [0.0, 1.0]));
}

fn sim(scenario: &Scenario, rate: f64) -> Result<Simulation, ddwmr_core::ConfigError> {
    Simulation::new(SimConfig::paper(ControllerKind::Switched, rate), scenario)
}

#[test]
fn every_load_an_event_sets_is_checked_and_events_share_no_tick() {
    let t = Trajectory::paper();
    let ev = [
        Event::new(1.0, Quantity::R, 0.5, Converter::Both),
        Event::new(3.0, Quantity::R, 1e-300, Converter::Left),
    ];
    let e = sim(&Scenario::new(t, &ev).unwrap(), 50_000.0).unwrap_err();
    assert_eq!(
        (e.param, e.index, e.value, e.reason),
        ("event.scale", Some(1), 1e-300, Reason::NotDiscretisable)
    );
    // Ten distinct loads: more than the precomputed eight, each checked.
    let many: Vec<Event> = (0..10)
        .map(|k| {
            Event::new(
                1.0 + f64::from(k),
                Quantity::R,
                if k == 9 { 1e-300 } else { 0.5 + 0.01 * f64::from(k) },
                Converter::Right,
            )
        })
        .collect();
    let e = sim(&Scenario::new(t, &many).unwrap(), 50_000.0).unwrap_err();
    assert_eq!((e.param, e.index), ("event.scale", Some(9)));
    let same_tick = [
        Event::new(3.0, Quantity::E, 0.5, Converter::Left),
        Event::new(2.9996, Quantity::E, 0.6, Converter::Both),
    ];
    let sc = Scenario::new(t, &same_tick).unwrap();
    assert_eq!(sim(&sc, 1_000.0).unwrap_err().reason, Reason::SameTick);
    assert!(sim(&sc, 50_000.0).is_ok());
}

#[test]
fn the_tick_of_the_latch_is_kept_until_reset() {
    // A reference speed ramping to 1e300 m/s over [1, 2] s overflows the loop.
    let t = Trajectory::new(&[
        Segment::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0),
        Segment::new(1.0, 2.0, 0.0, 1e300, 0.0, 0.0),
    ])
    .unwrap();
    let mut s = sim(&Scenario::new(t, &[]).unwrap(), 10_000.0).unwrap();
    let mut first = None;
    for _ in 0..15_000 {
        let r = s.step();
        if r.fault && first.is_none() {
            first = Some(r.tick);
        }
    }
    assert_eq!(first, Some(10_002));
    assert_eq!(s.fault_tick(), first);
    s.reset();
    assert_eq!(s.fault_tick(), None);
    let mut ok = sim(&Scenario::nominal(), 10_000.0).unwrap();
    for _ in 0..1_000 {
        ok.step();
    }
    assert_eq!(ok.fault_tick(), None);
}
