//! Instruction-count workload for callgrind (see `benches/icount.sh`): steps a closed loop
//! through a non-inlined function so callgrind can count exactly the step's instructions.
//! Usage: icount switched|average|plant [STEPS] [ideal|stage|sensors|all]
//! (the hardware of the closed loop: ideal, the prototype's power stage, its sensors, or both).

use std::hint::black_box;

use ddwmr_core::{
    ControllerKind, Plant, PlantModel, Pose, PowerStage, Scenario, SensorConfig, SimConfig, Simulation,
};

#[inline(never)]
fn measured_step(sim: &mut Simulation) -> f64 {
    sim.step().pose.x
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
        "plant" => {
            let mut p = Plant::new(PlantModel::Coupled, Default::default(), 50_000.0, Pose::default())
                .expect("valid");
            for k in 0..steps {
                measured_plant_step(&mut p, [(k & 1) as f64, ((k >> 1) & 1) as f64]);
            }
            black_box(p.state());
        }
        other => panic!("unknown workload {other:?} (switched|average|plant)"),
    }
}
