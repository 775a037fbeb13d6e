//! The measurement chain in the closed loop: everything off is today's run bit for bit (and so
//! are parts that change nothing: odometry from exact increments, a transparent ADC); the
//! delays shift exactly one tick per tick; noise is reproducible per seed; the I/O seam
//! (`PlantIo` under `ControlTask`) gives the `Simulation`'s run with the prototype's sensors;
//! the paper's six runs with the prototype's sensors and power stage stay fault-free.

use ddwmr_core::runtime::task::Outcome;
use ddwmr_core::sensors::{AdcChannel, PoseSource, SensorConfig, SpeedSource};
use ddwmr_core::{
    ControlTask, ControllerKind, MetricsAccumulator, Params, Plant, PlantIo, PlantModel, Pose, PowerStage,
    Record, RecordHash, Scenario, SimConfig, Simulation, Watchdog,
};

const RATE: f64 = 50_000.0;

fn run(cfg: SimConfig, scenario: &Scenario, ticks: u64) -> (u64, u64, Vec<Record>) {
    let mut sim = Simulation::new(cfg, scenario).unwrap();
    let (mut h, mut m) = (RecordHash::new(), RecordHash::new());
    let mut recs = Vec::with_capacity(ticks as usize);
    for _ in 0..ticks {
        let r = sim.step();
        // The truth's fields only (a record with the chain on also hashes what the controller
        // saw), and what it saw apart.
        h.push(&Record { measured: None, ..r });
        m.push_measured(&r.seen());
        recs.push(r);
    }
    (h.finish(), m.finish(), recs)
}

fn with(sensors: SensorConfig, kind: ControllerKind) -> SimConfig {
    SimConfig { sensors, ..SimConfig::paper(kind, RATE) }
}

#[test]
fn parts_that_change_nothing_leave_the_run_bit_for_bit() {
    let transparent = AdcChannel { bits: 0, full_scale: 1.0, gain: 1.0, offset: 0.0, noise: 0.0 };
    let neutral = [
        SensorConfig { pose: PoseSource::Odometry, ..SensorConfig::ideal() },
        SensorConfig { adc_v: Some(transparent), adc_i: Some(transparent), ..SensorConfig::ideal() },
    ];
    for kind in [ControllerKind::Switched, ControllerKind::Average] {
        let (h0, m0, r0) = run(with(SensorConfig::ideal(), kind), &Scenario::load_steps(), 200_000);
        // With ideal sensors what the controller saw is the truth.
        assert!(r0.iter().all(|r| r.measured.is_none() && r.seen().pose == r.pose && r.seen().v == r.v));
        for (k, s) in neutral.iter().enumerate() {
            let (h, m, _) = run(with(*s, kind), &Scenario::load_steps(), 200_000);
            assert_eq!((h, m), (h0, m0), "{kind:?}: neutral configuration {k}");
        }
    }
}

#[test]
fn the_sample_delay_shows_the_controller_the_state_of_d_ticks_ago() {
    let s = SensorConfig { sample_delay: 3, ..SensorConfig::ideal() };
    let (_, _, recs) = run(with(s, ControllerKind::Switched), &Scenario::nominal(), 20_000);
    for k in 3..recs.len() {
        let (now, then) = (&recs[k].seen(), &recs[k - 3]);
        assert_eq!((now.pose, now.omega, now.v, now.i), (then.pose, then.omega, then.v, then.i), "tick {k}");
    }
    // Before the first sample comes through, the robot at rest in its initial state.
    assert_eq!(recs[0].seen(), ddwmr_core::Measurement::default());
}

#[test]
fn the_actuation_delay_applies_each_command_d_ticks_later() {
    // The plant of a run with a 2-tick actuation delay is a plant driven by the recorded switch
    // states shifted by 2 ticks (both switches open before the start).
    let s = SensorConfig { actuation_delay: 2, ..SensorConfig::ideal() };
    let mut sim = Simulation::new(with(s, ControllerKind::Average), &Scenario::nominal()).unwrap();
    let mut plant = Plant::new(PlantModel::Coupled, Params::default(), RATE, Pose::default()).unwrap();
    let mut u = [[0.0; 2]; 2];
    for k in 0..30_000 {
        let r = sim.step();
        plant.step(u[k % 2]);
        u[k % 2] = r.u;
        assert_eq!(plant.state(), sim.plant().state(), "tick {k}");
    }
}

#[test]
fn noise_is_the_same_for_a_seed_and_differs_between_seeds() {
    let cfg = |seed| SimConfig { seed, ..with(SensorConfig::prototype(), ControllerKind::Switched) };
    let a = run(cfg(11), &Scenario::nominal(), 100_000);
    let b = run(cfg(11), &Scenario::nominal(), 100_000);
    let c = run(cfg(12), &Scenario::nominal(), 100_000);
    assert_eq!((a.0, a.1), (b.0, b.1));
    assert_ne!(a.1, c.1);
    assert_ne!(a.0, c.0);
    // A reset replays the run of the seed.
    let mut sim = Simulation::new(cfg(11), &Scenario::nominal()).unwrap();
    for _ in 0..5_000 {
        sim.step();
    }
    sim.reset();
    let again: Vec<Record> = (0..5_000).map(|_| sim.step()).collect();
    assert_eq!(again, a.2[..5_000]);
}

#[test]
fn control_task_over_plant_io_is_the_simulation_with_the_prototype_sensors() {
    for kind in [ControllerKind::Switched, ControllerKind::Average] {
        let scenario = Scenario::nominal();
        let cfg = SimConfig { seed: 5, ..with(SensorConfig::prototype(), kind) };
        let mut sim = Simulation::new(cfg, &scenario).unwrap();
        let io = PlantIo::new(&cfg, &scenario).unwrap();
        let wd = Watchdog::new(1_000_000).unwrap();
        let mut task = ControlTask::new(&cfg.controller, &scenario.trajectory, wd, io).unwrap();
        for k in 0..60_000u64 {
            let r = sim.step();
            assert_eq!(task.step(k * 20_000), Outcome::Ran);
            let l = task.last();
            assert_eq!(Some(l.measurement), r.measured, "{kind:?} tick {k}");
            assert_eq!(l.command.u, r.u);
        }
        assert_eq!(task.io().plant().state(), sim.plant().state());
    }
}

#[test]
fn the_paper_runs_with_the_prototype_hardware_stay_fault_free() {
    for name in ddwmr_core::scenario::BUILTIN {
        let scenario = Scenario::builtin(name).unwrap();
        for kind in [ControllerKind::Switched, ControllerKind::Average] {
            let cfg =
                SimConfig { power_stage: PowerStage::prototype(), ..with(SensorConfig::prototype(), kind) };
            let mut sim = Simulation::new(cfg, &scenario).unwrap();
            let mut acc = MetricsAccumulator::new(2.0);
            let mut worst_v: f64 = 0.0;
            for _ in 0..sim.ticks_for(16.8) {
                let r = sim.step();
                acc.push_record(&r);
                worst_v = worst_v.max((r.seen().v[0] - r.v[0]).abs());
            }
            let m = acc.finish();
            assert_eq!(sim.controller().fault_count(), 0, "{name}/{kind:?}");
            // Tracks the figure-eight to within centimetres; the voltage reading is within
            // 6 σ + one code of the truth.
            assert!(m.pos_err_max < 0.05, "{name}/{kind:?}: {m:?}");
            let adc = SensorConfig::prototype().adc_v.unwrap();
            assert!(worst_v < 6.0 * adc.noise + 20.0 / 65_536.0 / adc.gain, "{worst_v}");
        }
    }
}

#[test]
fn speed_from_exact_angles_is_the_mean_speed_over_the_period() {
    // No encoder, speed from angle differences at the base rate: the estimate at tick k is
    // (θ_k − θ_{k−1})/dt, the mean speed over the previous tick.
    let s = SensorConfig { speed: SpeedSource::Encoder, ..SensorConfig::ideal() };
    let mut sim = Simulation::new(with(s, ControllerKind::Switched), &Scenario::nominal()).unwrap();
    let mut prev = [0.0; 2];
    for k in 0..20_000 {
        let theta = sim.plant().wheel_angles();
        let r = sim.step();
        for j in 0..2 {
            let want = (theta[j] - prev[j]) / sim.dt();
            assert!((r.seen().omega[j] - want).abs() <= 1e-9 * want.abs().max(1.0), "tick {k}");
        }
        prev = theta;
    }
}
