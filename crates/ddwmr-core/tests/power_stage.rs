//! The closed loop with the prototype's diode power stage on the paper's six runs: it runs
//! without faults, the event locator never needs its degenerate grid or more events per tick
//! than it handles, and the converter really enters discontinuous conduction. The metrics are
//! printed next to the ideal stage's (`cargo test --release -p ddwmr-core --test power_stage --
//! --nocapture`); nothing is tuned. Also: the stage plumbed through SimConfig and PlantIo, and
//! its configuration errors.

use ddwmr_core::plant::{Plant, PowerStage, Rectifier};
use ddwmr_core::runtime::io::{Actuators, Command, Drive, PlantIo, Sensors};
use ddwmr_core::{
    ControllerKind, Metrics, MetricsAccumulator, Params, PlantModel, Pose, Reason, Scenario, SimConfig,
    Simulation,
};

fn run(kind: ControllerKind, scenario: &str, stage: PowerStage) -> (Metrics, Simulation) {
    let sc = Scenario::builtin(scenario).unwrap();
    let mut cfg = SimConfig::paper(kind, 50_000.0);
    cfg.power_stage = stage;
    let mut sim = Simulation::new(cfg, &sc).unwrap();
    let mut acc = MetricsAccumulator::new(2.0);
    for _ in 0..sim.ticks_for(16.8) {
        let r = sim.step();
        assert!(!r.fault, "{kind:?}/{scenario}: fault at t = {}", r.t);
        let all = [r.pose.x, r.pose.y, r.pose.phi, r.omega[0], r.omega[1], r.v[0], r.v[1], r.i[0], r.i[1]];
        assert!(all.iter().all(|x| x.is_finite()), "{kind:?}/{scenario}: non-finite at t = {}", r.t);
        acc.push_record(&r);
    }
    (acc.finish(), sim)
}

fn row(name: &str, m: &Metrics) -> String {
    format!(
        "{name:<10} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>7.3} {:>7.3} {:>7.3} {:>7.3} {:>8.0} {:>8.0}",
        m.pos_err_rms * 1e3,
        m.pos_err_max * 1e3,
        m.pos_err_end * 1e3,
        m.heading_err_max * 1e3,
        m.omega_err_rms[0],
        m.omega_err_rms[1],
        m.v_err_rms[0],
        m.v_err_rms[1],
        m.switch_freq[0],
        m.switch_freq[1],
    )
}

#[test]
fn prototype_stage_on_the_papers_six_runs() {
    println!(
        "{:<24} {:<10} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7} {:>7} {:>7} {:>8} {:>8}",
        "run",
        "stage",
        "pos_rms",
        "pos_max",
        "pos_end",
        "head_max",
        "w_rms_r",
        "w_rms_l",
        "v_rms_r",
        "v_rms_l",
        "f_sw_r",
        "f_sw_l"
    );
    println!(
        "{:<35} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7} {:>7} {:>7} {:>8} {:>8}",
        "", "mm", "mm", "mm", "mrad", "rad/s", "rad/s", "V", "V", "Hz", "Hz"
    );
    for scenario in ddwmr_core::scenario::BUILTIN {
        for kind in [ControllerKind::Switched, ControllerKind::Average] {
            let (ideal, _) = run(kind, scenario, PowerStage::ideal());
            let (proto, sim) = run(kind, scenario, PowerStage::prototype());
            let label = format!("{scenario}/{kind:?}");
            println!("{label:<24} {}", row("ideal", &ideal));
            println!("{label:<24} {}", row("prototype", &proto));
            let stats = sim.plant().power_stage_stats().expect("a diode stage keeps counters");
            for (j, w) in stats.wheel.iter().enumerate() {
                println!(
                    "{label:<24}   wheel {j}: {} diode turn-offs (DCM entries), {} turn-ons from blocked, {} located ticks of 840000",
                    w.blocking, w.unblocking, w.located
                );
                assert_eq!(w.degenerate, 0, "{label} wheel {j}: degenerate event polynomial");
                assert_eq!(w.truncated, 0, "{label} wheel {j}: more diode events in a tick than located");
                // The converters start from rest and stop at the end: light load, DCM.
                assert!(w.blocking > 0, "{label} wheel {j}: never entered discontinuous conduction");
            }
            // The loop still tracks (no tuning: a loose bound that only catches a broken plant).
            assert!(proto.pos_err_max < 0.05, "{label}: {}", proto.pos_err_max);
        }
    }
}

#[test]
fn ideal_stage_is_the_default_and_keeps_no_counters() {
    let cfg = SimConfig::default();
    assert_eq!(cfg.power_stage, PowerStage::ideal());
    let sim = Simulation::new(cfg, &Scenario::nominal()).unwrap();
    assert_eq!(sim.plant().power_stage_stats(), None);
    assert_eq!(sim.plant().power_stage(), &PowerStage::ideal());
}

#[test]
fn plant_io_drives_the_prototype_stage_like_the_simulation() {
    // The same switch sequence through PlantIo and through Plant directly: identical states.
    let mut cfg = SimConfig::paper(ControllerKind::Switched, 50_000.0);
    cfg.power_stage = PowerStage::prototype();
    let mut io = PlantIo::new(&cfg, &Scenario::load_steps()).unwrap();
    let mut plant = Plant::with_power_stage(
        PlantModel::Coupled,
        Params::default(),
        PowerStage::prototype(),
        50_000.0,
        Pose::default(),
    )
    .unwrap();
    for k in 0..20_000u32 {
        let u = [f64::from(k % 7 < 3), f64::from(k % 11 < 2)];
        io.write(&Command { u, duty: [0.3, 0.1] });
        plant.step(u);
    }
    let m = io.read().unwrap();
    assert_eq!(m.v, plant.state().v);
    assert_eq!(m.i, plant.state().i);
    assert_eq!(io.plant().power_stage_stats(), plant.power_stage_stats());
    // The duty drive is a PWM pulse per tick in a diode stage: every tick is located.
    let mut io = PlantIo::new(&cfg, &Scenario::nominal()).unwrap().with_drive(Drive::Duty);
    for _ in 0..1000 {
        io.write(&Command { u: [0.0; 2], duty: [0.3, 0.1] });
    }
    let s = io.plant().power_stage_stats().unwrap();
    assert_eq!(s.wheel[0].located, 1000);
    assert!(io.read().unwrap().v[0] > 0.0);
}

#[test]
fn output_voltage_includes_the_esr_drop() {
    // v_o = k·v_C + k·ESR·(i − i_a) with k = R/(R + ESR): with a large ESR the output the
    // controller reads differs from the capacitor voltage by the drop across it.
    let st = PowerStage { esr: 2.0, ..PowerStage::ideal() };
    let mut p =
        Plant::with_power_stage(PlantModel::Coupled, Params::default(), st, 50_000.0, Pose::default())
            .unwrap();
    p.set_state([1.5, 0.3], [10.0, 12.0], [0.5, 0.2], [3.0, 4.0]).unwrap();
    let s = p.state();
    let k = 100.0 / 102.0;
    assert!((s.v[0] - (k * 10.0 + k * 2.0 * (1.5 - 0.5))).abs() < 1e-14);
    assert!((s.v[1] - (k * 12.0 + k * 2.0 * (0.3 - 0.2))).abs() < 1e-14);
    assert_eq!(s.vc, [10.0, 12.0]);
    // A load step changes k: the output jumps with it, the capacitor does not.
    p.reserve_load_scale(0.09);
    p.set_scales([0.09, 1.0], [1.0; 2]);
    let k9 = 9.0 / 11.0;
    assert!((p.state().v[0] - (k9 * 10.0 + k9 * 2.0 * 1.0)).abs() < 1e-14);
    // Without ESR the output is the capacitor voltage, bit for bit.
    let mut q = Plant::new(PlantModel::Coupled, Params::default(), 50_000.0, Pose::default()).unwrap();
    q.set_state([1.5, 0.3], [10.0, -0.0], [0.5, 0.2], [3.0, 4.0]).unwrap();
    assert_eq!(q.state().v, q.state().vc);
    assert!(q.state().v[1].is_sign_negative());
    // Design model: no armature current to set.
    let mut d = Plant::new(PlantModel::Design, Params::default(), 50_000.0, Pose::default()).unwrap();
    d.set_state([1.0; 2], [2.0; 2], [3.0; 2], [4.0; 2]).unwrap();
    assert_eq!(d.state().ia, [0.0; 2]);
}

#[test]
fn configuration_errors_name_the_parameter() {
    let mk = |st: PowerStage, rate: f64| {
        Plant::with_power_stage(PlantModel::Coupled, Params::default(), st, rate, Pose::default())
    };
    let e = mk(PowerStage { r_on: -0.1, ..PowerStage::prototype() }, 50_000.0).unwrap_err();
    assert_eq!((e.param, e.value, e.reason), ("power_stage.R_on", -0.1, Reason::Negative));
    let e = mk(PowerStage { dcr: f64::NAN, ..PowerStage::prototype() }, 50_000.0).unwrap_err();
    assert_eq!((e.param, e.reason), ("power_stage.DCR", Reason::NotFinite));
    assert!(e.to_string().starts_with("power_stage.DCR = NaN"), "{e}");
    // Absurd resistances make the discretisation impossible; the error names the component
    // whose ideal value (0) would make it possible.
    let e = mk(PowerStage { r_on: 1e308, ..PowerStage::prototype() }, 50_000.0).unwrap_err();
    assert_eq!((e.param, e.value, e.reason), ("power_stage.R_on", 1e308, Reason::NotDiscretisable));
    let e = mk(PowerStage { dcr: 1e300, ..PowerStage::ideal() }, 50_000.0).unwrap_err();
    assert_eq!((e.param, e.value, e.reason), ("power_stage.DCR", 1e300, Reason::NotDiscretisable));
    // A tick far longer than the circuit's time constants: the diode stage refuses it, the
    // synchronous one (no events to locate) takes it.
    let e = mk(PowerStage::prototype(), 50.0).unwrap_err();
    assert_eq!((e.param, e.value, e.reason), ("rate_hz", 50.0, Reason::TickTooLong));
    assert!(e.to_string().contains("too low"), "{e}");
    assert!(mk(PowerStage { rectifier: Rectifier::Synchronous, ..PowerStage::prototype() }, 50.0).is_ok());
    for rate in [10_000.0, 20_000.0, 50_000.0] {
        assert!(mk(PowerStage::prototype(), rate).is_ok(), "{rate}");
    }
    // Through the simulation: the same errors.
    let cfg = SimConfig {
        power_stage: PowerStage { v_f_body: -1.0, ..PowerStage::prototype() },
        ..SimConfig::default()
    };
    let e = Simulation::new(cfg, &Scenario::nominal()).unwrap_err();
    assert_eq!(e.param, "power_stage.V_F_body");
    let e = PlantIo::new(&cfg, &Scenario::nominal()).unwrap_err();
    assert_eq!(e.param, "power_stage.V_F_body");
    let mut p = mk(PowerStage::prototype(), 50_000.0).unwrap();
    let e = p.set_state([0.0; 2], [0.0, f64::INFINITY], [0.0; 2], [0.0; 2]).unwrap_err();
    assert_eq!((e.param, e.index), ("state.vc", Some(1)));
}
