//! Criterion benchmarks of the measurement chain: the full closed-loop step with the
//! prototype's sensors (delays, encoders, odometry, noisy 16-bit ADCs) on the ideal power stage,
//! and with everything on (those sensors and the prototype's diode stage), on the nominal 16.8 s
//! run at 50 kHz restarted at t = 0 when it ends, as `step`'s `closed_loop_step` (everything
//! off) and `power_stage`'s `closed_loop_step_prototype_stage` (the stage alone).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use ddwmr_core::{ControllerKind, PowerStage, Scenario, SensorConfig, SimConfig, Simulation};

fn closed_loop(c: &mut Criterion) {
    for (hw, stage) in [("sensors", PowerStage::ideal()), ("everything_on", PowerStage::prototype())] {
        for (name, kind) in [("switched", ControllerKind::Switched), ("average", ControllerKind::Average)] {
            let cfg = SimConfig {
                power_stage: stage,
                sensors: SensorConfig::prototype(),
                seed: 1,
                ..SimConfig::paper(kind, 50_000.0)
            };
            let mut sim =
                Simulation::new(cfg, &Scenario::nominal()).expect("prototype configuration is valid");
            let end = sim.ticks_for(16.8);
            c.bench_function(&format!("closed_loop_step_{hw}/{name}"), |b| {
                b.iter_custom(|iters| {
                    let mut total = Duration::ZERO;
                    let mut left = iters;
                    while left > 0 {
                        if sim.tick() >= end {
                            sim.reset();
                        }
                        let chunk = left.min(end - sim.tick());
                        let start = Instant::now();
                        for _ in 0..chunk {
                            black_box(&sim.step());
                        }
                        total += start.elapsed();
                        left -= chunk;
                    }
                    total
                })
            });
        }
    }
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
