//! Proves that stepping allocates nothing: a counting global allocator wraps the system one,
//! and full 16.8 s runs of both hierarchies on all built-in scenarios (including the events'
//! rediscretisations) must leave the count unchanged after construction; with the ideal power
//! stage and with the prototype's diode stage (event location in discontinuous conduction,
//! PWM pulses through the duty drive, a load nobody reserved); with everything on: the
//! prototype's measurement chain (delays, encoders, odometry, noisy ADCs) and its diode stage,
//! through the `Simulation` and through `PlantIo`; and with the single-precision controller
//! (`Simulation<f32>`, and `ControlTask<PlantIo, f32>` as a board runs it).
//! Own binary (harness = false) so no test-harness thread allocates concurrently.

use ddwmr_alloc_count::{allocations, assert_installed, Counting};
use ddwmr_core::runtime::io::{Actuators, Command, Drive, PlantIo, Sensors};
use ddwmr_core::{
    ControlTask, ControllerKind, MetricsAccumulator, PowerStage, Scenario, SensorConfig, SimConfig,
    Simulation, Watchdog,
};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    // The counter must see allocations at all, or the check below proves nothing.
    assert_installed();

    let mut checked = 0;
    let hardware = [
        ("ideal", PowerStage::ideal(), SensorConfig::ideal()),
        ("prototype stage", PowerStage::prototype(), SensorConfig::ideal()),
        ("everything on", PowerStage::prototype(), SensorConfig::prototype()),
    ];
    for (stage_name, stage, sensors) in hardware {
        for name in ddwmr_core::scenario::BUILTIN {
            let scenario = Scenario::builtin(name).expect("built-in");
            for kind in [ControllerKind::Switched, ControllerKind::Average] {
                let mut cfg = SimConfig::paper(kind, 50_000.0);
                cfg.power_stage = stage;
                cfg.sensors = sensors;
                cfg.seed = 42;
                let mut sim = Simulation::new(cfg, &scenario).expect("valid");
                let mut acc = MetricsAccumulator::new(2.0);
                let n = sim.ticks_for(16.8);
                let start = allocations();
                for _ in 0..n {
                    let r = sim.step();
                    acc.push_record(&r);
                }
                let stats = sim.plant().power_stage_stats();
                sim.reset();
                let m = acc.finish();
                let allocated = allocations() - start;
                assert_eq!(
                    allocated, 0,
                    "{stage_name}: {name}/{kind:?}: {allocated} allocations during {n} steps"
                );
                assert!(m.samples > 0);
                if let Some(st) = stats {
                    // The runs exercised the event locator (DCM at start and stop).
                    assert!(st.wheel.iter().all(|w| w.blocking > 0 && w.located > 0), "{st:?}");
                }
                checked += 1;
            }
        }
    }
    // Single precision: the simulation and the task, every built-in scenario, both hierarchies.
    for name in ddwmr_core::scenario::BUILTIN {
        let scenario = Scenario::builtin(name).expect("built-in");
        for kind in [ControllerKind::Switched, ControllerKind::Average] {
            let cfg = SimConfig::paper(kind, 50_000.0);
            let mut sim = Simulation::<f32>::with_precision(cfg, &scenario).expect("valid");
            let io = PlantIo::new(&cfg, &scenario).expect("valid");
            let wd = Watchdog::new(1_000_000).expect("valid");
            let mut task =
                ControlTask::<PlantIo, f32>::with_precision(&cfg.controller, &scenario.trajectory, wd, io)
                    .expect("valid");
            let n = sim.ticks_for(16.8);
            let start = allocations();
            let mut faults = 0u32;
            for k in 0..n {
                faults += u32::from(sim.step().fault);
                task.step(k * 20_000);
            }
            sim.reset();
            task.reset();
            let allocated = allocations() - start;
            assert_eq!(allocated, 0, "f32: {name}/{kind:?}: {allocated} allocations during {n} steps");
            assert_eq!(faults, 0, "f32: {name}/{kind:?} faulted");
            checked += 1;
        }
    }
    // The diode stage driven by duty cycles (a PWM pulse every tick, located segments), with a
    // load change to a scale nobody reserved (its tables computed in the step).
    let mut cfg = SimConfig::paper(ControllerKind::Average, 50_000.0);
    cfg.power_stage = PowerStage::prototype();
    cfg.sensors = SensorConfig::prototype();
    let mut io = PlantIo::new(&cfg, &Scenario::load_steps()).expect("valid").with_drive(Drive::Duty);
    let start = allocations();
    for k in 0..200_000u32 {
        let d = 0.5 + 0.45 * (f64::from(k) * 1e-3).sin();
        io.write(&Command { u: [0.0; 2], duty: [d, 1.0 - d] });
        assert!(io.read().is_some());
    }
    let allocated = allocations() - start;
    assert_eq!(allocated, 0, "duty drive: {allocated} allocations");
    let mut plant = *io.plant();
    let start = allocations();
    plant.set_scales([0.37, 2.5], [0.8, 1.0]);
    for k in 0..10_000u32 {
        plant.step([f64::from(k % 3 == 0), f64::from(k % 5 == 0)]);
    }
    let allocated = allocations() - start;
    assert_eq!(allocated, 0, "unreserved load: {allocated} allocations");
    checked += 2;
    println!(
        "alloc_free: 18 runs x 840000 steps (ideal, prototype stage, everything on), 6 in f32 \
         (simulation and task), duty drive with the prototype sensors, unreserved load: 0 allocations"
    );
    println!("{checked} passed, 0 failed");
}
