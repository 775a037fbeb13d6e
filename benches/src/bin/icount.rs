//! Instruction-count workload for callgrind (see `benches/icount.sh`): steps a closed loop
//! through a non-inlined function so callgrind can count exactly the step's instructions.
//! Usage: icount switched|average|plant|task [STEPS] [ideal|stage|sensors|all]
//! (the hardware of the closed loop: ideal, the prototype's power stage, its sensors, or both;
//! `task`: the switched closed loop as the firmware runs it, `ControlTask` over `PlantIo`).

use std::hint::black_box;

use ddwmr_core::{
    ControlTask, ControllerKind, Plant, PlantIo, PlantModel, Pose, PowerStage, Scenario, SensorConfig,
    SimConfig, Simulation, Watchdog,
};

#[inline(never)]
fn measured_step(sim: &mut Simulation) -> f64 {
    sim.step().pose.x
}

#[inline(never)]
fn measured_task_step(task: &mut ControlTask<PlantIo>, now_ns: u64) -> bool {
    task.step(now_ns) == ddwmr_core::runtime::task::Outcome::Ran
}

#[inline(never)]
fn measured_plant_step(plant: &mut Plant, u: [f64; 2]) {
    plant.step(u);
}

fn main() {
    let mut args = std::env::args().skip(1);
    let what = args.next().unwrap_or_else(|| "switched".into());
    let steps: u64 = args.next().map_or(100_000, |s| s.parse().expect("STEPS must be an integer"));
    let hardware = args.next().unwrap_or_else(|| "ideal".into());
    let (stage, sensors) = match hardware.as_str() {
        "ideal" => (PowerStage::ideal(), SensorConfig::ideal()),
        "stage" => (PowerStage::prototype(), SensorConfig::ideal()),
        "sensors" => (PowerStage::ideal(), SensorConfig::prototype()),
        "all" => (PowerStage::prototype(), SensorConfig::prototype()),
        other => panic!("unknown hardware {other:?} (ideal|stage|sensors|all)"),
    };
    match what.as_str() {
        "switched" | "average" => {
            let kind = if what == "switched" { ControllerKind::Switched } else { ControllerKind::Average };
            let cfg = SimConfig { power_stage: stage, sensors, ..SimConfig::paper(kind, 50_000.0) };
            let mut sim = Simulation::new(cfg, &Scenario::nominal()).expect("valid");
            // Start at 2 s so the workload is the moving robot, not the start-up.
            for _ in 0..100_000 {
                sim.step();
            }
            let mut acc = 0.0;
            for _ in 0..steps {
                acc += measured_step(&mut sim);
            }
            black_box(acc);
        }
        "task" => {
            let cfg = SimConfig {
                power_stage: stage,
                sensors,
                ..SimConfig::paper(ControllerKind::Switched, 50_000.0)
            };
            let scenario = Scenario::nominal();
            let io = PlantIo::new(&cfg, &scenario).expect("valid");
            let watchdog = Watchdog::new(1_000_000).expect("valid");
            let mut task =
                ControlTask::new(&cfg.controller, &scenario.trajectory, watchdog, io).expect("valid");
            let mut ran = 0u64;
            for k in 0..100_000 + steps {
                let now = k * 20_000;
                if k < 100_000 {
                    task.step(now);
                } else {
                    ran += u64::from(measured_task_step(&mut task, now));
                }
            }
            black_box(ran);
        }
        "plant" => {
            let mut p = Plant::new(PlantModel::Coupled, Default::default(), 50_000.0, Pose::default())
                .expect("valid");
            for k in 0..steps {
                measured_plant_step(&mut p, [(k & 1) as f64, ((k >> 1) & 1) as f64]);
            }
            black_box(p.state());
        }
        other => panic!("unknown workload {other:?} (switched|average|plant|task)"),
    }
}
